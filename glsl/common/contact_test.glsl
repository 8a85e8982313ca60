// The exact test at contacts, for the steps whose filtered test cannot see a blocker close to
// its receiver (step 4's CSM, whose step is 1/M of the depth range wide; step 12's moments,
// whose bound bleeds light there), after common/receiver_plane.glsl. There the penumbra is a
// few texels wide at most, and step 2's exact test over those texels is cheap and right. It
// counts only the close blockers, nearer than `gap` (normalised depth) in front of the
// receiver: the farther ones are the filtered test's, with their soft penumbrae.
uniform int u_contact_texels;  // the exact test's reach; 0: the filtered test alone

// One texel's exact test against the receiver's plane there (step 11's test), but never deeper
// than the point itself: a neighbour's texel behind the point (a wall the ground runs into, seen
// at a grazing light) is no blocker of it, wherever the plane runs. A texel at the cleared 1
// holds no caster (the ground past the far plane), and one farther than `band` in front of the
// receiver is the filtered test's. 1: lit; 0: a close blocker, whose depth is `z`.
float contact_texel(ivec2 q, ivec2 size, float own, float band, float bias, out float z) {
    z = texelFetch(u_shadow_map, clamp(q, ivec2(0), size - 1), 0).r;
    vec2 plane = plane_depth(vec2(q) + 0.5, size);
    float receiver = (plane.y > 0.0) ? min(plane.x, own) : own;
    return (z >= 1.0 || z < receiver - band) ? 1.0 : shadow_test(receiver - bias, z);
}

// How far the box of the close blockers' penumbra may reach, in units of the exact test's own
// reach (r + 1/2 texels): a blocker a few steps of the filtered test in front of its receiver
// casts a penumbra several texels wide at a grazing light (a board's top two metres in front of
// the ground at 2.5 degrees: 2.4 texels half width), which a box of r + 1/2 drew hard.
const float PENUMBRA_REACH = 3.0;

// PCSS over the few texels a contact's penumbra spans (Fernando 2005; common/area_light.glsl):
// the depth of the close blocker nearest the receiver over the (2r + 2)^2 texels about the
// point's continuous position t, its penumbra by similar triangles (not their mean depth: a
// blocker that runs along the light, a board nearly edge on, spans metres of depth over a few
// texels, and their mean gives a box wider than the board is near its end, where the truth's
// umbra is), then the exact test of each texel weighted by
// its overlap with a box of that half size about t (at least half a texel: the bilinear blend
// of the four texels about t, as hardware PCF does, rather than steps of whole texels).
// Along a side where the receiver's plane falls by more than `close_fall` across a texel, the
// box is narrower: at a grazing light one texel spans 29 of its widths of ground (2 degrees),
// and a neighbour's would smear a blocker's edge that far.
// A blocker beside the point, not in front of it: at its depth z the light seen from the point
// covers the texels within the penumbra region of z about the point; a blocker in a texel
// wholly outside it hides none of the point's light (a board's side seen a texel aside, at the
// ground point's own depth, at a grazing light). Such a texel says no more than the point's
// own texel does, and takes its value.
float contact_visibility(Surface s, ShadowCoord c, vec2 slope, float gap, float close_fall) {
    int r = u_contact_texels;
    ivec2 size = textureSize(u_shadow_map, 0);
    vec2 t = c.uv * vec2(size);
    float reach = float(r) + 0.5;
    // The bias of a test against the plane over the reach (common/receiver_plane.glsl,
    // plane_test_bias): on a flat receiver a few texels' depth, where one texel's slope bias at
    // 3 degrees (19 texel widths) lit the post's shadow at its foot (`grazing_post`); on a
    // curved one what its curve departs. The band of close blockers stays where the filtered
    // test's receiver puts it (one texel's slope bias, c.d, and `gap` in front of that): what
    // counts as a contact does not move with the exact test's bias.
    float own = light_depth(s.position), bias = plane_test_bias(s, c, float(r));  // c: shadow_coord(s, 0.0)
    float band = own - c.d + gap, z;
    vec2 limit = plane_limited(vec2(reach), slope, close_fall * reach);
    ivec2 lo = ivec2(floor(t - limit)), hi = ivec2(floor(t + limit));
    bool found = false;
    float nearest = 0.0;  // the close blocker nearest the receiver: the largest z
    for (int y = lo.y; y <= hi.y; ++y)
        for (int x = lo.x; x <= hi.x; ++x)
            if (contact_texel(ivec2(x, y), size, own, band, bias, z) < 1.0) { found = true; nearest = max(nearest, z); }
    if (!found) return 1.0;
    vec2 w = max(penumbra_region(s, nearest, size) + 0.5, vec2(0.5));
    w = clamp(plane_limited(w, slope, close_fall * max(w.x, w.y)), vec2(0.05), vec2(PENUMBRA_REACH * reach));
    bias = plane_test_bias(s, c, max(w.x, w.y));
    float own_texel = contact_texel(ivec2(floor(t)), size, own, band, bias, z);
    lo = ivec2(floor(t - w));
    hi = ivec2(floor(t + w));
    float lit = 0.0;  // over the box's area, 4 w.x w.y (w >= 0.05)
    for (int y = lo.y; y <= hi.y; ++y)
        for (int x = lo.x; x <= hi.x; ++x) {
            vec2 overlap = max(min(vec2(x + 1, y + 1), t + w) - max(vec2(x, y), t - w), 0.0);
            float weight = overlap.x * overlap.y;
            if (weight <= 0.0) continue;
            float v = contact_texel(ivec2(x, y), size, own, band, bias, z);
            vec2 nearest_edge = max(abs(vec2(x, y) + 0.5 - t) - 0.5, 0.0);
            if (v < 1.0 && any(greaterThan(nearest_edge, penumbra_region(s, z, size)))) v = own_texel;
            lit += weight * v;
        }
    return lit / (4.0 * w.x * w.y);
}
