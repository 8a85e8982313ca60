"""Every step on OpenGL 4.1 core, the version macOS stops at: no compute shaders, no GLSL above
4.10. Mesa is told to offer no more (tests/gl41_child.py, in a process of its own), every step's
picture is held to the golden made on 4.5 with compute shaders, every preset renders; and no
shader asks for more than its path declares."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from lesson_app.resources import glsl_dir

TESTS = Path(__file__).parent
LIMIT_41 = {"MESA_GL_VERSION_OVERRIDE": "4.1", "MESA_GLSL_VERSION_OVERRIDE": "410"}


@pytest.fixture(scope="module")
def on_41():
    env = {**os.environ, **LIMIT_41, "PYTHONPATH": os.pathsep.join(
        [str(TESTS), *filter(None, [os.environ.get("PYTHONPATH")])])}
    p = subprocess.run([sys.executable, str(TESTS / "gl41_child.py")], capture_output=True,
                       text=True, timeout=900, env=env)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout)


def test_the_context_is_41_core_without_compute(on_41):
    assert on_41["version_code"] == 410 and on_41["compute"] is False


def test_every_step_matches_its_golden_on_41(on_41):
    assert len(on_41["goldens"]) >= 12
    off = {tag: r["compare"] for tag, r in on_41["goldens"].items() if not r["ok"]}
    assert not off, off


def test_every_preset_renders_on_41(on_41):
    assert len(on_41["presets"]) >= 20
    assert all(on_41["presets"].values()), [k for k, ok in on_41["presets"].items() if not ok]


def _versions():
    for path in sorted(glsl_dir().rglob("*")):
        if path.suffix in (".vert", ".frag", ".geom", ".comp", ".glsl") and path.is_file():
            text = path.read_text()
            m = re.search(r"^#version (\d+)", text, re.M)
            yield path, (int(m.group(1)) if m else None), text


def test_no_shader_asks_for_more_than_its_path():
    """Compute shaders (.comp) are the 4.3 path, used only where the context has them; every
    other stage compiles as GLSL 4.10 at most, and nothing enables an extension (which a 4.1
    driver may lack)."""
    seen = 0
    for path, version, text in _versions():
        assert "#extension" not in text, f"{path.name}: enables an extension"
        if version is None:
            assert path.suffix == ".glsl", f"{path.name}: no #version"  # an include
        elif path.suffix == ".comp":
            assert version == 430, path.name
        else:
            assert version <= 410, f"{path.name}: #version {version}"
            seen += 1
    assert seen >= 25
