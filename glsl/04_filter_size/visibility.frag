#version 330 core
// Step 4, an area light's soft shadow with a per-pixel filter size (slides 2.4-2.5, paper
// section 3.2), as PCSS does it but with no search loop over texels:
//   1. the light's extent seen from the receiver, cut by the near plane: the search region;
//   2. the average depth of the blockers in it, z_avg = [w * (f_bar z)] / [w * f_bar],
//      f_bar = 1 - f, both read from the summed-area tables of the CSM expansion;
//   3. a virtual plane at z_avg: by similar triangles the penumbra's width;
//   4. CSM with that kernel, through the summed-area table (any box per pixel, O(1)).
#include "common/light_pass.glsl"
#include "common/csm.glsl"
#include "common/sat.glsl"
#include "common/area_light.glsl"

uniform int u_M;
uniform int u_blocker_M;
uniform float u_alpha;
uniform float u_offset;
uniform float u_scale;
uniform int u_normalise;
uniform int u_filter;  // FILTER_SAT or FILTER_MIP (the knob's choices)
uniform float u_sharpen;  // A of Annen's thesis, eq. 5.9
uniform float u_sharpen_falloff;  // B
uniform usampler2DArray u_sat;
uniform sampler2DArray u_filtered;  // mip: the basis and its mip chain
uniform float u_sat_scale;

// Each layer's mean over the box of half-width r + 1/2 texels (fractional, x and y) centred
// on the point's continuous shadow-map position: 2r + 1 texels wide, shrunk about its centre
// near the map's edge (common/area_light.glsl's inside_radius). A box several layers are read
// over: where it reads the summed-area table (or the mip level), computed once for all of them.
struct Box {
    SatBox sat;
    vec2 uv;
    float lod;
};

Box make_box(vec2 uv, vec2 r) {
    r = inside_radius(uv, r, textureSize(u_sat, 0).xy);
    Box b;
    b.uv = uv;
    b.lod = log2(2.0 * max(r.x, r.y) + 1.0);
    if (u_filter == FILTER_SAT) {
        vec2 centre = uv * vec2(textureSize(u_sat, 0).xy);
        b.sat = sat_box(u_sat, centre - r - 0.5, centre + r + 0.5, u_sat_scale);
    }
    return b;
}

vec4 box_mean(int layer, Box b) {
    if (u_filter == FILTER_SAT) return sat_box_mean_at(u_sat, layer, b.sat);
    return textureLod(u_filtered, vec3(b.uv, float(layer)), b.lod);
}

// Step 2: [w * f_bar] and [w * f_bar z] over the search box, f_bar = 1 - f expanded in the same
// basis: [w * f z] = [w * z] / 2 + sum a_k(d) [w * z B_k(z)]. Normalised as the visibility is,
// so that a box with no caster gives exactly L = 0. Lightly damped: undamped, the series
// overshoots 1 by 7 % half a step in front of d, where an offset receiver's own texels sit;
// they count as negative blockers, and where the real ones are near the light (small z against
// the receivers' large z) z_avg falls to 0. More damping widens the step instead, and counts
// the receiver's own texels as part blockers.
const float BLOCKER_ALPHA = 0.5;

// The search at both receiver depths it may need (below) at once: the box and so its filtered
// basis are the same, so each layer is read once, and each harmonic's coefficients serve f,
// f z and the empty kernel's value (common/csm.glsl). Accumulated in place, not kept in
// arrays: a shader's arrays cost every pixel, whether it reaches them or not.
// Returns (L, [w * f_bar z]) for d0 in xy and for d1 in zw.
vec4 blockers(float d0, float d1, vec2 uv, vec2 r) {
    Box box = make_box(uv, r);
    int Mb = min(u_blocker_M, u_M), L = csm_layers(u_M), Lb = csm_layers(Mb);
    float z = box_mean(L + Lb, box).x;
    vec3 s0 = vec3(0.5, 0.5 * z, 0.5), s1 = s0;  // (f, f z, empty)
    CsmSeries c0 = csm_series(d0, Mb, BLOCKER_ALPHA), c1 = csm_series(d1, Mb, BLOCKER_ALPHA);
    for (int layer = 0; layer < Lb; ++layer) {
        vec4 F = box_mean(layer, box), FZ = box_mean(L + layer, box);
        for (int j = 0; j < 2; ++j) {
            int k = 2 * layer + 1 + j;
            if (k > Mb) break;
            vec2 Fk = (j == 0) ? F.xy : F.zw, FZk = (j == 0) ? FZ.xy : FZ.zw;
            vec2 a0 = csm_next(c0), a1 = csm_next(c1);
            s0 += vec3(csm_term(a0, Fk), csm_term(a0, FZk), a0.y);
            s1 += vec3(csm_term(a1, Fk), csm_term(a1, FZk), a1.y);
        }
    }
    float e0 = (u_normalise == 1) ? max(s0.z, 0.5) : 1.0, e1 = (u_normalise == 1) ? max(s1.z, 0.5) : 1.0;
    return vec4(1.0 - s0.x / e0, z - s0.y / e0, 1.0 - s1.x / e1, z - s1.y / e1);
}

float csm_visibility(float d, Box box) {
    float f = 0.5, empty = 0.5;
    CsmSeries series = csm_series(d, u_M, u_alpha);
    for (int layer = 0; layer < csm_layers(u_M); ++layer) {
        vec4 D = box_mean(layer, box);
        for (int j = 0; j < 2; ++j) {
            int k = 2 * layer + 1 + j;
            if (k > u_M) break;
            vec2 a = csm_next(series);
            f += csm_term(a, (j == 0) ? D.xy : D.zw);
            empty += a.y;
        }
    }
    if (u_normalise == 1) f /= max(empty, 0.5);
    return clamp(u_scale * (f - 0.5) + 0.5, 0.0, 1.0);
}

// The receiver's tangent plane (common/receiver_plane.glsl) and how steeply its depth changes
// per texel here, set once per pixel.
#include "common/receiver_plane.glsl"
vec2 g_slope, g_uv;

// A box's receiver depth: the point's own, less the constant bias and the fall of its plane to
// the box's nearest corner (a texel past it, the test's own footprint), then CSM's offset,
// clamped to [0, 1] (see step 3). On a plane the box's every texel then lies behind it: a
// receiver never shadows itself, whatever the light's angle.
float receiver_depth(Surface s, vec2 reach) {
    float own = light_depth(s.position);
    float fall = u_depth_bias + u_slope_bias * plane_fall(g_uv, reach + 1.0, textureSize(u_sat, 0).xy, own);
    return clamp(own - fall - u_offset / float(u_M), CSM_RECEIVER_MIN, 1.0);
}

// How far (normalised depth) the filter's receiver plane may fall from its centre to its
// corner, once the blockers are at z_avg: as far as keeps them three steps in front of the
// receiver it sets (one for the series' step, one for the contact test's band beyond it, which
// would otherwise take them as contacts and draw them hard, one to spare); at least a step. At
// a grazing light the box is cut to it along the light's direction (common/receiver_plane.glsl,
// plane_limited); a blocker near the light leaves the filter its whole width. The search, before
// any blocker is known, may fall two steps (visibility() below).
float fall_budget(Surface s, float z_avg) {
    float step = 1.0 / float(u_M);
    float room = light_depth(s.position) - u_depth_bias - (u_offset + 3.0) * step - z_avg;
    return max(step, room);
}

// Contacts (an addition to the paper's method; contact_texels = 0 turns it off). CSM's smooth
// step is about 1/M of the depth range wide, and the offset that keeps lit surfaces lit moves
// the receiver half of that towards the light: a blocker closer than (offset + 1) / M to its
// receiver is not seen, or only in part, and the contact shadow leaks. The exact test of
// common/contact_test.glsl takes the blockers CSM, whose receiver sits at d, does not see:
// nearer than one step in front of it. Its samples close in where the plane falls by more
// than half a step across a texel.
#include "common/contact_test.glsl"

float contact_visibility(Surface s, ShadowCoord c, float d) {
    float own = light_depth(s.position), step = 1.0 / float(u_M);
    return contact_visibility(s, c, g_slope, own - d + step, 0.5 * step);
}

#include "common/blocker_search.glsl"

uniform int u_second_read;  // 1: the search read again over the penumbra's own region (2b below)

// No blocker found: lit but for a contact.
float contact_only(Surface s, ShadowCoord c, BlockerSearch b, vec2 search, float texel) {
    float v_contact = (u_contact_texels > 0) ? contact_visibility(s, c, b.d) : 1.0;
    float contact_width = (v_contact < 1.0) ? float(2 * u_contact_texels + 1) * texel : 1e30;
    g_debug = vec4(b.d, b.share, search.x, 0.0);
    g_filter_width = min(2.0 * min(search.x, search.y) * texel, contact_width);
    return v_contact;
}

float visibility(Surface s) {
    ShadowCoord c = shadow_coord(s, 0.0);
    if (!c.inside) return 1.0;
    ivec2 size = textureSize(u_sat, 0).xy;
    set_receiver_plane(s);
    g_uv = c.uv;
    g_slope = plane_slope(c.uv, size);
    // 1. The search region (common/area_light.glsl): the light's extent, seen from the
    // receiver, on the near plane, cut where the receiver's plane falls through the series'
    // step. Cut to the map, z_avg (a ratio) does not change.
    vec2 search = plane_limited(search_region(s, size), g_slope, 2.0 / float(u_M));
    // 2. The average blocker depth, from the CSM expansion over the region (blockers() above;
    // blocker_search() says which texels count). With none, lit but for a contact: never
    // divide by a vanishing [w * f_bar].
    BlockerSearch b = blocker_search(s, c.uv, search);
    // The narrowest feature V can have here, for light_accumulate.glsl: with no blocker, V is
    // lit over the whole search region; a contact's exact test is as sharp as its texels.
    float texel = texel_world(s.position);
    if (b.share < BLOCKERS_MIN) return contact_only(s, c, b, search, texel);
    // 2b. Read again where blockers at z_avg can shadow the point from (step 11's second read):
    // over the search region, sized for blockers at the near plane, the texels that count are
    // any in front of the receiver, and the ground in front of a wall's foot, below the point in
    // the map, pulls z_avg far towards the light and the penumbra wide, where no ray from the
    // point to the light meets it (a grazing light's lit wall goes grey near its foot). A blocker
    // at z_avg shadows the point only from within the light seen from the point, cut at z_avg:
    // its penumbra's own region. With none there, the point is lit but for a contact.
    if (u_second_read == 1) {
        b = blocker_search(s, c.uv, clamp(penumbra_region(s, b.z_avg, size), vec2(1.0), search));
        if (b.share < BLOCKERS_MIN) return contact_only(s, c, b, search, texel);
    }
    // 3. Similar triangles: the penumbra's width, seen on the near plane. No wider than the
    // map (a light far larger than the map's near plane, whose small blockers near the light
    // dim it by little): the part cut off is lit. Cut, as the search was, where the plane
    // falls through the step.
    vec2 penumbra = penumbra_region(s, b.z_avg, size);
    float penumbra_share = outside_share(penumbra, size);
    penumbra = plane_limited(min(penumbra, vec2(size)), g_slope, fall_budget(s, b.z_avg));
    // 4. CSM with that kernel, a box of fractional size at the point's exact position.
    float d = receiver_depth(s, penumbra);
    float v = 1.0 - (1.0 - csm_visibility(d, make_box(c.uv, penumbra))) * penumbra_share;
    // Optional contact sharpening (Annen's thesis, eq. 5.9): V^p, p = 1 + A exp(-B (d - z_avg)),
    // harder near the contact, where the blocker is close to the receiver.
    if (u_sharpen > 0.0) v = pow(v, 1.0 + u_sharpen * exp(-u_sharpen_falloff * (d - b.z_avg)));
    float v_contact = (u_contact_texels > 0) ? contact_visibility(s, c, d) : 1.0;
    float contact_width = (v_contact < 1.0) ? float(2 * u_contact_texels + 1) * texel : 1e30;
    g_debug = vec4(b.z_avg, b.share, search.x, penumbra.x);
    g_filter_width = min((2.0 * min(penumbra.x, penumbra.y) + 1.0) * texel, contact_width);
    return min(v, v_contact);
}

#include "common/light_accumulate.glsl"
