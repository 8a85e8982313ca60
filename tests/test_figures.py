"""`lesson-app figures`: every figure is made, and its numbers are the project's own (step 2's
shader for the 13/25 example, the reference series for the Fourier plot, the frame's textures
and light_debug for slides 2.3-2.5, split_env's lights for the environment split, and step 6's
renderer, one light at a time, for the summary)."""

import shutil
import sys
import types

import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from lesson_app import cli, headless
from lesson_app.figures import command, environment_split, environment_sum, pcf_example, registry
from lesson_app.figures.env_cross import rect_in_cross
from lesson_app.figures.filter_then_test import box_filter
from lesson_app.figures.frames import FigureContext
from lesson_app.figures.pcf_probe import pcf_visibility
from lesson_app.gpu.shaders import ShaderLoader
from lesson_app.lights.environment.envmap import LUMINANCE, cube_cross, load_env
from lesson_app.lights.environment.light_groups import group as group_lights
from lesson_app.lights.environment.split import split_env
from lesson_app.reference import fourier
from lesson_app.resources import glsl_dir
from lesson_app.steps import get_step


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    args = cli.build_parser().parse_args(["figures", "--out", str(out), "--quick"])
    by_name = {entry.name: (entry, m, path) for entry, m, path in command.run(args)}
    assert headless.shared_gpu().ctx.error == "GL_NO_ERROR"
    return out, by_name


def data(made, name):
    return made[1][name][1].data


def test_every_figure_is_written_and_indexed(made):
    out, by_name = made
    assert set(by_name) == {e.name for e in registry.FIGURES}
    index = (out / "index.md").read_text(encoding="utf-8")
    for entry, m, path in by_name.values():
        assert path == out / f"{entry.name}.png"
        img = np.asarray(Image.open(path).convert("L"), dtype=np.float64)
        assert img.shape[0] > 200 and img.shape[1] > 300
        assert img.std() > 10  # a picture, not a blank page
        assert f"]({path.name})" in index and entry.slide in index and m.caption in index


def test_pcf_example_is_13_of_25_by_step_2s_shader(made):
    d = data(made, "pcf_worked_example")
    assert d["V"] == pytest.approx(0.52, abs=1e-6) and d["lit"] == 13
    # The per-texel marks are the shader's too, and the binary test of slide 2.3.1.
    np.testing.assert_array_equal(d["tests"], fourier.step_function(d["receiver"], d["depths"]))


def test_the_probe_computes_with_step_2s_file(gpu, tmp_path):
    # Another map: another answer, the box average of the binary test (edges clamped).
    rng = np.random.default_rng(3)
    depths = rng.random((9, 9))
    v = pcf_visibility(depths, [(4, 4), (0, 8)], 0.5, kernel=5)
    rows = np.clip(np.arange(-2, 3), 0, 8)
    corner = depths[np.ix_(rows, np.clip(np.arange(6, 11), 0, 8))]
    assert v == pytest.approx([(depths[2:7, 2:7] >= 0.5).mean(), (corner >= 0.5).mean()], abs=1e-6)
    # And the figure's answer is whatever glsl/02_pcf/visibility.frag says: with an edited copy
    # of the shaders, the worked example changes with it.
    shutil.copytree(glsl_dir(), tmp_path / "glsl")
    frag = tmp_path / "glsl" / "02_pcf" / "visibility.frag"
    frag.write_text(frag.read_text().replace("return lit / total;", "return 0.25;"))
    saved = gpu.shaders
    gpu.shaders = ShaderLoader(tmp_path / "glsl")
    try:
        edited = pcf_example.make(FigureContext(quick=True))
    finally:
        gpu.shaders = saved
    plt.close(edited.figure)
    assert edited.data["V"] == pytest.approx(0.25) and (edited.data["tests"] == 0.25).all()


def test_fourier_curves_are_the_reference_series(made):
    d = data(made, "fourier_series")
    fig = made[1]["fourier_series"][1].figure
    plotted = [np.asarray(line.get_ydata()) for ax in fig.axes for line in ax.get_lines()]
    expected = []
    for alpha, series in d["pure"].items():
        for M, y in series.items():
            ref = fourier.fourier_step(d["x"], 0.0, M, alpha, squeeze_depths=False)
            np.testing.assert_allclose(y, ref, atol=1e-12)
            expected.append(ref)
    for M, y in d["squeezed"].items():
        ref = fourier.fourier_step(d["d"], d["z"], M, d["alpha"])
        np.testing.assert_allclose(y, ref, atol=1e-12)
        expected.append(ref)
    assert len(expected) == 3 * 5 and set(d["pure"]) == {0.0, d["alpha"]}
    for ref in expected:  # each one is drawn
        assert any(p.shape == ref.shape and np.allclose(p, ref, atol=1e-12) for p in plotted)
    # The squeeze keeps d - z off the wrap: with M = 16, a receiver behind a blocker near the
    # far end stays dark, where the pure series comes back to 1/2.
    at_wrap = np.argmin(np.abs(d["x"] - 1))
    assert d["squeezed"][16][-1] < 0.05
    assert d["pure"][0.0][16][at_wrap] == pytest.approx(0.5, abs=1e-6)


def test_filter_then_test_on_a_real_scan_line(made):
    d = data(made, "filter_then_test")
    z, row, cols, k = d["z"], d["row"], d["columns"], d["kernel"]
    n, r = z.shape[0], k // 2
    assert (z[row] < 0.5).sum() > 10 and (z[row] < 1).sum() > 100  # blocker and ground
    # PCF from step 2's shader equals numpy's box filter of the binary test, on the real map.
    for j, c in enumerate(cols):
        window = z[np.ix_(np.clip(np.arange(row - r, row + r + 1), 0, n - 1),
                          np.clip(np.arange(c - r, c + r + 1), 0, n - 1))]
        oracle = fourier.step_function(d["d"][j], window).mean()
        assert d["pcf"][j] == pytest.approx(oracle, abs=1e-5)
    np.testing.assert_allclose(d["blurred"], box_filter(z, k)[row, cols], atol=1e-12)
    assert set(np.unique(d["filtered_test"])) <= {0.0, 1.0}
    np.testing.assert_array_equal(d["filtered_test"],
                                  fourier.step_function(d["d"], d["blurred"]))
    # The lesson: PCF is soft where filtering the depths first is binary, and they disagree.
    assert ((d["pcf"] > 0.05) & (d["pcf"] < 0.95)).sum() > 20
    assert np.abs(d["pcf"] - d["filtered_test"]).max() > 0.5


def test_csm_steps_are_the_frames_textures(made):
    d = data(made, "csm_rendering_steps")
    z, basis, filtered = d["z"], d["basis"], d["filtered"]
    M, k = d["knobs"]["M"], d["knobs"]["kernel"]
    assert basis.shape[0] >= (M + 1) // 2 and filtered.shape == basis.shape
    c = fourier.ck(M)
    s = fourier.squeeze_caster(z)
    assert {k for k, _ in d["shown"]} >= {1, M}
    for harmonic, phase in d["shown"]:  # layer l: (cos, sin) of k = 2l + 1, then of 2l + 2
        layer, second = divmod(harmonic - 1, 2)
        drawn = basis[layer, ..., 2 * second + (phase == "sin")]
        np.testing.assert_allclose(drawn, getattr(np, phase)(c[harmonic - 1] * s), atol=2e-5)
    # D_k is the k x k box blur of B_k (inside the map, away from its clamped border).
    inner = (slice(k, -k), slice(k, -k))
    blurred = box_filter(basis[0, ..., 0], k)
    np.testing.assert_allclose(filtered[0, ..., 0][inner], blurred[inner], atol=1e-4)
    V = d["V"]
    assert ((V > 0.05) & (V < 0.95)).mean() > 0.002 and (V < 0.1).any()


def test_pcf_against_mip_mapped_csm(made):
    d = data(made, "pcf_vs_csm_zoom")
    pcf, blur, mip = (v[d["window"]] for v in d["V"])
    penumbra = (pcf[:, 1:] > 0.05) & (pcf[:, 1:] < 0.95)
    assert penumbra.sum() > 300  # the window is on shadow edges

    def flat(v):  # neighbours with the same V: PCF's result is one value per texel
        return (np.abs(np.diff(v, axis=1)) < 1e-6)[penumbra].mean()

    assert flat(pcf) > 0.3 and flat(mip) < 0.05
    assert np.abs(pcf - blur).mean() < 0.05  # the same kernel, nearly the same shadow


def test_filter_size_diagram_numbers_are_the_steps(made):
    d = data(made, "filter_size_side_view")
    g = d["side_view"]
    z_avg, L, search_r, penumbra_r = d["debug"]
    assert 0.1 < L < 0.9 and penumbra_r > 0.5
    # The step's search box is the light seen from the receiver, cut by the near plane.
    assert g.search_near - g.texel == pytest.approx(g.search_geometric, rel=2e-3)
    # Its filter is the similar-triangle penumbra seen from the light's centre on the near plane.
    assert g.filter_near - g.texel == pytest.approx(g.penumbra_receiver * g.near / g.z_r, rel=2e-3)
    # CSM's average blocker depth is the brute-force one within the step's tested accuracy.
    assert d["z_avg"] < d["d"] and abs(d["z_avg"] - d["z_avg_brute"]) < 0.03
    assert d["blocker_share"] == pytest.approx(L, abs=0.1)


def test_environment_split_is_split_envs_lights_in_the_order_made(made):
    d = data(made, "environment_split")
    env, face, t = d["env"], d["face"], d["threshold"]
    split = split_env(load_env(environment_split.MAP), t)
    lights = [a.rect for a in split.lights if a.face == face]
    dark = [a.rect for a in split.dark if a.face == face]
    assert d["face_lights"] == lights and d["face_dark"] == dark and len(lights) >= 8
    # The order is the slide's: each rectangle holds the brightest texel (by radiance) that the
    # ones before it left uncovered; the first is the sun's, the map's brightest texel.
    brightness = env.faces[face].astype(np.float64) @ LUMINANCE
    assert brightness.max() == (env.faces.astype(np.float64) @ LUMINANCE).max()
    covered = np.zeros(brightness.shape, int)
    for (x0, y0, x1, y1), (row, col) in zip(lights, d["seeds"]):
        inside = np.zeros_like(covered, bool)
        inside[y0:y1, x0:x1] = True
        assert brightness[inside & (covered == 0)].max() == brightness[covered == 0].max()
        assert inside[row, col] and not covered[row, col]
        covered[inside] += 1
    for x0, y0, x1, y1 in dark:
        covered[y0:y1, x0:x1] += 1
    assert (covered == 1).all()  # at the end, the face is covered, every texel once
    # The panels show the first k lights, k growing to all of them (and the dark ones at the end).
    ks = d["stages"]
    assert ks == sorted(set(ks)) and ks[0] == 1 and ks[-1] == len(lights)
    assert d["drawn"][:-1] == [lights[:k] for k in ks[:-1]]
    assert d["drawn"][-1] == lights + dark
    fig = made[1]["environment_split"][1].figure
    last = fig.subfigs[0].axes[-1]
    assert sorted(p.get_width() * p.get_height() for p in last.patches) == \
        sorted((x1 - x0) * (y1 - y0) for x0, y0, x1, y1 in lights + dark)
    # Step 6's thresholds, each with the light count split_env gives, printed in its title.
    step = get_step("env_shadows")
    assert set(d["counts"]) == {step.knob_values(p)["threshold"] for p in environment_split.PRESETS}
    for (threshold, count), title in zip(sorted(d["counts"].items()), d["titles"]):
        assert count == len(split_env(env, threshold).lights)
        assert title == f"t = {threshold:g}: {count} lights"
    counts = [d["counts"][x] for x in sorted(d["counts"])]
    assert counts == sorted(counts) and counts[0] < counts[-1]  # smaller t, fewer lights


def test_a_face_rectangle_lands_on_its_texels_in_the_cross():
    n = 8
    ids = cube_cross(np.arange(6 * n * n).reshape(6, n, n), fill=-1)
    rng = np.random.default_rng(5)
    for face in range(6):
        for _ in range(5):
            x0, y0 = rng.integers(0, n, 2)
            x1, y1 = x0 + rng.integers(1, n - x0 + 1), y0 + rng.integers(1, n - y0 + 1)
            c0, r0, c1, r1 = rect_in_cross(face, (x0, y0, x1, y1), n)
            texels = {face * n * n + y * n + x for y in range(y0, y1) for x in range(x0, x1)}
            assert set(ids[r0:r1, c0:c1].ravel()) == texels


def test_environment_sum_adds_up_to_the_frame(made):
    d = data(made, "environment_sum")
    frame, surface, lights, alone = d["frame"], d["surface"], d["lights"], d["alone"]
    threshold = d["split"].threshold
    assert threshold == get_step("env_shadows").knob_values()["threshold"]
    # Every light the frame shades: the split's, its wide bright ones cut (lights/environment/light_groups.py).
    env, k = load_env(environment_sum.MAP), get_step("env_shadows").knob_values()
    shaded = group_lights(split_env(env, threshold), k["rest_share"], k["max_lights"],
                          k["merge_error"], k["cut_error"], env)
    assert shaded.cut[0] > 0 and len(alone) == len(lights) == len(shaded.lights)
    assert len(lights) > environment_sum.SHOWN
    assert d["shaded"] == [[light.name] for light in lights]  # each frame shaded one light
    full = frame.outputs["rgb"] * surface[..., None]
    assert full.max() > 0.1
    np.testing.assert_allclose(sum(alone), full, rtol=1e-5, atol=1e-5)
    assert all((a >= 0).all() for a in alone)
    shares, top, rest = d["shares"], d["top"], d["rest"]
    assert shares.sum() == pytest.approx(1.0) and sorted(top + rest) == list(range(len(lights)))
    assert list(shares[top]) == sorted(shares[top], reverse=True)
    assert shares[top].min() >= shares[rest].max() and shares[top[1]] > 0.05  # no light is all
    # What is shown: each top light alone, then the others together, whose radiance is the sum
    # of theirs alone (the exposure knob brightens only the picture).
    groups = [group for group, _, _ in d["pictures"]]
    assert groups == [[i] for i in top] + [rest]
    for group, stops, outputs in d["pictures"]:
        np.testing.assert_allclose(outputs["rgb"] * surface[..., None],
                                   sum(alone[i] for i in group), rtol=1e-5, atol=1e-5)
        assert 0 <= stops <= get_step("env_shadows").knobs["exposure"].max
    titles = [ax.get_title() for ax in made[1]["environment_sum"][1].figure.subfigs[1].axes]
    assert titles[0] == f"1. {lights[top[0]].name}: {shares[top[0]]:.0%}"
    assert titles[-1] == f"the other {len(rest)}: {shares[rest].sum():.0%}"


def test_a_figure_is_one_module_and_one_entry(gpu, tmp_path, monkeypatch):
    module = types.ModuleType("lesson_app.figures.example_figure")

    def make(ctx):
        from lesson_app.figures import style

        fig = style.figure(4, 3)
        fig.add_subplot().plot([0, 1], [0, 1])
        return registry.Made(fig, "a caption", {"quick": ctx.quick})

    module.make = make
    monkeypatch.setitem(sys.modules, module.__name__, module)
    entry = registry.Entry("example", "2.6", "An example", "example_figure")
    monkeypatch.setattr(registry, "FIGURES", registry.FIGURES + (entry,))
    args = cli.build_parser().parse_args(["figures", "--out", str(tmp_path), "--only", "example"])
    (_, m, path), = command.run(args)
    assert path.is_file() and m.data == {"quick": False}
    assert "## 2.6: An example" in (tmp_path / "index.md").read_text()


@pytest.mark.parametrize("argv, says", [
    (["--only", "pcf_worked_exampel"], "did you mean 'pcf_worked_example'"),
    (["--quick"], "exists and is not a folder"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, says):
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("x")
    assert cli.main(["figures", "--out", str(not_a_folder), *argv]) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1
    assert not_a_folder.read_text() == "x"
