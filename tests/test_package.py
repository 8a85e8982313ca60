"""The package as a user gets it: a wheel built from this checkout, installed with its declared
dependencies into a virtual environment that sees no other site-packages, runs from another
folder (glsl/ and steps/ inside it). A dependency the code uses but pyproject.toml does not
declare fails here, and so does a dependency that prints on stderr in a normal run."""

import pkgutil
import subprocess
import sys
import venv
from pathlib import Path

import pytest

import lesson_app

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    work = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                    "-w", str(work / "dist"), str(ROOT)], check=True)
    wheel = next((work / "dist").glob("lesson_app-*.whl"))
    venv.create(work / "env", system_site_packages=False, with_pip=True)
    py = work / "env" / "bin" / "python"
    # The dependencies are resolved from the wheel's metadata alone (pip's cache makes it quick).
    subprocess.run([py, "-m", "pip", "install", "-q", "--disable-pip-version-check", str(wheel)],
                   check=True)
    elsewhere = work / "elsewhere"
    elsewhere.mkdir()
    return work, py, elsewhere


def _run(installed, *args, **kw):
    work, py, elsewhere = installed
    return subprocess.run([work / "env" / "bin" / "lesson-app", *args], cwd=elsewhere,
                          capture_output=True, text=True, **kw)


def test_the_environment_is_isolated(installed):
    work, py, elsewhere = installed
    flag = subprocess.run([py, "-c", "import sys; print(sys.prefix != sys.base_prefix, "
                                     "any('site-packages' in p and not p.startswith(sys.prefix) "
                                     "for p in sys.path))"],
                          capture_output=True, text=True, check=True).stdout.split()
    assert flag == ["True", "False"], flag


def test_every_module_imports_from_the_wheel(installed):
    work, py, elsewhere = installed
    names = [m.name for m in pkgutil.walk_packages(lesson_app.__path__, "lesson_app.")
             if m.name != "lesson_app.__main__"]  # that one runs the window
    assert len(names) > 40
    script = ("import importlib, sys\n"
              f"for name in {names!r}:\n"
              "    importlib.import_module(name)\n"
              "import lesson_app, lesson_app.resources as r\n"
              "print(lesson_app.__file__); print(r.glsl_dir()); print(r.steps_dir())\n")
    proc = subprocess.run([py, "-c", script], cwd=elsewhere, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert all(str(work / "env") in p for p in proc.stdout.split()), proc.stdout  # not this checkout


def test_walkthrough_runs_with_a_clean_stderr(installed):
    proc = _run(installed, "walkthrough", "--out", "w", "--size", "96x64", timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "", proc.stderr  # no traceback, no warning of a dependency
    out = installed[2] / "w"
    from lesson_app.steps import all_steps

    for step in all_steps():  # every step and every preset has its picture, and it is not empty
        for name in [step.tag] + [f"{step.tag}-{p}" for p in step.presets]:
            assert (out / f"{name}.png").stat().st_size > 500, name
    assert (out / "contact_sheet.png").is_file() and (out / "index.md").is_file()
    # A line a step while it works, the last one the files written.
    lines = proc.stdout.splitlines()
    steps = all_steps()
    assert [line.split("]")[0] for line in lines[:len(steps)]] == [f"[{i + 1}/{len(steps)}" for i in range(len(steps))]
    assert lines[-1].startswith("wrote ")


def test_reference_and_split_env_run_from_the_wheel(installed):
    # Embree (embreex through trimesh) and the environment split: the paths a walkthrough skips.
    proc = _run(installed, "reference", "--step", "pcf", "--size", "32x24", "--samples", "1",
                "--out", "ref.exr", timeout=300)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    proc = _run(installed, "split-env", "--env", "sky", "--threshold", "0.05", "--json", "s.json",
                timeout=300)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert (installed[2] / "s.json").stat().st_size > 100


def test_module_entry_point(installed):
    work, py, elsewhere = installed
    proc = subprocess.run([py, "-m", "lesson_app", "steps"], cwd=work, capture_output=True, text=True)
    assert proc.returncode == 0 and "shadow_map" in proc.stdout
