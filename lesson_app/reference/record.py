"""What a reference EXR records in its header about how it was made, and the check of a render
against that record (`render --against-reference`): string attributes `lessonApp.*` holding the
step, the scene's name and the SHA-256 of its file, the environment maps (a built-in's name, a
file's SHA-256), every knob's value (JSON), the size, the time and the samples. A reference for
another frame gives an RMSE that means nothing; the number of samples changes only its noise."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from lesson_app import resources
from lesson_app.errors import LessonError
from lesson_app.resources import display_path

PREFIX = "lessonApp."
RECORDED = ("step", "scene", "sceneSha256", "knobs", "size", "time")  # and environment, samples


def _sha256(path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def _scene_file(job) -> Path | None:
    """The TOML file the job's scene came from, resolved as load_scene resolves --scene."""
    source = job.scene_source if job.scene_source is not None else job.scene.name
    path = Path(source)
    if path.suffix != ".toml" and not path.exists():
        path = resources.scenes_dir() / f"{source}.toml"
    return path if path.is_file() else None


def _environments(job) -> list | None:
    from lesson_app.lights.environment.envmap import BUILTINS

    light = job.scene.environment_light()
    if light is None:
        return None
    maps = [light.map]
    return [m if m in BUILTINS else {"file": Path(m).name, "sha256": _sha256(m)} for m in maps]


def made_with(job, samples: int | None = None) -> dict[str, str]:
    """The header attributes that say how a frame of `job` was made."""
    scene_file = _scene_file(job)
    record = {"step": job.step.id, "scene": job.scene.name,
              "sceneSha256": (_sha256(scene_file) if scene_file else None) or "unknown",
              "knobs": json.dumps(job.knobs.values, default=str),
              "size": f"{job.size[0]}x{job.size[1]}", "time": repr(float(job.time))}
    envs = _environments(job)
    if envs is not None:
        record["environment"] = json.dumps(envs)
    if samples is not None:
        record["samples"] = str(samples)
    return {PREFIX + k: v for k, v in record.items()}


def _value(v) -> str:
    return str(v).lower() if isinstance(v, bool) else str(v)


def _env_text(envs) -> str:
    if not envs:
        return "none"
    return ", ".join(f"'{e}'" if isinstance(e, str) else f"'{e['file']}' (sha256 {str(e['sha256'])[:12]})"
                     for e in envs)


def _same_env(a, b) -> bool:
    """Built-in maps by name, files by content (a copy elsewhere is the same map)."""
    if not a or not b:
        return not a and not b
    return len(a) == len(b) and all(
        x == y if isinstance(x, str) or isinstance(y, str) else x.get("sha256") == y.get("sha256")
        for x, y in zip(a, b))


def differences(recorded: dict[str, str], now: dict[str, str]) -> list[str]:
    """What differs between a reference's record and this render's, in words; the number of
    samples is no difference (more samples are the same truth, less noisy)."""
    rec = {k[len(PREFIX):]: v for k, v in recorded.items() if k.startswith(PREFIX)}
    cur = {k[len(PREFIX):]: v for k, v in now.items()}
    if rec["step"] != cur["step"]:  # its knobs differ too; the step says it all
        return [f"made for step '{rec['step']}', this render is '{cur['step']}'"]
    out = []
    if rec["sceneSha256"] != cur["sceneSha256"]:
        if rec["scene"] != cur["scene"]:
            out.append(f"made for scene '{rec['scene']}', this render's is '{cur['scene']}'")
        else:
            out.append(f"made for scene '{rec['scene']}' as it was: its file changed since "
                       f"(sha256 {rec['sceneSha256'][:12]}, now {cur['sceneSha256'][:12]})")
    envs = [json.loads(x["environment"]) if "environment" in x else None for x in (rec, cur)]
    if not _same_env(*envs):
        out.append(f"made with environment {_env_text(envs[0])}, this render has {_env_text(envs[1])}")
    knobs_then, knobs_now = json.loads(rec["knobs"]), json.loads(cur["knobs"])
    for name in [*knobs_then, *(n for n in knobs_now if n not in knobs_then)]:
        a, b = knobs_then.get(name), knobs_now.get(name)
        if name not in knobs_now:
            out.append(f"made with {name}={_value(a)}, this render's step has no knob '{name}'")
        elif name not in knobs_then:
            out.append(f"made before the step had knob '{name}' (this render has {name}={_value(b)})")
        elif a != b:
            out.append(f"made with {name}={_value(a)}, this render has {name}={_value(b)}")
    if rec["size"] != cur["size"]:
        out.append(f"made at {rec['size']}, this render is {cur['size']}")
    if float(rec["time"]) != float(cur["time"]):
        out.append(f"made at t = {rec['time']} s, this render is at t = {cur['time']} s")
    return out


def check_made_for(path, ref: dict, job, force: bool = False) -> str | None:
    """Raise a LessonError when the reference was made for another frame than `job`'s (or does
    not say), unless `force`: then the warning to show is returned. Pictures of different sizes
    cannot be compared at all, forced or not."""
    name = display_path(Path(path))
    recorded = ref.get("made_with") or {}
    missing = [k for k in RECORDED if PREFIX + k not in recorded]
    if len(missing) == len(RECORDED):
        problem = "no record of how it was made (not written by `lesson-app reference`, or by an older version)"
    elif missing:
        problem = f"an incomplete record of how it was made (no {', '.join(missing)})"
    else:
        try:
            problem = "; ".join(differences(recorded, made_with(job)))
        except (ValueError, TypeError, AttributeError):  # json or float of a hand-edited header
            problem = "an unreadable record of how it was made"
    if problem and not force:
        raise LessonError(f"{name}: {problem}; make it again for this frame, or give --force to compare anyway")
    (h, w), (rw, rh) = ref["V"].shape, job.size
    if (w, h) != (rw, rh):
        raise LessonError(f"{name}: the reference is {w}x{h}, this render {rw}x{rh}: render at the same --size")
    return f"{name}: {problem} (compared anyway: --force)" if problem else None
