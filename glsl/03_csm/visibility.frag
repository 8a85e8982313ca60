#version 330 core
// Step 3, convolution shadow maps (slides 2.3.2-2.3.3): the test is a sum of a_k(d) B_k(z),
// so filtering it is filtering B_k, done once per frame before any pixel asks:
//   [w * f](p) ~= 1/2 + sum_k a_k(d) [w * B_k](p).
// Where PCF looped over k x k texels, a pixel here reads one filtered value per basis layer.
#include "common/light_pass.glsl"
#include "common/csm.glsl"
#include "common/sat.glsl"

uniform int u_M;
uniform float u_alpha;
uniform float u_offset;
uniform float u_scale;
uniform int u_normalise;
uniform int u_kernel;
uniform int u_filter;  // FILTER_BLUR, FILTER_SAT or FILTER_MIP (the knob's choices)
uniform sampler2DArray u_filtered;  // blur: the blurred basis; mip: the basis and its mip chain
uniform usampler2DArray u_sat;
uniform float u_sat_scale;

vec4 filtered_basis(int layer, vec2 uv, ivec2 p) {
    if (u_filter == FILTER_BLUR) return texelFetch(u_filtered, ivec3(p, layer), 0);
    if (u_filter == FILTER_SAT) {
        int r = u_kernel / 2;
        return sat_box_mean(u_sat, layer, p - r, p + r, u_sat_scale);
    }
    return textureLod(u_filtered, vec3(uv, float(layer)), log2(float(u_kernel)));
}

float visibility(Surface s) {
    ShadowCoord c = shadow_coord(s, float(u_kernel / 2));
    if (!c.inside) return 1.0;
    ivec2 p = shadow_texel(c.uv);
    // The receiver offset, in widths of the series' smooth step (1/M of the depth range), so
    // that d = z falls on the lit side of it whatever M is.
    // Clamped to [0, 1]: a strongly biased receiver (grazing light) could otherwise reach
    // d - z < -1, past the series' wrap, and turn dark.
    float d = clamp(c.d - u_offset / float(u_M), CSM_RECEIVER_MIN, 1.0);
    float sum = 0.0, empty = 0.5;
    CsmSeries series = csm_series(d, u_M, u_alpha);
    for (int layer = 0; layer < csm_layers(u_M); ++layer) {
        vec4 D = filtered_basis(layer, c.uv, p);
        for (int j = 0; j < 2; ++j) {
            if (2 * layer + 1 + j > u_M) break;
            vec2 a = csm_next(series);
            sum += csm_term(a, (j == 0) ? D.xy : D.zw);
            empty += a.y;
        }
    }
    return (u_normalise == 1) ? csm_finish_normalised(sum, empty, u_scale) : csm_finish(sum, u_scale);
}

#include "common/light_accumulate.glsl"
