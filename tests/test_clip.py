"""`lesson-app clip`: a labelled clip of one step while a knob, the orbit or the time sweeps,
written as GIF or MP4 through imageio (lesson_app/clip.py)."""

import subprocess
import sys

import imageio.v2 as imageio
import numpy as np
import pytest

from lesson_app.clip import label_frame, parse_sweep
from lesson_app.errors import LessonError
from lesson_app.steps import get_step


def _clip(tmp_path, name, *args):
    out = tmp_path / name
    p = subprocess.run([sys.executable, "-m", "lesson_app", "clip", *args, "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    return p, out


def test_a_32_frame_gif_of_a_knob_sweep(tmp_path):
    p, out = _clip(tmp_path, "m.gif", "--step", "csm", "--sweep", "M=1:32", "--size", "160x90")
    assert p.returncode == 0, p.stderr
    frames = imageio.mimread(out)
    assert len(frames) == 32 and all(f.shape[:2] == (90, 160) for f in frames)
    # One progress line a frame where stderr is not a terminal, naming its value.
    lines = [line for line in p.stderr.splitlines() if line.startswith("clip: ")]
    assert len(lines) == 32 and lines[0].endswith("M = 1") and lines[-1].endswith("M = 32")
    first, last = (np.asarray(f)[..., :3].astype(int) for f in (frames[0], frames[-1]))
    band = slice(90 - 90 // 18 - 8, 90), slice(0, 40)  # the label, lower left
    text = slice(90 - 90 // 18 - 8, 90), slice(0, 160)
    # The label: a dark band with light text, and a different text on the last frame.
    assert (first[band] < 40).all(-1).mean() > 0.5 and (first[band] > 200).all(-1).any()
    assert np.abs(first[text] - last[text]).max() > 100
    # The picture above it changes with M (CSM's shadow appears as the series grows).
    assert np.abs(first[:60] - last[:60]).mean() > 1.0


def test_an_mp4_of_the_orbit_plays_with_its_frames(tmp_path):
    p, out = _clip(tmp_path, "o.mp4", "--step", "pcf", "--sweep", "orbit=0:90", "--frames", "8",
                   "--size", "97x55", "--fps", "8")
    assert p.returncode == 0, p.stderr
    reader = imageio.get_reader(out, format="FFMPEG")
    meta = reader.get_meta_data()
    assert reader.count_frames() == 8 and tuple(meta["size"]) == (98, 56)  # padded to even sizes
    assert meta["fps"] == pytest.approx(8.0)
    frames = [np.asarray(f, dtype=int) for f in reader]
    assert np.abs(frames[0][:40] - frames[-1][:40]).mean() > 2.0  # the view turned


def test_the_sweep_follows_the_knob():
    csm, filter_size = get_step("csm"), get_step("filter_size")
    assert parse_sweep("M=1:32", csm, 32).values == tuple(range(1, 33))
    assert parse_sweep("M=1:32", csm, 8).values[0] == 1 and parse_sweep("M=1:32", csm, 8).values[-1] == 32
    sizes = parse_sweep("shadow_map_size=64:1024", csm, 10).values
    assert sizes == (64, 128, 256, 512, 1024)  # powers of two, each once
    assert parse_sweep("filter=sat,mip", filter_size, 32).values == ("sat", "mip")
    t = parse_sweep("time=0:1", csm, 5)
    assert t.values == (0.0, 0.25, 0.5, 0.75, 1.0) and t.label(0.25) == "t = 0.25 s"
    assert parse_sweep("orbit=0:90", csm, 4).label(30.0) == "orbit 30 deg"


@pytest.mark.parametrize("sweep, says", [("Mm=1:4", "did you mean 'M'"), ("M", "WHAT=FROM:TO"),
                                         ("M=1:999", "M"), ("filter=sat:mip", "list its values"),
                                         ("time=0:nan", "finite"), ("orbit=a:b", "not a number"),
                                         ("M=3", "at least two")])
def test_a_bad_sweep_is_one_line(sweep, says):
    with pytest.raises(LessonError, match=says):
        parse_sweep(sweep, get_step("csm") if not sweep.startswith("filter") else get_step("filter_size"), 8)


def test_bad_options_exit_2_with_one_line(tmp_path):
    for args, says in ((["--sweep", "M=1:4", "--out", str(tmp_path / "x.avi")], ".gif or .mp4"),
                       (["--sweep", "M=1:4", "--frames", "1", "--out", str(tmp_path / "x.gif")], "--frames"),
                       (["--sweep", "M=1:4", "--fps", "0", "--out", str(tmp_path / "x.gif")], "--fps")):
        p = subprocess.run([sys.executable, "-m", "lesson_app", "clip", "--step", "csm", *args],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and says in p.stderr, p.stderr
        assert not any(tmp_path.iterdir())


def test_a_label_is_drawn_in_the_corner():
    rgb = np.full((54, 96, 3), 128, np.uint8)
    out = label_frame(rgb, "03 csm   M = 4")
    assert out.shape == rgb.shape
    assert (out[-3:, :5] < 40).all() and (out[:30] == 128).all()  # the band below, the rest untouched
