"""The splits' disk cache (lesson_app/lights/environment/split_store.py): a second command reads the split a
first one computed, whatever the map's file is called; a changed map or setting misses; a file
that cannot be read back whole is computed again; `--explain` says which."""

import os
import subprocess
import sys

import numpy as np
import pytest

from lesson_app.lights.environment import split_store
from lesson_app.lights.environment.envmap import builtin
from lesson_app.lights.environment.cube import EnvMap
from lesson_app.lights.environment.envfile import save_cube
from lesson_app.lights.environment.split import SplitCache


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("LESSON_APP_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache" / "splits"


def _same(a, b):
    assert (a.face_size, a.threshold, a.splitter) == (b.face_size, b.threshold, b.splitter)
    assert np.array_equal(a.total_energy, b.total_energy)
    for x, y in zip(a.lights + a.dark, b.lights + b.dark, strict=True):
        assert (x.face, x.rect, x.texels) == (y.face, y.rect, y.texels)
        for f in ("solid_angle", "direction", "radiance", "energy"):
            assert np.array_equal(getattr(x, f), getattr(y, f)), f


def test_a_second_process_reads_the_split_the_first_computed(cache):
    env = EnvMap(builtin("studio", 32).faces, "first name")
    first, second = SplitCache(), SplitCache()  # two commands' caches
    a, how = first.get(env, 0.05)
    assert how is False and first.computed == 1 and len(list(cache.glob("*.npz"))) == 1
    renamed = EnvMap(env.faces.copy(), "another name")
    b, how = second.get(renamed, 0.05)  # the content decides, not the name
    assert how == "disk" and second.computed == 0
    _same(a, b)
    assert second.get(renamed, 0.05)[1] is True  # then this process's own


@pytest.mark.parametrize("change", ["threshold", "splitter", "texel", "face size"])
def test_a_changed_map_or_setting_misses(cache, change):
    env = EnvMap(builtin("studio", 32).faces, "m")
    SplitCache().get(env, 0.05)
    t, splitter, faces = 0.05, "greedy", env.faces.copy()
    if change == "threshold":
        t = 0.0500001
    elif change == "splitter":
        splitter = "median_cut"
    elif change == "texel":
        faces.reshape(-1, 3)[np.argmax(faces.reshape(-1, 3).sum(1))] *= 1.001  # the brightest texel
    else:
        faces = builtin("studio", 16).faces
    fresh = SplitCache()
    split, how = fresh.get(EnvMap(faces, "m"), t, splitter)
    assert how is False and fresh.computed >= 1


def test_a_file_cut_short_is_computed_again(cache):
    env = EnvMap(builtin("sky", 16).faces, "m")
    a, _ = SplitCache().get(env, 0.1)
    (path,) = cache.glob("*.npz")
    path.write_bytes(path.read_bytes()[:100])
    fresh = SplitCache()
    b, how = fresh.get(env, 0.1)
    assert how is False and fresh.computed == 1
    _same(a, b)
    assert SplitCache().get(env, 0.1)[1] == "disk"  # and written again, whole


def test_an_unwritable_cache_still_splits(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("LESSON_APP_CACHE", str(blocker))
    split, how = SplitCache().get(EnvMap(builtin("sky", 16).faces, "m"), 0.1)
    assert how is False and split.lights


def test_explain_says_the_second_render_read_the_split_from_disk(tmp_path):
    env_file = tmp_path / "map.exr"
    save_cube(env_file, builtin("stage", 32))
    run = dict(capture_output=True, text=True, timeout=300,
               env={**os.environ, "LESSON_APP_CACHE": str(tmp_path / "cache")})
    said = []
    for i in range(2):
        out = tmp_path / f"r{i}.png"
        p = subprocess.run([sys.executable, "-m", "lesson_app", "render", "--step", "env_split",
                            "--env", str(env_file), "--size", "64x36", "--out", str(out), "--explain"], **run)
        assert p.returncode == 0, p.stderr
        said.append(next(line for line in p.stdout.splitlines() if "lights from" in line))
    assert "disk cache" not in said[0] and "read from the disk cache" in said[1], said
