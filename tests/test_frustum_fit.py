"""Light frusta fitted to what matters (lights/frustum.py, lights/volumes.py): the receivers the
camera sees and the casters between them and the light, never the bounding box's corners."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from lesson_app import headless
from lesson_app.lights import frustum
from lesson_app.lights.volumes import Box, box_corners, clip_box, clip_planes, frustum_corners
from lesson_app.lights.types import DirectionalLight, RectLight
from lesson_app.scene import transforms as tf
from pyrr import matrix44
import scenes


def _camera(eye, target, fov=50.0, aspect=4 / 3, near=0.1, far=100.0):
    view = matrix44.create_look_at(np.array(eye, float), np.array(target, float), np.array([0.0, 1.0, 0.0]))
    return view @ matrix44.create_perspective_projection(fov, aspect, near, far)


def test_clip_box_is_the_intersection(tmp_path):
    """The clipped vertices span box ∩ frustum: their hull's volume equals a Monte Carlo
    estimate of the intersection's, and every vertex lies inside both."""
    rng = np.random.default_rng(3)
    vp = _camera([0, 1, 4], [0, 0, 0], far=8.0)
    planes = clip_planes(vp)
    for _ in range(5):
        lo = rng.uniform(-3, 1, 3)
        box = np.array([lo, lo + rng.uniform(0.5, 4, 3)])
        pts = clip_box(box_corners(box), planes, frustum_corners(vp))
        samples = rng.uniform(box[0], box[1], (200_000, 3))
        inside = (np.c_[samples, np.ones(len(samples))] @ planes.T >= 0).all(1)
        volume = np.prod(box[1] - box[0]) * inside.mean()
        if inside.mean() < 0.01:
            continue
        assert (np.c_[pts, np.ones(len(pts))] @ planes.T >= -1e-9).all()
        assert ((pts >= box[0] - 1e-9) & (pts <= box[1] + 1e-9)).all()
        assert ConvexHull(pts).volume == pytest.approx(volume, rel=0.03)


def test_a_camera_inside_a_box_keeps_the_frustum_corners():
    vp = _camera([0, 0, 0], [0, 0, -1], near=0.1, far=2.0)
    box = np.array([[-10, -10, -10], [10, 10, 10]], float)
    pts = clip_box(box_corners(box), clip_planes(vp), frustum_corners(vp))
    assert ConvexHull(pts).volume == pytest.approx(ConvexHull(frustum_corners(vp)).volume, rel=1e-6)


def _near_light(tmp_path, ground_size):
    """A 0.4 m blocker 0.5 m under a small rect light 10 m above the ground."""
    return scenes.write_scene(tmp_path, "near.toml", scenes.camera([0.0, 13.0, 15.0], fov=50),
                              [scenes.ground(ground_size),
                               scenes.box([0.4, 0.02, 0.4], [0.0, 9.5, 0.0], name="blocker")],
                              [scenes.rect_light([0.0, 10.0, 0.0], 0.3, 1200.0, name="key")])


def _ground_coverage(result, fr):
    """The share of the map's width and height that the visible ground spans."""
    P, A = result.outputs["P"], result.outputs["A"]
    ground = (A > 0) & (np.abs(P[..., 1]) < 1e-4)
    uv = fr.uv(P[ground].astype(np.float64))
    return uv.max(0) - uv.min(0), ground.sum()


@pytest.mark.parametrize("ground", [16.0, 400.0])
def test_a_blocker_near_the_light_over_a_large_ground(gpu, tmp_path, ground):
    """The issue's first scene: a 0.4 m blocker 0.5 m under a light 10 m above the ground. The
    near plane at the blocker (not at the light), the far plane at the ground, no field-of-view
    cap hit, and the visible ground spread over the map (the bounding box's corners gave it
    7 % of the map's width); a 400 m ground the camera sees a part of gets the same map."""
    scene = _near_light(tmp_path, ground)
    result = headless.render(headless.Job.make("csm", str(scene), (160, 120), 0.0, []))
    fr = result.frame.frusta["key"]
    assert 0.44 <= fr.near <= 0.49  # the blocker's top face is 0.49 m below the light
    assert 10.0 <= fr.far <= 10.4  # the ground is 10 m below
    edge = (np.abs(fr.centre) + np.array(fr.half_extent)) / fr.near  # the window's widest slope
    span, pixels = _ground_coverage(result, fr)
    assert pixels > 5000 and (span >= 0.85).all(), span
    if ground == 16.0:
        assert (edge < 1.7).all()  # the whole ground, under the 120-degree cap
    else:  # the ground runs to the horizon: the window stops at the cap, 6.8 cm texels at 10 m
        assert (edge <= 1.74).all()
        assert fr.texel_world(np.zeros((1, 3)), 512)[0] <= 0.07


def test_fitted_window_holds_every_visible_receiver(gpu):
    """Every surface point the camera sees in front of the light, within the 120-degree field
    of view, lies inside the light's map and its depth range."""
    for step, scene in (("csm", "default"), ("filter_size", "contact"), ("csm", "teapot")):
        result = headless.render(headless.Job.make(step, scene, (160, 90), 0.7, []))
        for name, fr in result.frame.frusta.items():
            P = result.outputs["P"][result.outputs["A"] > 0].astype(np.float64)
            p = tf.apply(P, fr.view)
            slopes = p[:, :2] / np.maximum(-p[:, 2:3], 1e-9)
            held = (-p[:, 2] > 0) & (np.abs(slopes) <= frustum.MAX_SLOPE * 0.999).all(1)
            assert held.mean() > 0.95
            uv, d = fr.uv(P[held]), fr.depth(P[held])
            assert ((uv > -1e-4) & (uv < 1 + 1e-4)).all(), (scene, name)
            assert (d <= 1.0).all() and (d >= 0.0).all(), (scene, name)


def test_casters_beside_or_behind_do_not_stretch_the_frustum():
    """A caster outside the pyramid over the visible receivers, or behind the farthest of them,
    changes neither the near nor the far plane; one between the light and them moves near."""
    light = RectLight(color=np.ones(3), intensity=1.0, position=np.array([0.0, 10.0, 0.0]),
                      direction=np.array([0.0, -1.0, 0.0]), up=np.array([0.0, 0.0, 1.0]),
                      width=0.3, height=0.3, name="key")
    ground = Box(box_corners(np.array([[-4, -0.01, -4], [4, 0, 4]], float)), True)
    cam = _camera([0, 8, 12], [0, 0, 0], far=15.0)  # the box under the ground is out of view
    base = frustum.fit(light, [ground], cam)
    beside = Box(box_corners(np.array([[30, 5, 30], [31, 9.9, 31]], float)), True)
    behind = Box(box_corners(np.array([[-1, -5, -1], [1, -3, 1]], float)), True)
    between = Box(box_corners(np.array([[-0.2, 7, -0.2], [0.2, 8, 0.2]], float)), True)
    for extra in (beside, behind):
        fr = frustum.fit(light, [ground, extra], cam)
        assert fr.near == pytest.approx(base.near) and fr.far == pytest.approx(base.far)
    assert frustum.fit(light, [ground, between], cam).near == pytest.approx(2.0, rel=0.06)


def test_a_directional_light_fits_its_box_to_what_is_seen():
    light = DirectionalLight(color=np.ones(3), intensity=1.0, direction=np.array([0.3, -1.0, 0.2]), name="sun")
    ground = Box(box_corners(np.array([[-200, -0.01, -200], [200, 0, 200]], float)), True)
    cube = Box(box_corners(np.array([[-0.5, 0, -0.5], [0.5, 1, 0.5]], float)), True)
    cam = _camera([0, 3, 5], [0, 0, 0], far=12.0)
    fr = frustum.fit(light, [ground, cube], cam)
    # The ground the camera sees within 12 m, not the 400 m plane.
    assert max(fr.half_extent) < 15.0
    corners = clip_box(ground.corners, clip_planes(cam), frustum_corners(cam))
    uv = fr.uv(corners)
    assert ((uv > -1e-6) & (uv < 1 + 1e-6)).all()
    seen_depth = fr.depth(np.r_[corners, cube.corners])
    assert seen_depth.min() >= 0.0 and seen_depth.max() <= 1.0


def test_a_small_orbit_keeps_the_maps_texels():
    """The fit is quantised (lights/frustum.py, _stable_window): along an orbit of one degree a
    frame the window keeps its size and depth range, or changes them by whole steps; its corner
    moves by whole 64ths of its size (whole texels of any map size); and most frames keep the
    frustum as it was, so that the light's maps are reused."""
    from lesson_app.scene.transforms import orbit
    from lesson_app.lights.volumes import scene_boxes
    from lesson_app.scene.format import load_scene

    scene = load_scene("default")
    boxes = scene_boxes(scene)
    light = scene.lights[0]
    fits = []
    for k in range(12):
        cam = replace(scene, camera=orbit(scene.camera, float(k))).camera
        view = matrix44.create_look_at(cam.position, cam.target, cam.up)
        proj = matrix44.create_perspective_projection(cam.fov, 16 / 9, 0.1, 40.0)
        fits.append(frustum.fit(light, boxes, view @ proj))
    same = 0
    for a, b in zip(fits, fits[1:]):
        size = 2 * np.array(a.half_extent)
        steps = np.log2(2 * np.array(b.half_extent) / size) * frustum.SIZE_STEPS
        assert np.allclose(steps, np.round(steps), atol=1e-6), steps
        if np.allclose(steps, 0):
            moved = (np.array(b.centre) - np.array(a.centre)) / (size / frustum.CORNER_STEPS)
            assert np.allclose(moved, np.round(moved), atol=1e-6), moved
        for x, y in ((a.near, b.near), (a.far, b.far)):
            r = np.log2(y / x) * frustum.RANGE_STEPS
            assert abs(r - round(r)) < 1e-6
        same += bool(np.allclose(a.view, b.view) and np.allclose(a.proj, b.proj))
    assert same >= 4, same
