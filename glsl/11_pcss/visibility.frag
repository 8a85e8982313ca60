#version 330 core
// Step 11, percentage-closer soft shadows (Fernando 2005), the method step 4 replaces: the same
// three stages, each a loop over shadow-map texels where step 4 reads summed-area tables:
//   1. the search region (common/area_light.glsl, as step 4), n_s x n_s samples of it: the
//      average depth of those in front of the receiver, z_avg;
//   2. a virtual plane at z_avg: by similar triangles the penumbra's width;
//   3. PCF with the exact test, n_f x n_f samples over a box of that size.
#include "common/light_pass.glsl"

uniform int u_search_samples;  // n_s
uniform int u_pcf_samples;  // n_f
uniform int u_sampling;  // SAMPLING_GRID or SAMPLING_JITTERED

#include "common/area_light.glsl"

// Interleaved gradient noise (Jimenez 2014): a number in [0, 1) per pixel and index, so that
// neighbouring pixels jitter differently and the eye averages the noise.
float jitter(int index) {
    vec2 p = gl_FragCoord.xy + 5.588238 * float(index);
    return fract(52.9829189 * fract(dot(p, vec2(0.06711056, 0.00583715))));
}

// Sample (i, j) of n x n over the box of half size r texels (2r + 1 wide, fractional) centred
// on the point's continuous position, in texel coordinates: the cell's centre, or a point of the
// cell drawn per pixel.
vec2 sample_at(vec2 uv, vec2 r, int i, int j, int n) {
    vec2 cell = vec2(i, j) + ((u_sampling == SAMPLING_JITTERED)
                              ? vec2(jitter(2 * (j * n + i)), jitter(2 * (j * n + i) + 1)) : vec2(0.5));
    return uv * vec2(textureSize(u_shadow_map, 0)) + (cell / float(n) - 0.5) * (2.0 * r + 1.0);
}

// The depth at a texel position, or -1 where no caster was drawn: outside the map (the frustum
// keeps none there) and where the map holds its cleared 1. Such a sample is lit and no blocker,
// whatever the receiver's plane does there (a plane extends beyond its mesh, and seen at a
// grazing angle lies far beyond the far plane).
float depth_at(vec2 texel) {
    ivec2 p = ivec2(floor(texel)), size = textureSize(u_shadow_map, 0);
    if (any(lessThan(p, ivec2(0))) || any(greaterThanEqual(p, size))) return -1.0;
    float z = texelFetch(u_shadow_map, p, 0).r;
    return (z >= 1.0) ? -1.0 : z;
}

// The receiver's depth at another texel: that of its tangent plane where the light's ray through
// the texel's centre meets it (common/receiver_plane.glsl). A search region spans tens of
// texels, and over it a receiver tilted to the light is tens of texels' slope nearer on one
// side: against the point's own depth, its own texels there would count as blockers, and the
// exact test, unlike CSM's smooth step, has no width that hides them.
#include "common/receiver_plane.glsl"

float g_own_depth, g_bias;

void set_receiver(Surface s, ShadowCoord c) {
    set_receiver_plane(s);
    g_own_depth = light_depth(s.position);
    g_bias = g_own_depth - c.d;  // the constant and one texel's slope-scaled bias
}

float receiver_at(vec2 texel) {
    vec2 z = plane_depth(floor(texel) + 0.5, textureSize(u_shadow_map, 0));
    // Where the plane has no depth along that ray, the point's own is the best guess.
    return ((z.y > 0.0) ? z.x : g_own_depth) - g_bias;
}

// 1. The blocker search: the share of samples in front of the receiver's plane, and their mean
// depth times that share, (L, L z_avg).
vec2 blockers(vec2 uv, vec2 r) {
    int n = u_search_samples;
    float count = 0.0, sum = 0.0;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            vec2 p = sample_at(uv, r, i, j, n);
            float z = depth_at(p);
            if (z >= 0.0 && z < receiver_at(p)) {
                count += 1.0;
                sum += z;
            }
        }
    return vec2(count, sum) / float(n * n);
}

// 3. PCF over the box: the share of samples the binary test of slide 2.3.1 finds lit.
float filtered_test(vec2 uv, vec2 r) {
    int n = u_pcf_samples;
    float lit = 0.0;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            vec2 p = sample_at(uv, r, i, j, n);
            float z = depth_at(p);
            lit += (z < 0.0) ? 1.0 : shadow_test(receiver_at(p), z);
        }
    return lit / float(n * n);
}

float visibility(Surface s) {
    ShadowCoord c = shadow_coord(s, 0.0);
    if (!c.inside) return 1.0;
    // A light of size 0 is a point light: step 1's single lookup.
    if (max(u_light_half_size.x, u_light_half_size.y) <= 0.0)
        return shadow_test(c.d, texelFetch(u_shadow_map, shadow_texel(c.uv), 0).r);
    set_receiver(s, c);
    ivec2 size = textureSize(u_shadow_map, 0);
    vec2 search = search_region(s, size);
    vec2 b = blockers(c.uv, search);
    if (b.x == 0.0) {  // no blocker among the samples: lit
        g_debug = vec4(0.0, 0.0, search.x, 0.0);
        return 1.0;
    }
    // A blocker lies in front of its receiver: z_avg in [0, d].
    float z_avg = clamp(b.y / b.x, 0.0, c.d);
    // 2. The penumbra's half size in texels; samples beyond the map read as lit.
    vec2 penumbra = penumbra_region(s, z_avg, size);
    float v = filtered_test(c.uv, penumbra);
    g_debug = vec4(z_avg, b.x, search.x, penumbra.x);
    return v;
}

#include "common/light_accumulate.glsl"
