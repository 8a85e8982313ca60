"""`lesson-app reference` records in the EXR's header how the truth was made (step, scene and its
file's hash, environment map, knobs, size, time, samples); `render --against-reference` refuses a
reference made for another frame (exit 2, one line naming what differs, nothing written), and
compares anyway with --force (one warning line). The number of samples is no mismatch."""

import hashlib
import json
import shutil

import numpy as np
import pytest

from lesson_app import images, resources
from lesson_app.cli import main
from lesson_app.steps import get_step
from test_bad_input_catalogue import fails_cleanly

BASE = ["--scene", "contact", "--size", "32x24", "--time", "0.25", "--set", "shadow_map_size=64"]


def _reference(tmp_path, *args, name="ref.exr", samples="2"):
    ref = tmp_path / name
    assert main(["reference", "--step", "pcf", *BASE, "--set", "kernel=7", "--samples", samples,
                 *args, "--out", str(ref)]) == 0
    return ref


def _render_args(tmp_path, ref, *args, step="pcf"):
    out = tmp_path / "out" / "x.png"
    out.parent.mkdir(exist_ok=True)
    return ["render", "--step", step, *BASE, "--set", "kernel=7", *args,
            "--against-reference", ref, "--out", out], out


def test_the_header_records_how_the_reference_was_made(tmp_path, capsys):
    ref = _reference(tmp_path, samples="3")
    header = images.read_exr(ref)[1]
    made = {k.split(".", 1)[1]: v for k, v in header.items() if k.startswith("lessonApp.")}
    knobs = get_step("pcf").knob_values(None, ["kernel=7", "shadow_map_size=64"]).values
    contact = (resources.scenes_dir() / "contact.toml").read_bytes()
    assert made["step"] == "pcf"
    assert made["scene"] == "contact"
    assert made["sceneSha256"] == hashlib.sha256(contact).hexdigest()
    assert json.loads(made["knobs"]) == knobs
    assert (made["size"], float(made["time"]), made["samples"]) == ("32x24", 0.25, "3")
    assert "environment" not in made


def test_the_same_frame_compares(tmp_path, capsys):
    ref = _reference(tmp_path)
    capsys.readouterr()
    args, out = _render_args(tmp_path, ref)
    assert main([str(a) for a in args]) == 0
    captured = capsys.readouterr()
    assert "RMSE" in captured.out and captured.err == ""
    assert out.exists()


@pytest.mark.parametrize("change, needles", [
    (dict(step="csm"), ["made for step 'pcf', this render is 'csm'"]),
    (dict(args=["--set", "kernel=9"]), ["made with kernel=7, this render has kernel=9"]),
    (dict(args=["--scene", "default"]), ["made for scene 'contact'", "this render's is 'default'"]),
    (dict(args=["--size", "48x32"]), ["made at 32x24, this render is 48x32"]),
    (dict(args=["--time", "0.5"]), ["made at t = 0.25 s, this render is at t = 0.5 s"]),
    (dict(args=["--frames", "2"]), ["made at t = 0.25 s, this render is at t = 0.28"]),  # the last frame
    (dict(args=["--set", "kernel=9", "--set", "depth_bias=0.01"]),
     ["made with kernel=7, this render has kernel=9", "made with depth_bias="]),
], ids=["step", "knob", "scene", "size", "time", "time of the last frame", "two knobs"])
def test_a_reference_for_another_frame_is_refused(tmp_path, capsys, change, needles):
    ref = _reference(tmp_path)
    capsys.readouterr()
    args, out = _render_args(tmp_path, ref, *change.get("args", []), step=change.get("step", "pcf"))
    fails_cleanly(capsys, args, out, "ref.exr:", *needles)


def test_force_compares_anyway_with_one_warning(tmp_path, capsys):
    ref = _reference(tmp_path)
    capsys.readouterr()
    args, out = _render_args(tmp_path, ref, "--set", "kernel=9", "--force")
    assert main([str(a) for a in args]) == 0
    captured = capsys.readouterr()
    warning = captured.err.strip().splitlines()
    assert len(warning) == 1 and "warning" in warning[0] and "kernel=9" in warning[0], captured.err
    assert "RMSE" in captured.out and out.exists()


def test_samples_are_no_mismatch(tmp_path, capsys):
    few, many = _reference(tmp_path, name="few.exr", samples="1"), _reference(tmp_path, name="many.exr", samples="4")
    capsys.readouterr()
    for ref in (few, many):
        args, _ = _render_args(tmp_path, ref)
        assert main([str(a) for a in args]) == 0
        assert capsys.readouterr().err == ""


def test_an_edited_scene_file_is_another_scene(tmp_path, capsys):
    scene = tmp_path / "room.toml"
    shutil.copy(resources.scenes_dir() / "contact.toml", scene)
    ref = tmp_path / "ref.exr"
    assert main(["reference", "--step", "shadow_map", "--scene", str(scene), "--size", "32x24",
                 "--samples", "1", "--out", str(ref)]) == 0
    scene.write_text(scene.read_text().replace("ambient = 0.1", "ambient = 0.2"))
    out = tmp_path / "out" / "x.png"
    out.parent.mkdir()
    fails_cleanly(capsys, ["render", "--step", "shadow_map", "--scene", scene, "--size", "32x24",
                           "--against-reference", ref, "--out", out], out,
                  "ref.exr:", "scene 'room'", "changed")


def test_another_environment_map_is_refused(tmp_path, capsys):
    ref = tmp_path / "ref.exr"
    env = ["--step", "env_split", "--scene", "contact", "--size", "32x24"]
    assert main(["reference", *env, "--env", "sky", "--samples", "4", "--out", str(ref)]) == 0
    assert json.loads(images.read_exr(ref)[1]["lessonApp.environment"]) == ["sky"]
    out = tmp_path / "out" / "x.png"
    out.parent.mkdir()
    fails_cleanly(capsys, ["render", *env, "--env", "white", "--against-reference", ref, "--out", out],
                  out, "ref.exr:", "made with environment 'sky', this render has 'white'")


def _old_reference(path, size=(32, 24)):
    """A reference as written before the header recorded anything: the channels alone."""
    h, w = size[1], size[0]
    images.save_exr(path, {"rgb": np.zeros((h, w, 3), np.float32), "V": np.ones((h, w), np.float32),
                           "A": np.ones((h, w), np.float32), "P": np.zeros((h, w, 3), np.float32),
                           "E": np.ones((h, w), np.float32)})


def test_a_reference_without_a_record_is_refused_unless_forced(tmp_path, capsys):
    ref = tmp_path / "old.exr"
    _old_reference(ref)
    args, out = _render_args(tmp_path, ref)
    fails_cleanly(capsys, args, out, "old.exr:", "no record", "--force")
    assert main([str(a) for a in args + ["--force"]]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "warning" in err[0] and "old.exr" in err[0], err
    assert out.exists()


def test_force_does_not_compare_pictures_of_different_sizes(tmp_path, capsys):
    ref = tmp_path / "old.exr"
    _old_reference(ref, (40, 30))
    args, out = _render_args(tmp_path, ref, "--force")
    fails_cleanly(capsys, args, out, "old.exr", "40x30", "32x24")
