"""What a pass may use while it is built and while it runs, and nothing else of the renderer:
the GL context and the GPU's objects (texture pool, program cache, geometry), the step and the
scene it draws, and the knob values (the frame's, or a light's own under a per-light budget).
A pass's inputs and outputs are the frame's resources (passes/base.py, PassIO); what it needs
to draw them is this."""

from __future__ import annotations


class PassContext:
    """One renderer's view for its passes. Its members are the whole surface a pass sees."""

    def __init__(self, renderer):
        self._renderer = renderer

    @property
    def gl(self):
        """The moderngl context."""
        return self._renderer.ctx

    @property
    def gpu(self):
        """The shared GPU state: its capabilities (compute shaders), shader sources, timer."""
        return self._renderer.gpu

    @property
    def pool(self):
        """The texture and framebuffer pool (gpu/textures.py)."""
        return self._renderer.pool

    @property
    def geometry(self):
        """The meshes on the GPU and the full-screen and layered draws (gpu/geometry.py)."""
        return self._renderer.geometry

    @property
    def env_cache(self):
        """The environment map's cube texture on the GPU (lights/environment/lighting.py)."""
        return self._renderer.env_cache

    @property
    def step(self):
        return self._renderer.step

    @property
    def scene(self):
        return self._renderer.scene

    @property
    def knobs(self):
        """The frame's knob values (knobs.KnobValues)."""
        return self._renderer.knobs

    def knobs_for(self, light):
        """The knob values one light's passes read: the frame's, with the light's own map size
        and Fourier terms where a per-light budget gives it them (lights/budget.py)."""
        return self._renderer.knobs_for(light)

    @property
    def uses_environment(self) -> bool:
        """Whether the frame is lit by an environment map (its background drawn from it)."""
        return self._renderer.uses_environment

    @property
    def skip_unreached(self) -> bool:
        """Whether a soft light skips the pixels another light is known to reach."""
        return self._renderer.skip_unreached

    def program(self, stages: dict, defines: dict | None = None):
        """A linked program from the cache, with the step's enum #defines and `defines`."""
        return self._renderer.program(stages, defines)

    def compute(self, rel: str, defines: dict | None = None):
        return self._renderer.compute(rel, defines)

    def bind_textures(self, prog, frame, units: dict[str, str]) -> None:
        """Bind the frame's resources to the program's samplers (sampler -> resource name)."""
        self._renderer.bind_textures(prog, frame, units)
