"""The linked programs of one renderer, built once per (stages, defines) and kept: each program's
uniforms are recorded when it is built (the compiler drops those the code does not read), so
that the pass graph can sign a pass by the knobs its programs read before the pass runs, once a
frame (lesson_app/graph.py)."""

from __future__ import annotations

import moderngl


def program_key(stages: dict, defines: dict) -> tuple:
    """A program's key: its stage files and #defines, sorted (a compute program: {"comp": file})."""
    return tuple(sorted(stages.items())), tuple(sorted(defines.items()))


class ProgramCache:
    def __init__(self, ctx: moderngl.Context, shaders):
        self.ctx, self.shaders = ctx, shaders  # shaders: gpu/shaders.py ShaderLoader
        self._programs: dict = {}
        self._uniforms: dict = {}  # key -> the names of the uniforms its program reads

    def get(self, stages: dict, defines: dict):
        """The program of `stages` (a compute shader where the one stage is "comp") built with
        `defines`, compiled on first use."""
        key = program_key(stages, defines)
        prog = self._programs.get(key)
        if prog is None:
            prog = self._programs[key] = self._build(key)
            self._uniforms[key] = frozenset(prog)
        return prog

    def uniforms(self, stages: dict, defines: dict) -> frozenset:
        """The uniforms the program reads, as recorded when it was built (built now if not yet)."""
        self.get(stages, defines)
        return self._uniforms[program_key(stages, defines)]

    def _build(self, key: tuple):
        stages, defines = dict(key[0]), dict(key[1])
        if "comp" in stages:
            return self.shaders.compute(self.ctx, stages["comp"], defines)
        return self.shaders.program(self.ctx, stages, defines)

    def reload(self, geometry) -> None:
        """Recompile every program from its files. On an error the old programs stay, the new
        ones compiled so far are released, and the ShaderError propagates (the window shows it
        and keeps drawing)."""
        fresh = {}
        try:
            for key in self._programs:
                fresh[key] = self._build(key)
        except Exception:
            for prog in fresh.values():
                prog.release()
            raise
        self.release(geometry)
        self._programs = fresh
        self._uniforms = {key: frozenset(prog) for key, prog in fresh.items()}

    def files(self) -> set:
        return {f for p in self._programs.values() for f in p.extra["files"]}

    def live_uniforms(self) -> set[str]:
        """Every uniform the programs built so far read."""
        return set().union(*self._uniforms.values())

    def release(self, geometry) -> None:
        """Release every program (and the vertex arrays `geometry` made for each)."""
        for prog in self._programs.values():
            if isinstance(prog, moderngl.Program):
                geometry.forget_program(prog)
            prog.release()
        self._programs, self._uniforms = {}, {}
