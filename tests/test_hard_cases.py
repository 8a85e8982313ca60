"""The hard-case catalogue (docs/robustness.md, "Hard cases"): the cases not held by a step's own tests.
Every render here goes through headless.render, which refuses a frame with a NaN or Inf in any
output; on top of that each case checks V in [0, 1] and, where there is one, a reference: the
ray-cast truth, numpy's integral, or the same frame without the trouble."""

import functools
import math

import numpy as np
import pytest

from lesson_app import headless
from lesson_app.lights.environment.envmap import LUMINANCE, EnvMap, save_cube_exr
from lesson_app.reference.truth import errors, reference
import scenes
from oracles import pcf_oracle
from test_window import display, open_app  # noqa: F401 - the window's fixtures (Xvfb)

SIZE = (160, 96)
# Small maps and few terms where the case is not about them: the frames stay cheap.
SMALL = ["shadow_map_size=128", "M=4", "blocker_M=4"]


def render(step, scene, sets=(), size=SIZE, env=None):
    return headless.render(headless.Job.make(step, str(scene), size, 0.0, list(sets), env=env))


def bounded(result):
    v = result.outputs["V"]
    assert v.min() >= 0.0 and v.max() <= 1.0
    return v


def on_ground(result):
    return (result.outputs["A"] > 0) & (np.abs(result.outputs["P"][..., 1]) < 1e-4)


def deep(mask, r):
    """The pixels of `mask` at least r pixels inside it (away from its edges)."""
    out = mask.copy()
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            out &= np.roll(np.roll(mask, dy, 0), dx, 1)
    return out


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


# --- grazing light: N.L close to 0 ---------------------------------------------------------------

def grazing_scene(tmp_path, elevation, angle):
    """A box on the ground under a sun of angular size `angle` at `elevation` (radians) above
    the horizon."""
    return scenes.write_scene(tmp_path, "grazing.toml", scenes.camera([0.0, 5.0, 6.0], fov=45),
                              [scenes.ground(), scenes.box([0.6, 0.6, 0.6], [0.0, 0.3, 0.0])],
                              [scenes.directional_light([math.cos(elevation), -math.sin(elevation), 0.0],
                                                        angle=angle)])


@functools.lru_cache(maxsize=None)
def cap_irradiance_up(elevation_deg, angle_deg, n=500):
    """The irradiance on a horizontal surface from a uniform disc of angular diameter `angle`
    centred `elevation` above the horizon, relative to the whole disc seen head-on (what
    light_pass.glsl's cap_irradiance returns): the integral of max(N.w, 0) over the disc by
    quadrature, over pi sin^2(sigma)."""
    sigma = math.radians(angle_deg) / 2
    r = (np.arange(n) + 0.5) / n * sigma  # polar angle about the disc's centre
    phi = (np.arange(n) + 0.5) / n * 2 * np.pi
    R, PHI = np.meshgrid(r, phi)
    e = math.radians(elevation_deg)
    # the disc's centre c = (cos e, sin e, 0); w = cos R c + sin R (cos PHI u + sin PHI v)
    up = np.cos(R) * math.sin(e) + np.sin(R) * np.cos(PHI) * math.cos(e)
    d_omega = np.sin(R) * (sigma / n) * (2 * np.pi / n)
    return (np.maximum(up, 0) * d_omega).sum() / (np.pi * math.sin(sigma) ** 2)


@pytest.mark.parametrize("step, sets", [("shadow_map", SMALL[:1]), ("pcf", ["kernel=9", *SMALL[:1]]),
                                        ("csm", ["filter=sat", *SMALL[:2]]), ("filter_size", SMALL)])
@pytest.mark.parametrize("elevation, angle", [(3.0, 20.0), (0.0, 20.0), (-2.0, 20.0), (0.0, 0.0), (0.05, 0.0)],
                         ids=["disc straddling", "centre on the horizon", "centre below", "exactly parallel",
                              "N.L 1e-3"])
def test_grazing_light(gpu, tmp_path, step, sets, elevation, angle):
    """A light at the ground's horizon: V in [0, 1] and the ground's unshadowed irradiance E equal
    to the disc's horizon-clipped integral (0 for a point light exactly parallel)."""
    e = math.radians(elevation)
    scene = grazing_scene(tmp_path, e, angle)
    r = render(step, scene, sets)
    bounded(r)
    ground = on_ground(r)
    assert ground.sum() > 2000
    want = cap_irradiance_up(elevation, angle) if angle > 0 else max(math.sin(e), 0.0)
    np.testing.assert_allclose(r.outputs["E"][ground], want, rtol=0.01, atol=1e-6)


# --- a blocker clipped by the light's near plane ---------------------------------------------------

def clipped_scene(tmp_path):
    """A tall box beside a rect light, its upper half above the light's plane."""
    return scenes.write_scene(tmp_path, "clipped.toml", scenes.camera([1.0, 5.5, 6.0], [1.0, 0.5, 0.0], fov=50),
                              [scenes.ground(), scenes.box([0.6, 2.0, 1.2], [0.7, 3.0, 0.0])],
                              [scenes.rect_light([0.0, 3.0, 0.0], 0.5, 20.0, name="key")])


# Step 1's V is binary against a binary truth: its RMSE is the square root of the share of pixels
# on the wrong side of the edge, 0.045 for 0.2 % of them (9 of the frame's 4605), which a texel's
# aliasing along the edge gives as the map's grid falls (3 to 7 pixels over the fits tried).
@pytest.mark.parametrize("step, rmse, umbra_mean", [("shadow_map", 0.045, 0.05), ("csm", 0.07, 0.05),
                                                   ("filter_size", None, 0.2)])
def test_blocker_through_the_lights_plane(gpu, tmp_path, step, rmse, umbra_mean):
    """A box whose upper half is behind the light, beside it: what the map holds of it reaches
    from the near plane to 1 m below the light, so receivers far out see d - z close to 1.
    Against the ray-cast truth (the light's centre for steps 1 and 3, its area for step 4)."""
    scene = clipped_scene(tmp_path)
    job = headless.Job.make(step, str(scene), SIZE, 0.0, ["shadow_map_size=512"])
    result = headless.render(job)
    v = bounded(result)
    # The box crosses the light's plane; beside the light it lies outside the map's window (a
    # receiver there would need a field of view near 180 degrees), and the near plane sits
    # where the window meets it, not at the light.
    fr = result.frame.frusta["key"]
    assert 0.1 < fr.near < 1.0 and fr.half_extent[0] / fr.near <= 1.75
    truth = reference(job, headless.shared_gpu(), samples=16)
    ground = on_ground(result)
    umbra, lit = deep(ground & (truth["V"] == 0), 3), ground & (truth["V"] == 1)
    assert umbra.sum() > 200 and lit.sum() > 1000
    # No light leaks through the cut blocker. Under step 4 the edge of the umbra lightens: one
    # virtual plane stands for a blocker that spans 0.2 to 1 m of depth, and the penumbra it
    # gives is too wide (docs/accuracy.md).
    assert v[umbra].mean() <= umbra_mean
    if rmse is not None:
        assert v[umbra].max() <= 0.1
        e = errors(result.outputs, truth)
        assert e["rmse"] <= rmse, e
    else:
        # Step 4: the penumbra too wide (shadow RMSE 0.16, docs/accuracy.md). What holds
        # besides: the lit side away from the box stays lit.
        far_side = lit & (result.outputs["P"][..., 0] < -1.0)  # the box is at x > 0.4
        assert far_side.sum() > 1000 and v[far_side].min() == 1.0


# --- [w * f_bar] -> 0 in the blocker average -------------------------------------------------------

def thin_scene(tmp_path, pole):
    """A pole of radius 4 mm under a wide rect light; with `pole` false it casts no shadow."""
    pole_table = {"shape": "cylinder", "radius": 0.004, "height": 1.0, "position": [0.0, 1.5, 0.0],
                  "casts_shadows": pole}
    return scenes.write_scene(tmp_path, "thin.toml", scenes.camera([0.0, 4.0, 5.0], fov=50),
                              [scenes.ground(), pole_table],
                              [scenes.rect_light([0.0, 4.0, 0.0], 1.5, 5.0, name="key")])


@pytest.mark.parametrize("normalise", ["true", "false"])
@pytest.mark.parametrize("pole", [True, False], ids=["a 4 mm pole", "nothing"])
def test_vanishing_blocker_weight(gpu, tmp_path, normalise, pole):
    """A pole a tenth of a texel wide, or nothing at all, under a wide light: [w * f_bar] is
    tiny or (unnormalised, through the series' ripple) noise about 0. z_avg = [w f_bar z] /
    [w f_bar] must stay a depth in [0, d], and V in [0, 1], close to 1 (the pole hides almost
    none of the light)."""
    scene = thin_scene(tmp_path, pole)
    r = render("filter_size", scene, ["shadow_map_size=256", f"normalise={normalise}", "alpha=0"])
    v = bounded(r)
    debug = r.frame.read_target("light_debug")[::-1]
    z_avg, weight = debug[..., 0], debug[..., 1]
    ground = on_ground(r)
    assert np.isfinite(debug).all()
    assert (z_avg[ground] >= 0).all() and (z_avg[ground] <= 1).all()
    assert np.abs(weight[ground]).max() < 0.2  # the blockers' weight is small everywhere
    assert v[ground].min() >= 0.9


# --- a kernel larger than the map, in PCF ---------------------------------------------------------

def test_pcf_kernel_larger_than_the_map(gpu):
    """k = 65 over a 64^2 map: every lookup past the edge clamps to it, as numpy's box filter
    of the binary test does; the two agree on every pixel not at a tie."""
    job = headless.Job.make("pcf", "default", SIZE, 0.7, ["shadow_map_size=64", "kernel=65"])
    result = headless.render(job)
    bounded(result)
    seen, v_np, tied, _ = pcf_oracle(result.frame, "key", 65, job.knobs["slope_bias"], job.knobs["depth_bias"])
    v_gpu = result.outputs["V"][::-1][seen]
    assert (~tied).mean() > 0.9
    assert np.abs(v_gpu - v_np)[~tied].max() <= 1e-3


# --- degenerate, zero-area and NaN-vertex triangles ------------------------------------------------

def mesh_scene(tmp_path, name, mesh):
    """The mesh file `mesh` (beside the scene) on a ground under a sun."""
    return scenes.write_scene(tmp_path, name, scenes.camera([2.0, 3.0, 3.0], [0.0, 0.3, 0.0], fov=45),
                              [scenes.ground(4.0), {"shape": "mesh", "file": mesh}],
                              [scenes.directional_light([-0.3, -1.0, -0.2])])


# A tent of two triangles at an angle: their normals split at the crease (with a flat pair the
# unused vertices happen to vanish on the way, and a NaN among them would go unseen).
GOOD = "v -0.5 0.5 -0.5\nv 0.5 0.5 -0.5\nv 0 1.0 0\nv 0 0.5 0.5\nf 1 2 3\nf 2 4 3\n"
BROKEN = (GOOD + "v 0.1 0.8 0.1\nv 0.2 0.8 0.2\nv 0.3 0.8 0.3\nv nan 0.8 0\nv 0 inf 0\n"
          "f 5 6 7\n"      # collinear: zero area
          "f 1 1 2\n"      # a repeated vertex
          "f 1 2 8\n"      # a NaN vertex
          "f 9 3 4\n")     # an infinite one


@pytest.mark.parametrize("step", ["shadow_map", "csm"])
def test_broken_triangles_are_dropped(gpu, tmp_path, step):
    """A mesh with collinear, repeated-vertex, NaN and Inf triangles draws exactly as the same
    mesh without them (and its NaN vertices do not reach the scene's bounds)."""
    write(tmp_path, "good.obj", GOOD)
    write(tmp_path, "broken.obj", BROKEN)
    good = render(step, mesh_scene(tmp_path, "good.toml", "good.obj"))
    broken = render(step, mesh_scene(tmp_path, "broken.toml", "broken.obj"))
    bounded(broken)
    for name in ("rgb", "V", "P"):
        assert np.array_equal(good.outputs[name], broken.outputs[name]), name


# --- environment maps: black, one-texel sun, 1e-6 to 1e6 --------------------------------------------

def _cube_file(tmp_path, faces, name):
    path = tmp_path / name
    save_cube_exr(str(path), EnvMap(faces, name))
    return str(path)


def _one_texel_sun(n=16):
    faces = np.full((6, n, n, 3), 0.01, np.float32)
    faces[2, 5, 9] = 1e4  # on +Y, off the zenith
    return faces


def _decades(n=8):
    """Twelve decades in one map: the faces at 1e-6, 2.5e-4, ..., 1e6, and on the +Y face a
    texel of 1e6 beside one of 1e-6 (a map of random texels would split into a light each)."""
    faces = np.repeat(10.0 ** np.linspace(-6, 6, 6), n * n * 3).reshape(6, n, n, 3)
    faces[2, 3, 3], faces[2, 3, 4] = 1e6, 1e-6
    return faces.astype(np.float32)


def env_scene(tmp_path):
    """A sphere above the ground, lit by the map alone."""
    return scenes.write_scene(tmp_path, "env.toml", scenes.camera([0.0, 3.0, 4.0], [0.0, 0.3, 0.0], fov=50),
                              [scenes.ground(), scenes.sphere(0.5, [0.0, 0.6, 0.0])])


def _lights_irradiance_up(split):
    """E on an upward surface from the split's lights as the renderer models them (uniform
    discs of each light's solid angle, clipped at the horizon), by quadrature."""
    total = 0.0
    for a in split.lights:
        sigma = math.acos(1 - a.solid_angle / (2 * math.pi))
        elevation = math.degrees(math.asin(np.clip(a.direction[1], -1, 1)))
        relative = cap_irradiance_up(round(elevation, 9), math.degrees(2 * sigma))
        total += float(a.radiance @ LUMINANCE) * math.sin(sigma) ** 2 * relative
    return total


@pytest.mark.parametrize("step", ["env_split", "env_shadows"])
def test_black_map(gpu, tmp_path, step):
    """No energy, no lights: black surfaces, V = 1 (no light is blocked), no division by zero."""
    env = _cube_file(tmp_path, np.zeros((6, 8, 8, 3), np.float32), "black.exr")
    r = render(step, env_scene(tmp_path), SMALL if step == "env_shadows" else [], env=env)
    assert len(r.frame.lights) == 0
    assert (r.outputs["V"] == 1).all() and not r.outputs["rgb"].any() and not r.outputs["E"].any()


@pytest.mark.parametrize("step", ["env_split", "env_shadows"])
@pytest.mark.parametrize("kind", ["one-texel sun", "1e-6 to 1e6"])
def test_extreme_maps(gpu, tmp_path, step, kind):
    """A sun of one texel 1e6 times the sky, and a map whose texels span twelve decades: the
    split keeps the map's energy, the ground's irradiance is the sum over the lights (in
    float32, from 1e-6 to 1e6 on top of each other), V stays in [0, 1]."""
    faces = _one_texel_sun() if kind == "one-texel sun" else _decades()
    env_file = _cube_file(tmp_path, faces, "map.exr")
    # The split's lights as it made them (cut_error 0): the cut's pieces are other caps, whose
    # energy tests/test_light_groups.py checks.
    sets = SMALL + ["cut_error=0"] if step == "env_shadows" else []
    r = render(step, env_scene(tmp_path), sets, env=env_file)
    bounded(r)
    env, split = r.frame.environment[1], r.frame.environment[2]
    lights = np.sum([a.energy for a in split.lights], axis=0)
    np.testing.assert_allclose(lights, env.energy(), rtol=1e-9)
    ground = on_ground(r)
    assert ground.sum() > 2000
    np.testing.assert_allclose(r.outputs["E"][ground], _lights_irradiance_up(split), rtol=2e-3)
    if kind == "one-texel sun":
        sun = [a for a in split.lights if a.face == 2 and a.rect[0] <= 9 < a.rect[2] and a.rect[1] <= 5 < a.rect[3]]
        assert len(sun) == 1 and sun[0].texels == 1  # the sun is a light of its own
        if step == "env_shadows":  # and it casts the sphere's shadow
            assert bounded(r)[ground].min() < 0.3


# --- the window at 1 x 1, and minimised ----------------------------------------------------------

def test_window_at_one_pixel_and_minimised(open_app, monkeypatch):
    """Every step renders at 1 x 1; minimised (a 0 x 0 framebuffer) the loop waits instead of
    drawing, and the picture comes back as it was."""
    import glfw

    from lesson_app.steps import all_steps
    from lesson_app.window.display import Display

    app = open_app("pcf", size=(64, 48))
    before = app.step_once(capture=True)
    app.session.panel = True  # the panel too, on one pixel
    glfw.set_window_size(app.display.window, 1, 1)
    for _ in range(50):
        if app.step_once(capture=True).shape[:2] == (1, 1):
            break
    assert app.left.size == (1, 1)
    for step in all_steps():
        app.choose_step(app.session.index_of(step))
        pixel = app.step_once(capture=True)
        assert pixel.shape == (1, 1, 3) and app.left.step.id == step.id
        outputs = app.left.render(0.7).read()
        assert all(np.isfinite(a).all() for a in outputs.values()) and 0 <= outputs["V"].min() <= outputs["V"].max() <= 1
    assert app.gl_error is None and app.shader_error is None

    monkeypatch.setattr(Display, "framebuffer_size", property(lambda self: (0, 0)))
    app.step_once()  # a frame that does come while minimised keeps the last size
    assert app.left.size == (1, 1) and app.gl_error is None
    waits = []

    def wait(timeout):
        waits.append(timeout)
        if len(waits) == 3:
            glfw.set_window_should_close(app.display.window, True)

    monkeypatch.setattr(glfw, "wait_events_timeout", wait)
    monkeypatch.setattr(app, "step_once", lambda **kw: pytest.fail("drew while minimised"))
    app.run()
    assert len(waits) == 3
    monkeypatch.undo()

    glfw.set_window_should_close(app.display.window, False)
    app.choose_step(app.session.index_of(all_steps()[1]))
    app.session.panel = False
    glfw.set_window_size(app.display.window, 64, 48)
    for _ in range(50):
        after = app.step_once(capture=True)
        if after.shape == before.shape:
            break
    assert np.array_equal(after, before)
