"""Scene files for the tests, built from a few parts: a camera, objects (a ground, boxes,
spheres, any shape), lights of a kind. The parts are dicts of the scene format's own keys
(docs/scenes.md), so that a test says what its scene holds and nothing it repeats; the
text is TOML, one key a line (tests/test_fuzz.py mutates it line by line)."""

from __future__ import annotations

import json
from pathlib import Path

DOWN = [0.0, -1.0, 0.0]
ORIGIN = [0.0, 0.0, 0.0]


def camera(position, target=ORIGIN, fov=None, **fields) -> dict:
    return {"position": list(position), "target": list(target),
            **({"fov": fov} if fov is not None else {}), **fields}


def ground(size=6.0, **fields) -> dict:
    """The square plane at y = 0 most test scenes stand on."""
    return {"shape": "plane", "size": [size, size], **fields}


def box(extents, position, **fields) -> dict:
    return {"shape": "box", "extents": list(extents), "position": list(position), **fields}


def sphere(radius, position, **fields) -> dict:
    return {"shape": "sphere", "radius": radius, "position": list(position), **fields}


def rect_light(position, width, intensity, direction=DOWN, **fields) -> dict:
    """A square rect light, facing down unless a `target` (or another direction) is given."""
    aim = {"target": fields.pop("target")} if "target" in fields else {"direction": list(direction)}
    return {"type": "rect", "position": list(position), **aim, "width": width, "height": width,
            "intensity": intensity, **fields}


def directional_light(direction, **fields) -> dict:
    return {"type": "directional", "direction": list(direction), **fields}


def value(v) -> str:
    """A TOML value as a user types it: booleans, numbers (nan, inf, -0.0, 1e+308 too),
    strings, arrays and inline tables."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"no TOML value for {v!r}")


def is_tables(v) -> bool:
    return isinstance(v, (list, tuple)) and bool(v) and all(isinstance(t, dict) for t in v)


def toml_text(scene: dict) -> str:
    """A scene dict as its file: the top table's values first, then each table ([camera]) and
    array of tables ([[objects]], [[lights]]) in the dict's order, one key a line."""
    lines = [f"{k} = {value(v)}" for k, v in scene.items() if not isinstance(v, dict) and not is_tables(v)]
    for key, v in scene.items():
        if isinstance(v, dict):
            lines += [f"[{key}]"] + [f"{k} = {value(x)}" for k, x in v.items()]
        elif is_tables(v):
            for table in v:
                lines += [f"[[{key}]]"] + [f"{k} = {value(x)}" for k, x in table.items()]
    return "\n".join(lines) + "\n"


def scene_text(camera: dict, objects=(), lights=(), **top) -> str:
    """The scene file: `top`'s keys (background, ambient, ...), [camera], then each object's
    and each light's table (a scene without lights has no `lights` key: the format's default)."""
    sections = {k: list(v) for k, v in (("objects", objects), ("lights", lights)) if v}
    return toml_text({**top, "camera": camera, **sections})


def write_scene(folder, name: str, camera: dict, objects=(), lights=(), **top) -> Path:
    """The scene written as `folder/name`; its path."""
    path = Path(folder) / name
    path.write_text(scene_text(camera, objects, lights, **top))
    return path
