"""Slides 2.4-2.5: the per-pixel filter size of step `filter_size`, drawn from the side for one
pixel of a real frame (scene `contact`): the area light, the near plane, the blocker, the
virtual plane at the average blocker depth z_avg, the receiver; the initial filter (the light
seen from the receiver, cut by the near plane: the search region) and the adjusted one (the
penumbra, by similar triangles, seen from the light's centre on the near plane), to scale.

The step leaves per pixel (z_avg, [w * f_bar], search radius, penumbra radius) in the frame
target `light_debug`; z_avg there is CSM's estimate (paper section 3.2). Beside it, the
brute-force average: the mean depth of the texels with z < d in the same search box of the
read-back shadow map."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Rectangle

from lesson_app.figures import style
from lesson_app.figures.frames import light_texture
from lesson_app.figures.registry import Made
from lesson_app.reference.fourier import offset_receiver
from lesson_app.scene import transforms as tf


def receiver_depth(P, N, light, frustum, knobs, size: int, reach: float = 1.0) -> float:
    """The receiver's depth as the step's blocker search takes it: light depth, less the
    depth and slope bias for a kernel reaching `reach` texels (light_pass.glsl's
    shadow_coord), less CSM's offset of offset / M (04_filter_size/visibility.frag)."""
    to_light = light.position - P
    to_light /= np.linalg.norm(to_light)
    cos_ray = np.clip(abs(N @ to_light), 0.05, 1.0)
    cos_axis = np.clip(abs(N @ frustum.axis), 0.0, 1.0)
    gradient = np.sqrt(1.0 - cos_axis ** 2) / cos_ray
    slope = (knobs["slope_bias"] * (1.0 + reach) * gradient * frustum.texel_world(P[None], size)[0]
             / (frustum.far - frustum.near))
    d = frustum.depth(P[None])[0] - (knobs["depth_bias"] + slope)
    return float(offset_receiver(d, knobs["offset"], knobs["M"]))


def box_weights(centre: float, radius: float, n: int) -> np.ndarray:
    """How much of each texel [i, i + 1] the box [centre - radius - 1/2, centre + radius + 1/2]
    covers (the step's fractional boxes)."""
    i = np.arange(n)
    lo, hi = np.clip(centre - radius - 0.5, 0, n), np.clip(centre + radius + 0.5, 0, n)
    return np.clip(np.minimum(hi, i + 1) - np.maximum(lo, i), 0.0, None)


def brute_force_blockers(zmap_gl: np.ndarray, uv, radius: float, d: float) -> tuple[float, float]:
    """(mean depth, share of the box) of the texels with z < d in the search box around uv;
    zmap_gl has row 0 at v = 0."""
    n = zmap_gl.shape[0]
    w = np.outer(box_weights(uv[1] * n, radius, n), box_weights(uv[0] * n, radius, n))
    blocker = w * (zmap_gl < d)
    total = blocker.sum()
    mean = float((blocker * zmap_gl).sum() / total) if total > 0 else float("nan")
    return mean, float(total / w.sum())


def choose_pixel(outputs, debug, frustum, zmap_gl) -> tuple[int, int]:
    """A ground pixel in a penumbra whose shadow-map row, inside its search box, crosses the
    most of a blocker well in front of it (0.05 of the depth range): so that the side view,
    which shows that row, shows the blocker that makes the penumbra."""
    V, A, P = outputs["V"], outputs["A"], outputs["P"]
    ok = (A > 0) & (np.abs(P[..., 1]) < 1e-3) & (V > 0.2) & (V < 0.8) & (debug[..., 1] > 0.1)
    if not ok.any():
        raise RuntimeError("no ground pixel in a penumbra: the scene has changed")
    rows, cols = np.nonzero(ok)
    n = zmap_gl.shape[0]
    uv = frustum.uv(P[rows, cols].astype(np.float64))
    d = frustum.depth(P[rows, cols].astype(np.float64))
    tx, ty = np.clip((uv * n).astype(int), 0, n - 1).T
    reach = debug[rows, cols, 2]
    offsets = np.arange(-n // 2, n // 2)
    inside = np.abs(offsets[None, :]) <= reach[:, None]
    z = zmap_gl[ty[:, None], np.clip(tx[:, None] + offsets[None, :], 0, n - 1)]
    score = (inside & (z < d[:, None] - 0.05)).sum(1) - np.abs(V[rows, cols] - 0.5)
    best = int(np.argmax(score))
    return int(rows[best]), int(cols[best])


@dataclass
class SideView:
    """The side view's numbers: world units across the light (its x axis) and along its
    depth axis, with the light's centre at (0, 0)."""

    near: float
    half_size: float  # h: the light's half width
    x_r: float  # the receiver point
    z_r: float
    z_b: float  # the virtual plane (CSM's z_avg), and the brute-force one
    z_b_brute: float
    texel: float  # world units per texel on the near plane
    search_near: float  # the step's search box and adjusted filter, widths on the near plane
    filter_near: float

    @staticmethod
    def of(frustum, light, P, z_avg, z_brute, search_r, penumbra_r, n) -> "SideView":
        near, span = frustum.near, frustum.far - frustum.near
        texel = 2 * frustum.half_extent[0] / n
        x_r = float(tf.apply(P[None], frustum.view)[0, 0])
        z_r = near + span * float(frustum.depth(P[None])[0])
        # The step's boxes are 2r + 1 texels wide (r + 1/2 each side of the point).
        return SideView(near, light.width / 2, x_r, z_r, near + span * z_avg,
                        near + span * z_brute, texel, (2 * search_r + 1) * texel,
                        (2 * penumbra_r + 1) * texel)

    @property
    def on_near(self) -> float:
        """Where the point is seen from the light's centre, on the near plane."""
        return self.x_r * self.near / self.z_r

    @property
    def search_geometric(self) -> float:
        """Step 1 of slide 2.4 by hand: the light seen from the receiver, cut by the near
        plane, 2 h (z_r - n) / z_r."""
        return 2 * self.half_size * (self.z_r - self.near) / self.z_r

    @property
    def penumbra_receiver(self) -> float:
        """Step 3 by similar triangles (PCSS): 2 h (z_r - z_b) / z_b on the receiver."""
        return 2 * self.half_size * (self.z_r - self.z_b) / self.z_b


def make(ctx) -> Made:
    # The lecture's three stages (slides 2.4-2.5) with the paper's single search: the step's
    # second read (its knob `second_read`) would search a smaller box than the one drawn.
    with ctx.frame("filter_size", "contact", sets=["second_read=false"]) as (result, job):
        debug = result.frame.read_target("light_debug")
        normals = result.frame.read_target("gbuffer_normal")
        zmap = light_texture(result.frame.targets["shadow_map"])[::-1]  # GL's rows, v up
        frustum = result.frame.frusta[job.scene.lights[0].name]
    knobs = job.knobs
    light = job.scene.lights[0].scaled(float(knobs["light_size"]))
    n = zmap.shape[0]
    pixel = choose_pixel(result.outputs, debug, frustum, zmap)
    P = result.outputs["P"][pixel].astype(np.float64)
    N = normals[pixel][:3].astype(np.float64)
    N /= np.linalg.norm(N)
    z_avg, L, search_r, penumbra_r = (float(v) for v in debug[pixel])
    uv = frustum.uv(P[None])[0]
    # The step's search counts first what lies in front of the receiver's own plane (the bias of
    # the whole box's reach), and where that is nothing, what lies in front by a texel's slope.
    d = receiver_depth(P, N, light, frustum, knobs, n, reach=search_r)
    z_brute, share = brute_force_blockers(zmap, uv, search_r, d)
    if share < 0.02:
        d = receiver_depth(P, N, light, frustum, knobs, n)
        z_brute, share = brute_force_blockers(zmap, uv, search_r, d)
    g = SideView.of(frustum, light, P, z_avg, z_brute, search_r, penumbra_r, n)

    fig = style.figure(15.0, 10.8)
    top, bottom = fig.subfigures(2, 1, height_ratios=(1.0, 0.95))
    _side_view(top.subplots(), g, zmap, uv, frustum)
    left, right = bottom.subplots(1, 2, width_ratios=(1, 1.1))
    _search_box(left, zmap, uv, search_r, penumbra_r, d)
    left.set_title(f"the search box on the {n} × {n} shadow map")
    right.set_title("the step's numbers, and the same by hand")
    _table(right, [
        ("receiver depth d", f"{d:.3f}"),
        ("1. search box (light_debug)", f"{2 * search_r + 1:.1f} texels"),
        ("    by hand: 2h (z_r − n) / z_r, + 1 texel", f"{g.search_geometric / g.texel + 1:.1f} texels"),
        ("2. z_avg, CSM estimate (light_debug)", f"{z_avg:.3f}"),
        ("    z_avg, brute force (z < d)", f"{z_brute:.3f}"),
        ("    blockers' share: CSM L, brute", f"{L:.2f}, {share:.2f}"),
        ("3. penumbra: 2h (z_r − z_b) / z_b", f"{g.penumbra_receiver:.3f} m"),
        ("4. adjusted filter (light_debug)", f"{2 * penumbra_r + 1:.1f} texels"),
        ("    by hand: penumbra × n / z_r, + 1 texel",
         f"{g.penumbra_receiver * g.near / g.z_r / g.texel + 1:.1f} texels"),
    ])
    caption = (
        "For one pixel of a frame of step `filter_size` on scene `contact`, with the paper's single "
        "search (`second_read=false`): a ground point in the "
        f"box's penumbra, at ({P[0]:.2f}, {P[1]:.2f}, {P[2]:.2f}). Top, to scale, seen along the "
        "light's vertical axis: the area light, the near plane, the row of the shadow map through "
        "the point (the box and the ground as the light sees them) and the receiver point. 1: the "
        "light seen from the point, cut by the near plane: the search region, "
        f"{2 * search_r + 1:.1f} texels wide. 2: the blockers' average depth, z_avg = {z_avg:.3f} "
        "(CSM's estimate, the frame's `light_debug` target), places a virtual plane; the "
        "brute-force mean depth of the texels with z < d in the same box of the read-back map is "
        f"{z_brute:.3f}. 3: by similar triangles, the penumbra on the receiver, "
        f"{g.penumbra_receiver:.2f} m; 4: seen from the light's centre on the near plane, the "
        f"adjusted filter, {2 * penumbra_r + 1:.1f} texels, with which CSM filters. Bottom: the "
        "search box on the map, its blockers (z < d: the box, and the ground where it tilts "
        "towards the light) and the adjusted filter inside it; the numbers, the step's beside "
        "those worked out by hand.")
    return Made(fig, caption, {
        "pixel": pixel, "P": P, "debug": debug[pixel], "d": d, "z_avg": z_avg,
        "z_avg_brute": z_brute, "blocker_share": share, "side_view": g})


def _side_view(ax, g: SideView, zmap, uv, frustum) -> None:
    """Depth runs left to right (the light on the left), the light's x axis upwards."""
    h, n0, xr, zr = g.half_size, g.near, g.x_r, g.z_r
    bar = {"lw": 7, "solid_capstyle": "butt"}
    _scene_slice(ax, zmap, uv, frustum)
    ax.plot([0, 0], [-h, h], color=style.ORANGE, **bar, label=f"area light, {2 * h:g} m")
    ax.axvline(n0, color=style.GREY, ls="--", lw=1.2, label="near plane")
    for edge in (-h, h):  # the light seen from the receiver
        ax.plot([0, zr], [edge, xr], color=style.ORANGE, lw=1.2)
    ax.plot([n0, n0], g.on_near + np.array([-0.5, 0.5]) * g.search_near, color=style.ORANGE,
            **bar, label="1. initial filter (search region)")
    ax.axvline(g.z_b, color=style.GREEN, lw=1.8, ls="-.", label="2. virtual plane at z_avg (CSM)")
    ax.axvline(g.z_b_brute, color=style.PURPLE, lw=1.8, ls=":", label="    z_avg by brute force")
    half = g.penumbra_receiver / 2
    for edge, end in ((-h, xr + half), (h, xr - half)):  # through the blocker's edge
        ax.plot([0, zr], [edge, end], color=style.GREEN, lw=1.2)
    for end in (xr - half, xr + half):  # the penumbra seen from the light's centre
        ax.plot([0, zr], [0, end], color=style.BLUE, lw=1.0, ls="--")
    ax.plot([zr, zr], [xr - half, xr + half], color=style.GREEN, **bar,
            label="3. penumbra on the receiver")
    ax.plot([n0, n0], g.on_near + np.array([-0.5, 0.5]) * g.filter_near, color=style.BLUE, **bar,
            label="4. adjusted filter")
    ax.plot([g.z_b], [xr * g.z_b / zr], "o", color=style.GREEN, ms=6)
    ax.plot([zr], [xr], "o", color=style.VERMILLION, ms=10, label="the pixel's point x")
    ax.set_xlim(-0.25, zr + 0.35)
    ax.set_ylim(min(-h, xr) - 0.35, max(h, xr) + 0.35)
    ax.set_aspect("equal")
    ax.set_xlabel("depth along the light's axis (m)")
    ax.set_ylabel("across (m)")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title("side view along the light's vertical axis, to scale: one shadow-map row")


def _scene_slice(ax, zmap, uv, frustum) -> None:
    """The shadow-map row through the point, as world points of the side view."""
    n = zmap.shape[0]
    near, span = frustum.near, frustum.far - frustum.near
    row = zmap[int(np.clip(uv[1] * n, 0, n - 1))]
    depth = near + span * row
    # The window may sit off the axis (fitted to what the camera sees): its centre, then the texel.
    x = (frustum.centre[0] + (2 * (np.arange(n) + 0.5) / n - 1) * frustum.half_extent[0]) * depth / near
    seen = row < 1.0
    ax.plot(depth[seen], x[seen], "s", color=style.BLACK, ms=2.5,
            label="shadow-map row: what the light sees")


def _search_box(ax, zmap, uv, search_r, penumbra_r, d) -> None:
    n = zmap.shape[0]
    cx, cy = uv[0] * n, uv[1] * n
    reach = int(np.ceil(search_r)) + 3
    c0, r0 = max(int(cx) - reach, 0), max(int(cy) - reach, 0)
    crop = zmap[r0:r0 + 2 * reach + 1, c0:c0 + 2 * reach + 1]
    extent = (c0 - cx, c0 + crop.shape[1] - cx, r0 - cy, r0 + crop.shape[0] - cy)
    ax.imshow(crop, cmap="gray", origin="lower", extent=extent, vmin=crop.min(), vmax=crop.max())
    ax.imshow(np.ma.masked_where(crop >= d, np.ones_like(crop)), alpha=0.5, origin="lower",
              extent=extent, cmap=ListedColormap([style.VERMILLION]))
    for r, colour, label in ((search_r, style.ORANGE, "1. initial filter (search box)"),
                             (penumbra_r, style.BLUE, "4. adjusted filter")):
        ax.add_patch(Rectangle((-r - 0.5, -r - 0.5), 2 * r + 1, 2 * r + 1, fill=False,
                               edgecolor=colour, lw=3, label=label))
    ax.plot([0], [0], "o", color=style.VERMILLION, ms=6)
    ax.add_patch(Rectangle((0, 0), 0, 0, color=style.VERMILLION, alpha=0.5,
                           label="blockers: z < d"))
    ax.set_xlabel("texels from the point")
    ax.set_ylabel("texels from the point")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncols=2, fontsize=11)


def _table(ax, rows) -> None:
    ax.axis("off")
    for i, (name, value) in enumerate(rows):
        y = 1.0 - (i + 0.5) / len(rows)
        ax.text(0.0, y, name, transform=ax.transAxes, va="center", fontsize=13)
        ax.text(1.0, y, value, transform=ax.transAxes, va="center", ha="right", fontsize=13,
                family="monospace")
