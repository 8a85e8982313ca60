"""Render targets (and compute passes' storage buffers), pooled by name: a pass asks for "shadow_map" at 1024^2 R32F every frame and
gets the same texture back until the size or format changes. The pool counts the bytes it holds
so that a report can give the peak GPU texture memory of a frame. A name asked for at another
size keeps its previous textures aside (a few per name): lights of different map sizes that
share one set of targets (lights/budget.py) then neither reallocate them light after light nor
release a texture a later pass of the frame still reads."""

from __future__ import annotations

import ctypes
import ctypes.util
from dataclasses import dataclass, replace

import moderngl

# Textures of one name at other sizes or formats kept aside, at most this many per name.
ASIDE = 3
_BYTES = {"f1": 1, "f2": 2, "f4": 4, "u1": 1, "u2": 2, "u4": 4, "i4": 4, "nu2": 2}


_GL_TEXTURE_2D, _GL_DEPTH_COMPONENT32F, _GL_DEPTH_COMPONENT, _GL_FLOAT = 0x0DE1, 0x8CAC, 0x1902, 0x1406
_GL = []  # the platform's GL library, once looked up ([None] where none is found)


def _gl_library():
    if not _GL:
        lib = None
        # glvnd's dispatch library (any current context: EGL or GLX), the classic libGL, macOS's
        # framework, Windows' opengl32: each exports glTexImage2D (GL 1.0).
        for name in ("OpenGL", "GL", "opengl32"):
            path = ctypes.util.find_library(name)
            if path:
                try:
                    lib = ctypes.CDLL(path)
                    break
                except OSError:
                    continue
        _GL.append(lib)
    return _GL[0]


def float_depth_texture(ctx: moderngl.Context, size: tuple[int, int]) -> moderngl.Texture:
    """A depth texture of 32-bit floats. moderngl's depth textures are 24-bit fixed point: a depth
    written there is rounded to 2^-24, where a depth map in R32F keeps the float itself, and a
    receiver within that rounding of its caster would be tested otherwise than against the
    float map. So its storage is specified again as DEPTH_COMPONENT32F (glTexImage2D, a GL 1.0
    entry point every platform's GL library exports); where no library is found, it stays 24-bit."""
    tex = ctx.depth_texture(tuple(size))
    lib = _gl_library()
    if lib is not None:
        tex.use(0)  # bound to unit 0's TEXTURE_2D: what glTexImage2D re-specifies
        lib.glTexImage2D(_GL_TEXTURE_2D, 0, _GL_DEPTH_COMPONENT32F, int(size[0]), int(size[1]), 0,
                         _GL_DEPTH_COMPONENT, _GL_FLOAT, None)
        _ = ctx.error  # read, so that a refusal (the 24-bit storage stays) is not left pending
    return tex


def _spec_of(obj) -> tuple:
    """A texture's, renderbuffer's or buffer's spec as the pool writes it, for its byte count."""
    if isinstance(obj, moderngl.Buffer):
        return ("buf", obj.size)
    if isinstance(obj, moderngl.Renderbuffer):
        return ("depth", tuple(obj.size))
    if getattr(obj, "depth", False):
        return ("depth_texture", tuple(obj.size))
    size = tuple(obj.size)
    return ("tex", size[:2], obj.components, obj.dtype, False, size[2] if len(size) == 3 else 0)


# The size expressions a target may declare besides a (width, height): the frame's size, or a
# square whose side is a knob's value for the pass's light ("shadow_map_size").
FRAME = "frame"
KINDS = ("texture", "depth", "depth_texture", "buffer")


@dataclass(frozen=True)
class Target:
    """A texture (or storage buffer) a pass draws into, as the pass declares it before it runs
    (as Falcor's RenderPass::reflect): the graph sizes it and takes it from the pool, so that a
    frame's plan shows every target's size and format. `size`: FRAME, a knob's name (a square of
    that side), or (width, height); `divisor`: the size divided (rounded up), a reduced-resolution
    target; `per_light`: named with the pass's slot (each light's own, kept across frames).
    A depth renderbuffer, a depth texture or a buffer says so in `kind`; a buffer holds
    width x height x layers texels of `components` x `dtype`."""

    name: str
    size: object = FRAME
    components: int = 4
    dtype: str = "f4"
    layers: int = 0
    kind: str = "texture"
    per_light: bool = False
    divisor: int = 1

    def sized(self, size: tuple[int, int]) -> "Target":
        """This target at the (width, height) its size expression came to."""
        d = self.divisor
        return replace(self, size=(-(-int(size[0]) // d), -(-int(size[1]) // d)), divisor=1)

    @property
    def nbytes(self) -> int:
        w, h = self.size
        if self.kind in ("depth", "depth_texture"):
            return w * h * 4
        return w * h * max(self.layers, 1) * self.components * _BYTES[self.dtype]

    def describe(self) -> str:
        w, h = self.size
        shape = f"{w}x{h}" + (f"x{self.layers}" if self.layers else "")
        fmt = "depth" if self.kind in ("depth", "depth_texture") else f"{self.components}x{self.dtype}"
        return f"{shape} {fmt}" + ("" if self.kind in ("texture", "depth") else f" ({self.kind})")


class TexturePool:
    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._textures: dict[str, tuple[tuple, object]] = {}
        self._aside: dict[str, dict[tuple, object]] = {}  # name -> {spec: texture}, oldest first
        self._doomed: list = []  # dropped from aside, released at the frame's end
        self._used: set = set()  # (name, spec) asked for during this frame
        self._framebuffers: dict[tuple, moderngl.Framebuffer] = {}
        self.peak_bytes = 0

    def texture(self, name: str, size: tuple[int, int], components: int = 4, dtype: str = "f4",
                *, linear: bool = False, layers: int = 0) -> moderngl.Texture:
        def make():
            if layers:
                tex = self.ctx.texture_array((*size, layers), components, dtype=dtype)
            else:
                tex = self.ctx.texture(tuple(size), components, dtype=dtype)
            f = moderngl.LINEAR if linear else moderngl.NEAREST
            tex.filter = (f, f)
            tex.repeat_x = tex.repeat_y = False  # clamp to edge: kernels at the border reuse edge texels
            return tex

        return self._pooled(name, ("tex", tuple(size), components, dtype, linear, layers), make)

    def depth(self, name: str, size: tuple[int, int]) -> moderngl.Renderbuffer:
        return self._pooled(name, ("depth", tuple(size)), lambda: self.ctx.depth_renderbuffer(tuple(size)))

    def depth_texture(self, name: str, size: tuple[int, int]) -> moderngl.Texture:
        """A 32-bit float depth texture, nearest filtering, clamped (a shadow atlas)."""
        def make():
            tex = float_depth_texture(self.ctx, size)
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
            tex.repeat_x = tex.repeat_y = False
            return tex

        return self._pooled(name, ("depth_texture", tuple(size)), make)

    def buffer(self, name: str, nbytes: int) -> moderngl.Buffer:
        """A storage buffer of `nbytes` (a compute pass's work space), pooled as the textures."""
        return self._pooled(name, ("buf", int(nbytes)), lambda: self.ctx.buffer(reserve=int(nbytes)))

    def allocate(self, name: str, target: Target):
        """The pooled object a sized Target declares, under `name`."""
        if target.kind == "depth":
            return self.depth(name, target.size)
        if target.kind == "depth_texture":
            return self.depth_texture(name, target.size)
        if target.kind == "buffer":
            return self.buffer(name, target.nbytes)
        return self.texture(name, target.size, target.components, target.dtype, layers=target.layers)

    def _pooled(self, name: str, spec: tuple, make):
        """The name's object if it has `spec`, else one of `spec` kept aside, else a new one."""
        self._used.add((name, spec))
        held = self._textures.get(name)
        if held and held[0] == spec:
            return held[1]
        kept = self._swap(name, spec)
        if kept is not None:
            return kept
        obj = make()
        self._textures[name] = (spec, obj)
        self.peak_bytes = max(self.peak_bytes, self.bytes())
        return obj

    def _swap(self, name: str, spec: tuple):
        """The name's current texture set aside; the one of `spec` back from aside, if kept."""
        held = self._textures.pop(name, None)
        aside = self._aside.setdefault(name, {})
        if held is not None:
            aside[held[0]] = held[1]
        kept = aside.pop(spec, None)
        if kept is not None:
            self._textures[name] = (spec, kept)
        while len(aside) > ASIDE:
            # Released when the frame ends (end_frame): a pass after this one may still read
            # it (the shadow-map inset reads the first light's map).
            self._doomed.append(aside.pop(next(iter(aside))))
        return kept

    def end_frame(self) -> None:
        """Release what was dropped during the frame, and what lies aside unused by it (a knob
        changed between frames: its old targets go, as they did before any were kept aside)."""
        for name, aside in self._aside.items():
            for spec in [k for k in aside if (name, k) not in self._used]:
                self._doomed.append(aside.pop(spec))
        doomed, self._doomed, self._used = self._doomed, [], set()
        for obj in doomed:
            self._release_object(obj)

    def framebuffer(self, colors: list, depth=None) -> moderngl.Framebuffer:
        key = (tuple(c.glo for c in colors), depth.glo if depth is not None else 0)
        fbo = self._framebuffers.get(key)
        if fbo is None:
            fbo = self._framebuffers[key] = self.ctx.framebuffer(colors, depth)
        return fbo

    def park(self) -> None:
        """Bind a framebuffer that outlives the others. moderngl re-binds the framebuffer that
        was bound when it creates a new one; if that one was released, GL_INVALID_OPERATION."""
        # One per context, shared by every pool, kept on the context itself (a table keyed by
        # id(ctx) could hand a later context the framebuffer of a released one).
        extra = self.ctx.extra if isinstance(self.ctx.extra, dict) else {}
        if "parking" not in extra:
            extra["parking"] = self.ctx.framebuffer([self.ctx.renderbuffer((1, 1))])
            self.ctx.extra = extra
        extra["parking"].use()

    def held(self) -> dict:
        """Each name's current texture (or buffer): what the frame's passes read."""
        return {name: obj for name, (_, obj) in self._textures.items()}

    def sizes(self, name: str) -> set[int]:
        """The widths of every texture kept under `name`, the current one and those set aside
        for reuse (a frame of lights with maps of several sizes keeps one of each)."""
        specs = [self._textures[name][0]] if name in self._textures else []
        specs += list(self._aside.get(name, {}))
        return {spec[1][0] for spec in specs if spec[0] == "tex"}

    def bytes(self) -> int:
        total = 0
        specs = [spec for spec, _ in self._textures.values()]
        specs += [spec for aside in self._aside.values() for spec in aside]
        specs += [_spec_of(obj) for obj in self._doomed]
        for spec in specs:
            if spec[0] == "tex":
                _, (w, h), comps, dtype, _, layers = spec
                total += w * h * comps * _BYTES[dtype] * max(layers, 1)
            elif spec[0] == "buf":
                total += spec[1]
            else:  # a depth renderbuffer or depth texture: 4 bytes a texel
                total += spec[1][0] * spec[1][1] * 4
        return total

    def release(self, name: str) -> None:
        held = self._textures.pop(name, None)
        for obj in self._aside.pop(name, {}).values():
            self._release_object(obj)
        if held is not None:
            self._release_object(held[1])

    def _release_object(self, obj) -> None:
        glo = obj.glo
        # A buffer's name is of another namespace than the framebuffers' attachments'.
        doomed = [] if isinstance(obj, moderngl.Buffer) else [
            k for k in self._framebuffers if glo in k[0] or k[1] == glo]
        if doomed:
            self.park()
        for key in doomed:
            self._framebuffers.pop(key).release()
        obj.release()

    def release_all(self) -> None:
        self.end_frame()
        for name in list(self._textures) + list(self._aside):
            self.release(name)
        if self._framebuffers:
            self.park()
        for fbo in self._framebuffers.values():
            fbo.release()
        self._framebuffers.clear()
