"""numpy re-computations of what the shaders compute, from the frame's own read-backs."""

import numpy as np

from conftest import read_texture


def light_samples(frame, light_name: str, slope_bias: float, depth_bias: float, reach: float):
    """For every visible pixel: its shadow-map texel p (x, y), its biased receiver depth d, and
    the depth map, all from the read-back G-buffer and shadow map (as light_pass.glsl)."""
    fr = frame.frusta[light_name]
    pos = read_texture(frame.targets["gbuffer_position"], 4)
    nrm = read_texture(frame.targets["gbuffer_normal"], 4)
    zmap = read_texture(frame.targets["shadow_map"]).astype(np.float64)
    n = zmap.shape[0]
    seen = pos[..., 3] > 0.5
    P = pos[seen][:, :3].astype(np.float64)
    N = nrm[seen][:, :3].astype(np.float64)
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    to_light = -fr.axis if fr.ortho else fr.eye - P
    to_light = np.broadcast_to(to_light, P.shape)
    to_light = to_light / np.linalg.norm(to_light, axis=1, keepdims=True)
    cos_ray = np.clip(np.abs((N * to_light).sum(1)), 0.05, 1.0)
    cos_axis = np.clip(np.abs(N @ fr.axis), 0.0, 1.0)
    gradient = np.sqrt(1 - cos_axis ** 2) / cos_ray
    slope = slope_bias * (1 + reach) * gradient * fr.texel_world(P, n) / (fr.far - fr.near)
    d = fr.depth(P) - (depth_bias + slope)
    uv = fr.uv(P)
    texel = np.clip(np.floor(uv * n).astype(int), 0, n - 1)
    return seen, texel, d, zmap, uv


def plane_depth(fr, P, N, t, n):
    """The normalised depth where the light's ray through texel position t ((k, 2), a map of n)
    meets each point's tangent plane (P, N), and whether it does (glsl/common/receiver_plane.glsl)."""
    from lesson_app.scene import transforms as tf

    ndc = t / n * 2 - 1
    q = tf.apply(np.c_[ndc, -np.ones(len(ndc))], np.linalg.inv(fr.view_proj))  # on the near plane
    origin = q if fr.ortho else np.broadcast_to(fr.eye, q.shape)
    ray = np.broadcast_to(fr.axis, q.shape) if fr.ortho else q - fr.eye
    qn = (ray * N).sum(1)
    s = ((P - origin) * N).sum(1) / np.where(np.abs(qn) > 1e-12, qn, 1.0)
    ok = (np.abs(qn) > 1e-12) & (fr.ortho | (s > 0))
    return fr.depth(origin + ray * s[:, None]), ok


def plane_fall(fr, P, N, uv, r, n):
    """How far each point's tangent plane falls towards the light from the point to the nearest
    corner of the box of half size r (texels, (k, 2)) about its uv, in normalised depth."""
    own = fr.depth(P)
    least = own.copy()
    for sign in ((-1, -1), (1, -1), (-1, 1), (1, 1)):
        depth, ok = plane_depth(fr, P, N, uv * n + r * np.array(sign), n)
        least = np.minimum(least, np.where(ok, depth, own - 1.0))
    return own - least


def plane_slope(fr, P, N, uv, n):
    """|d depth / d texel| of each point's tangent plane in x and y, at its uv: (k, 2)."""
    out = []
    for axis in (np.array([0.5, 0.0]), np.array([0.0, 0.5])):
        (a, oa), (b, ob) = (plane_depth(fr, P, N, uv * n + sign * axis, n) for sign in (-1, 1))
        out.append(np.where(oa & ob, np.abs(b - a), 1.0))
    return np.stack(out, axis=1)


def plane_limited(r, slope, budget):
    """Boxes of half size r ((k, 2) texels) cut so that their plane falls by at most `budget`
    to the far corner, the steeper side first (as glsl/common/receiver_plane.glsl)."""
    drop = slope * r
    small = np.minimum(drop[:, 0], drop[:, 1])
    kept_small = np.minimum(small, 0.5 * budget)
    x_small = drop[:, 0] <= drop[:, 1]
    kept = np.where(x_small[:, None], np.c_[kept_small, budget - kept_small], np.c_[budget - kept_small, kept_small])
    scale = np.where(drop > kept, kept / np.maximum(drop, 1e-12), 1.0)
    return np.where((drop.sum(1) <= budget)[:, None], r, r * scale)


def on_texel_edge(uv, n, tol=1e-4):
    """Pixels whose shadow-map coordinate lies within `tol` texels of a texel boundary: float32
    on the GPU may pick the neighbouring texel there."""
    f = uv * n
    return (np.abs(f - np.round(f)) < tol).any(1)


def pcf_oracle(frame, light_name, kernel, slope_bias, depth_bias, tie=1e-5):
    """V per visible pixel as the box filter of the binary test over the k x k texels around
    p, and a mask of pixels whose test is decided within `tie` of equality for some texel
    (float32 on the GPU against float64 here may go either way there)."""
    r = kernel // 2
    seen, texel, d, zmap, uv = light_samples(frame, light_name, slope_bias, depth_bias, r)
    n = zmap.shape[0]
    lit = np.zeros(len(d))
    tied = np.zeros(len(d), bool)
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            x = np.clip(texel[:, 0] + dx, 0, n - 1)
            y = np.clip(texel[:, 1] + dy, 0, n - 1)
            z = zmap[y, x]
            lit += (d - z <= 0)
            tied |= np.abs(d - z) < tie
    tied |= on_texel_edge(uv, n)
    v = lit / kernel ** 2
    inside = ((uv >= 0) & (uv <= 1)).all(1)
    v[~inside] = 1.0
    away_from_border = ((texel >= r) & (texel <= n - 1 - r)).all(1)
    return seen, v, tied, away_from_border


def check_hard_case(result, case: str):
    """What every area-light step owes a hard case (tests of steps 4, 11 and 12): finite outputs,
    V in [0, 1], lit where nothing blocks, dark where everything does. Returns (V, the ground)."""
    for arr in result.outputs.values():
        assert np.isfinite(arr).all(), case
    v = result.outputs["V"]
    assert v.min() >= 0 and v.max() <= 1, case
    ground = (result.outputs["A"] > 0) & (np.abs(result.outputs["P"][..., 1]) < 1e-4)
    if case == "no blockers":
        assert np.abs(v - 1).max() <= 1e-3
    if case == "everything blocked":
        assert v[ground].max() <= 0.05
    return v, ground
