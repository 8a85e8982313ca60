"""One frame as its passes share it: the time, the drawn instances, each light's frustum and
casters, the resources by key (name, light), what each pass took and why it ran, was cached or
was skipped; and, once drawn, its outputs read back as arrays."""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from lesson_app.passes.base import Key, Pass, PassIO


class FinalView:
    """The frame's resources once it is drawn, by name: each name's last written value (the
    last light's map where several lights drew one); `Frame.resource` asks for one light's."""

    def __init__(self, store: dict, latest: dict):
        self._store, self._latest = store, latest

    def __getitem__(self, name: str):
        if name not in self._latest:
            raise KeyError(name)
        return self._store[self._latest[name]]

    def get(self, name: str, default=None):
        return self[name] if name in self._latest else default

    def __contains__(self, name: str) -> bool:
        return name in self._latest


@dataclass
class Frame:
    """What one frame's passes share: the time, the drawn instances, each light's frustum,
    the resources by key (name, light), and each pass's time in ms."""

    t: float
    size: tuple[int, int]
    instances: list
    frusta: dict
    store: dict = field(default_factory=dict)  # resource key (name, light) -> texture
    values: dict = field(default_factory=dict)  # scalars passes hand on (the SAT's scale)
    ms: dict = field(default_factory=dict)
    ran: list = field(default_factory=list)  # (pass, status, reason)
    camera: dict = field(default_factory=dict)
    lights: list = field(default_factory=list)  # the lights shaded, as the step sees them
    environment: tuple | None = None  # (environment light, map, split) in the environment steps
    light_groups: object = None  # lights/environment/light_groups.py LightGroups: what the frame's lights are
    caster_sets: dict = field(default_factory=dict)  # light -> the casters inside its frustum
    latest: dict = field(default_factory=dict, repr=False)  # name -> the key last written
    signed: dict = field(default_factory=dict, repr=False)  # key -> the signature of what it holds
    # (pass, pool name, sized gpu/textures.py Target) for each target the graph allocated a pass
    allocations: list = field(default_factory=list, repr=False)
    io: PassIO | None = field(default=None, repr=False)  # while a pass runs: what it may touch

    @property
    def targets(self):
        """While a pass runs, its PassIO; otherwise the drawn frame's FinalView."""
        return self.io if self.io is not None else FinalView(self.store, self.latest)

    def resource(self, name: str, light: str | None = None):
        return self.store[(name, light)]

    @contextmanager
    def running(self, p: Pass):
        """While `p` runs, frame.targets is its PassIO."""
        self.io = PassIO(self.store, p, self.latest)
        try:
            yield self
        finally:
            self.io = None

    def put(self, key: Key, value) -> None:
        """Place a resource (one kept from an earlier frame) under its key."""
        self.store[key] = value
        self.latest[key[0]] = key
    budget: list = field(default_factory=list)  # lights/budget.LightBudget per light, if any

    def casters(self, light_name: str) -> list:
        return self.caster_sets.get(light_name, [])

    def read(self) -> dict[str, np.ndarray]:
        """The frame's outputs as arrays, top row first: rgb (H, W, 3) linear, V and A (H, W),
        P (H, W, 3) world position (0 on the background), E (H, W) the unshadowed direct
        irradiance's luminance (where it is 0 no light reaches the point, shadow or not);
        display (H, W, 3), what is shown: rgb after exposure and tone mapping, before sRGB."""
        w, h = self.size
        color = np.frombuffer(self.targets["color"].read(), dtype="f4").reshape(h, w, 4)[::-1]
        pos = np.frombuffer(self.targets["gbuffer_position"].read(), dtype="f4").reshape(h, w, 4)[::-1]
        vis = np.frombuffer(self.targets["visibility"].read(), dtype="f4").reshape(h, w, 4)[::-1]
        display = np.frombuffer(self.targets["display"].read(), dtype="f4").reshape(h, w, 4)[::-1]
        a = (pos[..., 3] > 0.5).astype(np.float32)
        return {"rgb": np.ascontiguousarray(color[..., :3]), "V": np.ascontiguousarray(color[..., 3]),
                "display": np.ascontiguousarray(display[..., :3]),
                "A": a, "P": np.ascontiguousarray(pos[..., :3] * a[..., None]),
                "E": np.ascontiguousarray(vis[..., 1] * a)}

    def read_target(self, name: str, components: int = 4) -> np.ndarray:
        """Any screen-sized float target, top row first."""
        w, h = self.size
        return np.frombuffer(self.targets[name].read(), dtype="f4").reshape(h, w, components)[::-1]
