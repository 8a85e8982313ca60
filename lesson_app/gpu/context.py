"""The GPU context: headless (EGL on Linux, CGL on macOS, WGL on Windows), or a window's
(glfw). Everything above this module takes a `Gpu` and never asks where its context came from
(one renderer, two front ends)."""

from __future__ import annotations

import os
from dataclasses import dataclass

import moderngl

from lesson_app.errors import LessonError
from lesson_app.gpu.shaders import ShaderLoader
from lesson_app.gpu.timing import Timer, choose_clock
from lesson_app import resources

# The floor: classrooms have Macs, and macOS stops at OpenGL 4.1 core. Compute shaders (4.3)
# are used where present, with a fragment-shader path below that (chosen in `Gpu.compute`).
GL_FLOOR = 330
GL_COMPUTE = 430
_SOFTWARE = ("llvmpipe", "softpipe", "swiftshader", "software")


@dataclass
class Gpu:
    ctx: moderngl.Context
    compute: bool  # compute shaders in use (4.3+ and not forced off)
    shaders: ShaderLoader
    timer: Timer

    @property
    def renderer(self) -> str:
        return self.ctx.info.get("GL_RENDERER", "?")

    @property
    def gl_version(self) -> str:
        return self.ctx.info.get("GL_VERSION", "?")

    @property
    def software(self) -> bool:
        return any(s in self.renderer.lower() for s in _SOFTWARE)

    def describe(self) -> dict:
        return {"renderer": self.renderer, "gl_version": self.gl_version,
                "compute": self.compute, "clock": self.timer.clock}


def wrap(ctx: moderngl.Context, *, no_compute: bool = False, clock: str = "auto") -> Gpu:
    """A Gpu around an existing context (the window's, or a headless one)."""
    if ctx.version_code < GL_FLOOR:
        raise LessonError(f"OpenGL {GL_FLOOR // 100}.{GL_FLOOR % 100 // 10} core is needed, the "
                          f"driver gives {ctx.version_code // 100}.{ctx.version_code % 100 // 10} "
                          f"({ctx.info.get('GL_RENDERER', '?')}); update the graphics driver or "
                          "install Mesa (apt-get install libgl1-mesa-dri)")
    no_compute = no_compute or os.environ.get("LESSON_APP_NO_COMPUTE", "") not in ("", "0")
    gpu = Gpu(ctx=ctx, compute=ctx.version_code >= GL_COMPUTE and not no_compute,
              shaders=ShaderLoader(resources.glsl_dir()), timer=None)
    gpu.timer = Timer(ctx, choose_clock(clock, gpu.software))
    return gpu


# How each desktop makes a context without a window: EGL on Linux (Mesa's or a GPU driver's);
# moderngl's default elsewhere (CGL on macOS, WGL on Windows, through an invisible window).
# What is missing when it fails, said in the platform's own terms.
HEADLESS = {
    "linux": ({"backend": "egl"}, "EGL",
              "install Mesa's EGL and drivers (apt-get install libegl1 libgl1-mesa-dri) or a GPU driver with EGL"),
    "darwin": ({}, "CGL",
               "macOS provides OpenGL 4.1 core from 10.9 on; on a virtual machine without a GPU it may be missing"),
    "win32": ({}, "WGL",
              "update the graphics driver (a remote desktop or a virtual machine without a GPU may offer "
              "only OpenGL 1.1; Mesa's llvmpipe opengl32.dll beside python.exe is a software fallback)"),
}


def headless_backend(platform: str) -> tuple[dict, str, str]:
    """(create_context's keyword arguments, the backend's name, what to do when it fails) for a
    sys.platform value; other Unixes (the BSDs) as Linux."""
    for prefix in ("linux", "darwin", "win32"):
        if platform.startswith(prefix):
            return HEADLESS[prefix]
    return HEADLESS["linux"]


def headless(*, no_compute: bool = False, clock: str = "auto", platform: str | None = None) -> Gpu:
    import sys

    kwargs, name, remedy = headless_backend(platform or sys.platform)
    try:
        ctx = moderngl.create_context(standalone=True, require=GL_FLOOR, **kwargs)
    except Exception as e:  # moderngl/glcontext raise plain Exceptions with the loader's text
        detail = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise LessonError(
            f"no headless OpenGL {GL_FLOOR // 100}.3 core context through {name} ({detail}); "
            f"{remedy}") from None
    return wrap(ctx, no_compute=no_compute, clock=clock)
