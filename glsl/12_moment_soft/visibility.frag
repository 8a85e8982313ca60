#version 330 core
// Step 12, moment soft shadows (Peters, Muenstermann, Wetzstein & Klein, I3D 2016, and the
// 2017 extended version): step 4's three stages with step 10's four moments in place of the
// 2M Fourier basis images, both read from one summed-area table:
//   1. the search region (common/area_light.glsl, as step 4);
//   2. the average blocker depth from the four moments over it;
//   3. the penumbra by similar triangles, and the Hamburger 4MSM bound over a box of that size;
// and, as step 4, the exact test over a few texels at contacts, where the bound bleeds light.
#include "common/light_pass.glsl"
#include "common/sat.glsl"
#include "common/area_light.glsl"
#include "10_msm/msm.glsl"
#include "common/receiver_plane.glsl"
#include "common/contact_test.glsl"

uniform float u_moment_bias;
uniform usampler2DArray u_sat;
uniform float u_sat_scale;
uniform vec2 u_sat_range;

// The moments' mean over the box of half size r (texels, fractional) centred at uv, shrunk at
// the map's edge as in step 4; decoded from the optimised quantisation after filtering (the
// transform is linear, so filtering and decoding commute).
vec4 moments(vec2 uv, vec2 r) {
    ivec2 size = textureSize(u_sat, 0).xy;
    r = inside_radius(uv, r, size);
    vec2 centre = uv * vec2(size);
    return msm_decode(sat_box_mean_smooth_range(u_sat, 0, centre - r - 0.5, centre + r + 0.5,
                                                 u_sat_scale, u_sat_range));
}

float receiver_depth(Surface s, vec2 reach) {
    return shadow_coord(s, max(reach.x, reach.y)).d;
}

// 2. The blockers in the search box, from its moments b: their share G is the 4MSM bound's
// shadow intensity at d, 1 - V; their mean depth follows from the first moment,
// b1 = G z_blockers + (1 - G) z_lit, with the lit share placed at d itself, the nearest a
// depth not in front of d can be: z_avg = (b1 - (1 - G) d) / G. Where lit texels lie behind d
// (a tilted receiver's far side, the map's empty texels at 1) z_avg comes out too deep and the
// penumbra too narrow: a thin pole's shadow stays hard along its length. Two other estimates
// measured worse on the accuracy scenes: the lit share at the receiver's own depth (right for
// its plane, but it leaks at contacts, 91 % of gap_2's umbra) and the 4MSM distribution's own
// depths in front of d (its nearest overshoots towards the light: wide penumbrae at contacts).
vec2 blockers_at(vec4 b, float d) {
    float g = 1.0 - msm_hamburger(b, d, u_moment_bias);
    return vec2(g, b.x - (1.0 - g) * d);  // (L, L z_avg)
}

// Both receiver depths the search may try (common/blocker_search.glsl), from one read of the box.
vec4 blockers(float d0, float d1, vec2 uv, vec2 r) {
    vec4 b = moments(uv, r);
    return vec4(blockers_at(b, d0), blockers_at(b, d1));
}

#include "common/blocker_search.glsl"

// Contacts (an addition to the paper's method, as step 4's; contact_texels = 0 turns it off).
// The 4MSM bound bleeds light where blockers stand close in front of their receiver: for two
// depth clusters, blockers of share G = 0.5 at 2 % of the depth range in front of the lit
// ones, it finds 0.39 of them, at 1 % 0.26; a share of 0.05 vanishes within 5 % (numpy, the
// step's bias). Wide boxes see the most such texels: a correct penumbra at a contact is lit
// through. The exact test over 3 x 3 texels takes the blockers within a tenth of the depth
// range, where the bound loses more than a quarter of a small share even at 20 %; its samples
// close in where the receiver's plane falls by more than an eighth of that across a texel.
const float CONTACT_GAP = 0.1;

float visibility(Surface s) {
    ShadowCoord c = shadow_coord(s, 0.0);
    if (!c.inside) return 1.0;
    ivec2 size = textureSize(u_sat, 0).xy;
    vec2 search = search_region(s, size);
    set_receiver_plane(s);
    float v_contact = (u_contact_texels > 0)
                      ? contact_visibility(s, c, plane_slope(c.uv, size), CONTACT_GAP, CONTACT_GAP / 8.0)
                      : 1.0;
    BlockerSearch b = blocker_search(s, c.uv, search);
    if (b.share < BLOCKERS_MIN) {  // no blocker: lit (but for a contact), never divided by a vanishing G
        g_debug = vec4(b.d, b.share, search.x, 0.0);
        return v_contact;
    }
    // 3. The penumbra, cut to the map as in step 4 (the part cut off is lit), and the 4MSM bound
    // of step 10 over it: one more box of the same table.
    vec2 penumbra = penumbra_region(s, b.z_avg, size);
    float penumbra_share = outside_share(penumbra, size);
    penumbra = min(penumbra, vec2(size));
    float d = receiver_depth(s, penumbra);
    float v = 1.0 - (1.0 - msm_hamburger(moments(c.uv, penumbra), d, u_moment_bias)) * penumbra_share;
    g_debug = vec4(b.z_avg, b.share, search.x, penumbra.x);
    return min(v, v_contact);
}

#include "common/light_accumulate.glsl"
