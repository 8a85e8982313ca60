// The blocker search of the steps whose estimate is filtered (step 4's CSM series, the moments),
// after common/area_light.glsl. Before including this file a step defines
//   float receiver_depth(Surface s, vec2 reach): its receiver depth for a box of that half size
//     (texels, x and y);
//   vec4 blockers(float d0, float d1, vec2 uv, vec2 r): over the box of half size r (texels) at
//     uv, for each of the two receiver depths below, the share L of what lies in front of it and
//     the mean of z over that part ([w * f_bar z]): (L0, [w * f_bar z]0, L1, [w * f_bar z]1).
//     Both at once: the box and what the filter left in it are the same, so a step reads them
//     once.
// Which texels count: first those in front of the receiver's own plane over the whole region
// (the slope-scaled bias of the region's reach: a plane never shadows itself, while a one-texel
// bias lets a receiver tilted to the light count its own nearer texels and pull z_avg towards
// itself); where there are none, those in front of it by a texel's slope (the paper's search;
// a grazing light needs it: there the whole region's slope spans more depth than the blockers
// stand in front of their receivers).
// Below this share: no blocker, lit; never divide by it (a filtered estimate is a little off 0
// where nothing blocks).
const float BLOCKERS_MIN = 0.02;

struct BlockerSearch {
    float d;  // the receiver depth the search used
    float share;  // L
    float z_avg;  // the average blocker depth, normalised, in [0, d]; 0 where share < BLOCKERS_MIN
};

BlockerSearch blocker_search(Surface s, vec2 uv, vec2 search) {
    BlockerSearch b;
    float d_region = receiver_depth(s, search), d_texel = receiver_depth(s, vec2(1.0));
    vec4 both = blockers(d_region, d_texel, uv, search);
    b.d = d_region;
    vec2 found = both.xy;
    if (found.x < BLOCKERS_MIN) {
        b.d = d_texel;
        found = both.zw;
    }
    b.share = found.x;
    // A blocker lies in front of its receiver: z_avg in [0, d].
    b.z_avg = (found.x < BLOCKERS_MIN) ? 0.0 : clamp(found.y / found.x, 0.0, b.d);
    return b;
}
