"""Environment maps on the CPU: the cube's texel geometry, the built-in maps, lat-long to cube,
and EXR files in every layout, with every way a file can be wrong (one line naming the file)."""

import math
import struct
import time

import numpy as np
import OpenEXR
import pytest

from lesson_app.errors import LessonError
from lesson_app.lights.environment import envfile, skies
from lesson_app.lights.environment.envmap import (BUILTINS, FACE_FILES, EnvMap, builtin, cube_cross,
                                      direction_to_texel, latlong_directions, latlong_to_cube,
                                      load_env, rect_solid_angle, save_cube_exr, save_latlong_exr,
                                      texel_directions, texel_solid_angles)

FOUR_PI = 4 * math.pi


# --- texel geometry ---------------------------------------------------------------------------

def test_solid_angles_sum_to_four_pi_and_match_quadrature():
    for n in (1, 2, 5, 64):
        assert abs(texel_solid_angles(n).sum() - FOUR_PI) < 1e-12
    # one texel by the midpoint rule on dOmega = du dv / (1 + u^2 + v^2)^(3/2)
    n, row, col, m = 8, 1, 6, 400
    k = (np.arange(m) + 0.5) / m
    u, v = np.meshgrid((col + k) * 2 / n - 1, (row + k) * 2 / n - 1)
    quad = ((2 / (n * m)) ** 2 / (1 + u * u + v * v) ** 1.5).sum()
    assert texel_solid_angles(n)[3, row, col] == pytest.approx(quad, rel=1e-5)
    omega = texel_solid_angles(64)
    assert 4.5 < omega[0, 32, 32] / omega[0, 0, 0] < 3 ** 1.5  # the corners' "about a fifth"


@pytest.mark.parametrize("face, expected", [  # the GL convention, written out per face
    (0, lambda s, t: (1, -t, -s)), (1, lambda s, t: (-1, -t, s)), (2, lambda s, t: (s, 1, t)),
    (3, lambda s, t: (s, -1, -t)), (4, lambda s, t: (s, -t, 1)), (5, lambda s, t: (-s, -t, -1)),
])
def test_texel_directions_follow_the_gl_cube_convention(face, expected):
    n = 4
    d = texel_directions(n)
    for row in range(n):
        for col in range(n):
            s, t = 2 * (col + 0.5) / n - 1, 2 * (row + 0.5) / n - 1
            want = np.array(expected(s, t), float)
            np.testing.assert_allclose(d[face, row, col], want / np.linalg.norm(want), atol=1e-12)


def test_direction_to_texel_inverts_the_texel_directions():
    n = 7
    f, r, c = direction_to_texel(texel_directions(n), n)
    F, R, C = np.meshgrid(range(6), range(n), range(n), indexing="ij")
    assert (f == F).all() and (r == R).all() and (c == C).all()
    # Random directions land in the texel whose four corner directions bound them.
    rng = np.random.default_rng(3)
    d = rng.normal(size=(2000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    f, r, c = direction_to_texel(d, n)
    centre = texel_directions(n)[f, r, c]
    assert (np.einsum("ij,ij->i", d, centre) > math.cos(1.5 * 2 / n)).all()


def test_latlong_convention():
    np.testing.assert_allclose(latlong_directions(0.0, 0.0), [0, 1, 0], atol=1e-15)          # row 0: zenith
    np.testing.assert_allclose(latlong_directions(math.pi / 2, 0.0), [1, 0, 0], atol=1e-15)  # left edge: +X
    np.testing.assert_allclose(latlong_directions(math.pi / 2, math.pi / 2), [0, 0, 1], atol=1e-15)


def test_the_cube_cross_is_seamless():
    n = 16
    cross = cube_cross(texel_directions(n), fill=np.nan)
    step = 2.5 * 2 / n  # neighbours are at most about a texel apart
    for a, b in ((cross[:, 1:], cross[:, :-1]), (cross[1:], cross[:-1])):
        inside = ~np.isnan(a[..., 0]) & ~np.isnan(b[..., 0])
        assert (np.einsum("...i,...i", a, b)[inside] > math.cos(step)).all()
    # the middle row wraps around: its right end (+Z) meets its left end (-X)
    assert (np.einsum("ij,ij->i", cross[n:2 * n, 0], cross[n:2 * n, -1]) > math.cos(step)).all()
    # every texel shows up exactly once
    ids = cube_cross(np.arange(6 * n * n).reshape(6, n, n), fill=-1)
    assert sorted(ids[ids >= 0].tolist()) == list(range(6 * n * n))


# --- the map and the built-ins ------------------------------------------------------------------

def test_envmap_is_read_only_and_keyed_by_content():
    faces = np.ones((6, 4, 4, 3), np.float32)
    a, b = EnvMap(faces, "a"), EnvMap(faces, "a")
    assert a.key() == b.key() and hash(a.key())
    faces[0, 0, 0] = 2.0  # the map holds its own copy
    assert a.faces[0, 0, 0, 0] == 1.0
    assert EnvMap(faces, "a").key() != a.key()
    with pytest.raises(ValueError):
        a.faces[0, 0, 0, 0] = 3.0
    for bad in (-np.ones((6, 4, 4, 3)), np.full((6, 4, 4, 3), np.nan), np.ones((6, 4, 5, 3))):
        with pytest.raises(ValueError):
            EnvMap(bad, "bad")
    assert a.energy() == pytest.approx([FOUR_PI] * 3, rel=1e-12)


def test_white_is_the_furnace():
    env = builtin("white")
    assert env.size == 64 and (env.faces == 1).all()
    np.testing.assert_allclose(env.energy(), FOUR_PI, rtol=1e-12)


@pytest.mark.parametrize("n", [16, 64, 256])
def test_the_sun_disc_holds_its_energy_at_any_face_size(n):
    env = builtin("sun", n)
    disc = skies.disc_solid_angle(skies.SUN_RADIUS)
    sun = skies.SUN_SKY * skies.SUN_RATIO * disc
    want = skies.SUN_SKY * (FOUR_PI - disc) + sun
    assert env.energy() == pytest.approx([want] * 3, rel=0.01 if n == 16 else 0.002)
    if n == 64:  # "a few texels", holding three quarters of the map's energy
        bright = env.faces[..., 0] > 10 * skies.SUN_SKY
        assert 2 <= bright.sum() <= 12
        assert sun / want > 0.7
        f, r, c = np.unravel_index(np.argmax(env.faces[..., 0]), bright.shape)
        assert env.directions()[f, r, c] @ skies.SUN_DIRECTION > math.cos(2 / n)


def test_stage_is_a_spot_and_a_soft_box_with_a_dim_ceiling():
    """The spot's energy is its radiance over its disc, the boxes' exact; on the floor the spot
    and the soft box each give a third to a half of the light (both shadows show), the ceiling
    the rest."""
    env = builtin("stage")
    omega = env.solid_angles()
    dirs = env.directions()
    spot = dirs @ skies.STAGE_SPOT_DIRECTION > math.cos(skies.STAGE_SPOT_RADIUS + 2 / env.size)
    e_spot = np.einsum("fijc,fij->c", env.faces * spot[..., None], omega)
    np.testing.assert_allclose(e_spot, skies.STAGE_SPOT_RADIANCE * skies.disc_solid_angle(skies.STAGE_SPOT_RADIUS),
                               rtol=0.01)
    for (face, rect, radiance), rtol in zip(skies.STAGE_BOXES, (1e-6, 0.02)):
        # The box exactly; the ceiling but for the few texels about the spot, which it covers.
        e = np.einsum("ijc,ij->c", (env.faces[face] * ~spot[face][..., None]).astype(float), omega[face])
        np.testing.assert_allclose(e, radiance * rect_solid_angle(*rect), rtol=rtol)
    lum = env.faces.astype(float) @ np.array([0.2126, 0.7152, 0.0722])
    floor = np.clip(dirs[..., 1], 0, None) * omega * lum
    box_face, box_rect = skies.STAGE_BOXES[0][:2]
    s0, t0, s1, t1 = box_rect
    c = (np.arange(env.size) + 0.5) * 2 / env.size - 1
    in_box = np.zeros_like(spot)
    in_box[box_face] = ((c[None, :] > s0) & (c[None, :] < s1)) & ((c[:, None] > t0) & (c[:, None] < t1))
    shares = floor[spot].sum() / floor.sum(), floor[in_box].sum() / floor.sum()
    assert all(0.3 < share < 0.55 for share in shares), shares


def test_studio_is_black_but_for_three_soft_boxes():
    env = builtin("studio")
    lit = (env.faces > 0).any(axis=-1)
    boxes = skies.STUDIO_BOXES
    assert len({b[0] for b in boxes}) == 3 and len({float(b[2][0]) for b in boxes}) == 3
    areas = [rect_solid_angle(*b[1]) for b in boxes]
    assert len({round(a, 4) for a in areas}) == 3  # three sizes
    for face, rect, radiance in boxes:  # each box's energy, exactly
        e = np.einsum("ijc,ij->c", env.faces[face].astype(float), env.solid_angles()[face])
        np.testing.assert_allclose(e, radiance * rect_solid_angle(*rect), rtol=1e-6)
        s0, t0, s1, t1 = rect
        n = env.size
        cols = np.nonzero(((np.arange(n) + 1) * 2 / n - 1 > s0) & (np.arange(n) * 2 / n - 1 < s1))[0]
        rows = np.nonzero(((np.arange(n) + 1) * 2 / n - 1 > t0) & (np.arange(n) * 2 / n - 1 < t1))[0]
        assert lit[face].sum() == len(rows) * len(cols)  # lit exactly where the box is
        assert lit[face][np.ix_(rows, cols)].all()
    assert lit.sum() == sum(lit[b[0]].sum() for b in boxes)


def test_sky_has_its_sun_a_blue_zenith_and_a_darker_ground():
    env = builtin("sky")
    lum = env.faces @ np.array([0.2126, 0.7152, 0.0722])
    f, r, c = np.unravel_index(np.argmax(lum), lum.shape)
    assert env.directions()[f, r, c] @ skies.SKY_SUN_DIRECTION > math.cos(skies.SKY_SUN_RADIUS)
    disc = skies.disc_solid_angle(skies.SKY_SUN_RADIUS)
    near = env.directions() @ skies.SKY_SUN_DIRECTION > math.cos(skies.SKY_SUN_RADIUS + 2 / 64)
    e_near = (lum * env.solid_angles())[near].sum()
    assert e_near == pytest.approx(float(skies.SKY_SUN_RADIANCE @ [0.2126, 0.7152, 0.0722]) * disc, rel=0.05)
    zenith, ground = env.faces[2, 32, 32], env.faces[3, 32, 32]
    assert zenith[2] > zenith[0] and ground.sum() < zenith.sum()


def test_builtins_are_shared_read_only_and_checked():
    assert builtin("sky") is load_env("sky")
    assert not builtin("sky").faces.flags.writeable
    assert len({builtin(name).key() for name in BUILTINS}) == len(BUILTINS)
    with pytest.raises(LessonError, match=r"unknown environment map 'skye' \(did you mean 'sky'\?\).*sky, studio, white, sun, stage"):
        load_env("skye")
    for size in (0, 5000, 2.5, True):
        with pytest.raises(LessonError, match="size"):
            builtin("sky", size)


# --- lat-long maps --------------------------------------------------------------------------

def _theta(h):
    return np.pi * (np.arange(h) + 0.5) / h


def test_a_uniform_latlong_map_stays_uniform(tmp_path):
    save_latlong_exr(tmp_path / "u.exr", np.full((128, 256, 3), 0.5, np.float32))
    env = load_env(str(tmp_path / "u.exr"))
    assert env.size == 256 // 4
    np.testing.assert_allclose(env.faces, 0.5, rtol=1e-5)


def test_a_smooth_latlong_map_is_resampled_faithfully():
    h, w = 256, 512
    theta, phi = _theta(h)[:, None], (2 * np.pi * (np.arange(w) + 0.5) / w)[None, :]
    d = latlong_directions(theta, phi)
    img = np.stack([2 + d[..., 0], 2 + d[..., 1], 2 + d[..., 2]], -1).astype(np.float32)
    cube = latlong_to_cube(img, 128)
    np.testing.assert_allclose(cube, 2 + texel_directions(128), atol=0.01)


def test_a_published_size_map_with_a_sun_keeps_its_energy(tmp_path):
    h, w = 512, 1024
    theta = _theta(h)
    img = np.empty((h, w, 3), np.float32)
    img[:] = (0.3 + 0.7 * np.clip(np.cos(theta), 0, 1))[:, None, None] * np.array([0.6, 0.8, 1.0])
    sky = float(img[150, 600, 1])
    img[150:152, 600:603] = 1e4 * sky  # a sun of six texels, 1e4 times the sky
    save_latlong_exr(tmp_path / "sun.exr", img)
    start = time.perf_counter()
    env = load_env(str(tmp_path / "sun.exr"))
    seconds = time.perf_counter() - start
    weight = (np.sin(theta) * (np.pi / h) * (2 * np.pi / w))[:, None]
    integral = np.einsum("hwc,hw->c", img.astype(np.float64), np.broadcast_to(weight, (h, w)))
    np.testing.assert_allclose(env.energy(), integral, rtol=0.01)
    assert env.size == 256 and seconds < 5
    lum = env.faces[..., 1]
    f, r, c = np.unravel_index(np.argmax(lum), lum.shape)
    sun = latlong_directions(np.pi * 151 / h, 2 * np.pi * 601.5 / w)
    assert env.directions()[f, r, c] @ sun > math.cos(2 * 2 / 256)
    # the sky around it is not disturbed: away from the sun it is the smooth sky
    far = env.directions() @ sun < 0.9
    want = (0.3 + 0.7 * np.clip(env.directions()[..., 1], 0, 1)) * 0.8
    np.testing.assert_allclose(lum[far], want[far], atol=0.02)


def test_one_texel_suns_keep_their_own_energy_where_they_are():
    # As a mean of the sub-texels landing in each cube texel, such a sun would be off by up to
    # 13 %: how many land in a cube texel varies. Carried as energy, it is exact.
    h, w = 512, 1024
    img = np.ones((h, w, 3), np.float32)
    suns = [(150, 600), (40, 100), (256, 128), (300, 333)]  # far apart
    for row, col in suns:
        img[row, col] = 1e4
    cube = latlong_to_cube(img, 256)
    for row, col in suns:
        sun = latlong_directions(np.pi * (row + 0.5) / h, 2 * np.pi * (col + 0.5) / w)
        near = texel_directions(256) @ sun > math.cos(0.03)
        local = ((cube[..., 0] - 1.0) * texel_solid_angles(256))[near].sum()
        band = (math.cos(np.pi * row / h) - math.cos(np.pi * (row + 1) / h)) * 2 * np.pi / w
        assert local == pytest.approx((1e4 - 1) * band, rel=0.002), (row, col)


def test_a_tiny_latlong_map_leaves_no_cube_texel_empty():
    rng = np.random.default_rng(0)
    img = (rng.random((4, 8, 3)) + 0.1).astype(np.float32)
    cube = latlong_to_cube(img, 2)
    assert (cube > 0).all()
    band = (np.cos(np.pi * np.arange(4) / 4) - np.cos(np.pi * np.arange(1, 5) / 4)) * 2 * np.pi / 8
    np.testing.assert_allclose(EnvMap(cube, "t").energy(), np.einsum("hwc,h->c", img, band), rtol=1e-5)


def test_a_latlong_spot_lands_where_the_convention_says():
    h, w = 64, 128
    img = np.full((h, w, 3), 0.1, np.float32)
    img[h // 2 - 1:h // 2 + 1, w // 4 - 1:w // 4 + 1] = 50.0  # theta = pi/2, phi = pi/2: +Z
    cube = latlong_to_cube(img, 32)
    f, r, c = np.unravel_index(np.argmax(cube[..., 0]), cube.shape[:3])
    assert f == 4 and abs(r - 15.5) <= 1 and abs(c - 15.5) <= 1


# --- cube files -----------------------------------------------------------------------------

@pytest.mark.parametrize("layout", ["stacked", "multipart", "six"])
def test_cube_files_round_trip_exactly(tmp_path, layout):
    env = builtin("sky", 16)
    path = tmp_path / ("sky_{face}.exr" if layout == "six" else "sky.exr")
    save_cube_exr(str(path), env, layout)
    if layout == "six":
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"sky_{f}.exr" for f in FACE_FILES)
    back = load_env(str(path))
    assert back.size == 16 and back.name == str(path)
    assert np.array_equal(back.faces, env.faces)


def test_half_rgba_and_mixed_channel_files_load(tmp_path):
    env = builtin("studio", 8)
    save_cube_exr(tmp_path / "half.exr", env, "stacked", half=True)
    assert np.array_equal(load_env(str(tmp_path / "half.exr")).faces, env.faces.astype(np.float16).astype(np.float32))
    img = env.faces.reshape(48, 8, 3)
    rgba = np.concatenate([img, np.full((48, 8, 1), 0.25, np.float32)], -1)
    OpenEXR.File({"type": OpenEXR.scanlineimage}, {"RGBA": rgba}).write(str(tmp_path / "rgba.exr"))
    assert np.array_equal(load_env(str(tmp_path / "rgba.exr")).faces, env.faces)
    mixed = {"R": img[..., 0].astype(np.float16), "G": img[..., 1].copy(), "B": img[..., 2].copy()}
    OpenEXR.File({"type": OpenEXR.scanlineimage}, mixed).write(str(tmp_path / "mixed.exr"))
    got = load_env(str(tmp_path / "mixed.exr")).faces
    assert np.array_equal(got[..., 1:], env.faces[..., 1:])


def test_multipart_faces_are_found_by_name_in_any_order(tmp_path):
    env = builtin("sky", 8)
    names = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")
    parts = [OpenEXR.Part({"type": OpenEXR.scanlineimage}, {c: env.faces[i][..., k].copy() for k, c in enumerate("RGB")},
                          name=names[i]) for i in reversed(range(6))]
    OpenEXR.File(parts).write(str(tmp_path / "named.exr"))
    assert np.array_equal(load_env(str(tmp_path / "named.exr")).faces, env.faces)


# --- bad input: one line naming the file, and nothing of the library's own on stderr -------------

def _write(path, channels, multipart=None):
    if multipart:  # the parts of one file share a display window; each has its own data window
        window = (np.array([0, 0], np.int32), np.array([7, 7], np.int32))
        parts = [OpenEXR.Part({"type": OpenEXR.scanlineimage, "displayWindow": window}, ch, name=name)
                 for name, ch in multipart]
        OpenEXR.File(parts).write(str(path))
    else:
        OpenEXR.File({"type": OpenEXR.scanlineimage}, channels).write(str(path))


def _rgb(h, w, value=1.0):
    return {c: np.full((h, w), value, np.float32) for c in "RGB"}


def _fails(capfd, what, *needles):
    with pytest.raises(LessonError) as e:
        load_env(str(what))
    message = str(e.value)
    assert "\n" not in message
    for needle in needles:
        assert needle in message, message
    assert capfd.readouterr().err == ""  # OpenEXR's complaints stay off the terminal
    return message


def test_truncated_garbage_and_empty_files(tmp_path, capfd):
    save_cube_exr(tmp_path / "good.exr", builtin("sky", 16))
    data = (tmp_path / "good.exr").read_bytes()
    (tmp_path / "cut.exr").write_bytes(data[:len(data) // 2])  # OpenEXR 3.5: zero parts, no error
    _fails(capfd, tmp_path / "cut.exr", "cut.exr", "truncated or corrupt")
    (tmp_path / "junk.exr").write_bytes(np.random.default_rng(0).bytes(3000))
    _fails(capfd, tmp_path / "junk.exr", "junk.exr", "not a readable EXR")
    (tmp_path / "empty.exr").write_bytes(b"")
    _fails(capfd, tmp_path / "empty.exr", "empty.exr", "not a readable EXR")


def test_a_zero_by_zero_image(tmp_path, capfd):
    _write(tmp_path / "one.exr", _rgb(1, 1))
    data = bytearray((tmp_path / "one.exr").read_bytes())
    for attr in (b"dataWindow\0box2i\0", b"displayWindow\0box2i\0"):  # make the windows empty
        i = data.index(attr) + len(attr) + 4
        data[i:i + 16] = struct.pack("<4i", 0, 0, -1, -1)
    (tmp_path / "zero.exr").write_bytes(bytes(data))
    _fails(capfd, tmp_path / "zero.exr", "zero.exr", "not a readable EXR")  # the library refuses it
    with pytest.raises(LessonError, match=r"^z\.exr: the image is 0 x 0: empty$"):
        envfile.env_from_image(np.zeros((0, 0, 3), np.float32), "z.exr")


def test_missing_channels(tmp_path, capfd):
    _write(tmp_path / "y.exr", {"Y": np.ones((16, 32), np.float32)})
    _fails(capfd, tmp_path / "y.exr", "y.exr", "no channel R, G, B", "found Y")
    _write(tmp_path / "rg.exr", {"R": np.ones((16, 32), np.float32), "G": np.ones((16, 32), np.float32)})
    _fails(capfd, tmp_path / "rg.exr", "rg.exr", "no channel B")


def test_faces_that_are_not_square_or_not_alike(tmp_path, capfd):
    parts = [(name, _rgb(8, 8)) for name in FACE_FILES]
    parts[2] = ("py", _rgb(8, 4))
    _write(tmp_path / "oblong.exr", None, parts)
    _fails(capfd, tmp_path / "oblong.exr", "oblong.exr: part py", "4 x 8", "square")
    parts[2] = ("py", _rgb(4, 4))
    _write(tmp_path / "unequal.exr", None, parts)
    _fails(capfd, tmp_path / "unequal.exr", "unequal.exr", "differ in size", "py 4 x 4")
    for i, face in enumerate(FACE_FILES):
        _write(tmp_path / f"six_{face}.exr", _rgb(8, 8) if i != 4 else _rgb(8, 6))
    _fails(capfd, tmp_path / "six_{face}.exr", "six_pz.exr", "6 x 8", "square")
    (tmp_path / "six_pz.exr").unlink()
    _fails(capfd, tmp_path / "six_{face}.exr", "six_pz.exr", "file not found")


def test_wrong_parts(tmp_path, capfd):
    _write(tmp_path / "two.exr", None, [("a", _rgb(8, 16)), ("b", _rgb(8, 16))])
    _fails(capfd, tmp_path / "two.exr", "two.exr", "2 parts")
    _write(tmp_path / "names.exr", None, [(f"p{i}", _rgb(8, 8)) for i in range(6)])
    _fails(capfd, tmp_path / "names.exr", "names.exr", "p0, p1", "px, nx, py, ny, pz, nz")


def test_neither_latlong_nor_stacked_cube(tmp_path, capfd):
    _write(tmp_path / "odd.exr", _rgb(20, 30))
    _fails(capfd, tmp_path / "odd.exr", "odd.exr", "30 x 20", "neither a lat-long map", "stacked cube")


def test_nan_and_inf_texels(tmp_path, capfd):
    img = np.ones((16, 32, 3), np.float32)
    img[2, 3, 0] = img[5, 6, 1] = img[7, 7, 2] = np.nan
    img[9, 9] = np.inf
    img[10, 1, 1] = -np.inf
    save_latlong_exr(tmp_path / "nan.exr", img)
    _fails(capfd, tmp_path / "nan.exr", "nan.exr", "5 texels are NaN or Inf", "--sanitize")
    env = load_env(str(tmp_path / "nan.exr"), sanitize=True)
    assert np.isfinite(env.faces).all()
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nan.exr" in err[0] and "replaced 5" in err[0]
    # sanitising gives 0 where the bad texels were: less energy than the clean map
    clean = img.copy()
    clean[~np.isfinite(clean).all(-1)] = 0
    np.testing.assert_allclose(env.energy(), EnvMap(latlong_to_cube(clean, 8), "c").energy(), rtol=1e-6)


def test_small_negative_texels_are_clamped_with_one_warning(tmp_path, capfd):
    img = np.ones((16, 32, 3), np.float32)
    img[3, 4:11, 1] = -1e-3
    img[8, 8, 2] = -2.5e-3
    save_latlong_exr(tmp_path / "neg.exr", img, half=True)
    env = load_env(str(tmp_path / "neg.exr"))
    assert (env.faces >= 0).all()
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "neg.exr" in err[0] and "clamped 8 negative texels" in err[0] and "-0.0025" in err[0]


def test_a_command_warns_once_however_often_it_reads_the_map(tmp_path, capfd):
    """`render` reads the map to check the input, then the renderer reads it again: the
    clamped texels are said once; the next command says it again."""
    from lesson_app import cli

    img = np.ones((16, 32, 3), np.float32)
    img[3, 4:11, 1] = -1e-3
    save_latlong_exr(tmp_path / "neg.exr", img, half=True)
    argv = ["render", "--step", "env_shadows", "--env", str(tmp_path / "neg.exr"), "--size", "32x18",
            "--out", str(tmp_path / "a.png")]
    for _ in range(2):
        assert cli.main(argv) == 0
        err = [l for l in capfd.readouterr().err.splitlines() if "warning" in l]
        assert len(err) == 1 and "clamped 7 negative texels" in err[0], err


def test_unknown_names_and_missing_files(tmp_path, capfd):
    _fails(capfd, "studo", "unknown environment map 'studo'", "did you mean 'studio'", "sky, studio, white, sun, stage")
    _fails(capfd, tmp_path / "nowhere.exr", "nowhere.exr", "file not found")
    _fails(capfd, tmp_path, "is a folder")
