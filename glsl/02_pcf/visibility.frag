#version 400 core
// Step 2, percentage-closer filtering (slide 2.3.1): filter the *results* of the test over the
// k x k texels q around p with a normalised kernel w, [w * f(d, z(q))](p). The depths cannot be
// filtered first: f is not linear in z. The cost is k^2 lookups per pixel.
#include "common/light_pass.glsl"

uniform int u_kernel;  // k, odd
uniform int u_kernel_shape;  // KERNEL_SHAPE_BOX or KERNEL_SHAPE_GAUSSIAN
uniform int u_gather;  // 1: the texels four at a time (textureGather)

float kernel_weight(int dx, int dy) {
    if (u_kernel_shape == KERNEL_SHAPE_BOX) return 1.0;
    float sigma = max(float(u_kernel) / 4.0, 0.5);  // the kernel spans +-2 sigma
    return exp(-float(dx * dx + dy * dy) / (2.0 * sigma * sigma));
}

// The same sum, reading the texels 2 x 2 at a time: textureGather at the corner the four share
// returns their depths (x: (0, 1), y: (1, 1), z: (1, 0), w: (0, 0) from the block's first
// texel), clamped at the map's edge as texelFetch's clamp is. An odd k leaves a last row and
// column outside the kernel: weight 0.
float gathered(ShadowCoord c, ivec2 p, int r) {
    vec2 texel = 1.0 / vec2(textureSize(u_shadow_map, 0));
    float lit = 0.0, total = 0.0;
    for (int dy = -r; dy <= r; dy += 2) {
        for (int dx = -r; dx <= r; dx += 2) {
            vec4 z = textureGather(u_shadow_map, (vec2(p + ivec2(dx, dy)) + 1.0) * texel);
            float right = (dx + 1 <= r) ? 1.0 : 0.0, up = (dy + 1 <= r) ? 1.0 : 0.0;
            vec4 w = vec4(kernel_weight(dx, dy + 1) * up, kernel_weight(dx + 1, dy + 1) * right * up,
                          kernel_weight(dx + 1, dy) * right, kernel_weight(dx, dy));
            vec4 f = vec4(shadow_test(c.d, z.x), shadow_test(c.d, z.y), shadow_test(c.d, z.z),
                          shadow_test(c.d, z.w));
            lit += dot(w, f);
            total += w.x + w.y + w.z + w.w;
        }
    }
    return lit / total;
}

float visibility(Surface s) {
    ShadowCoord c = shadow_coord(s, float(u_kernel / 2));
    if (!c.inside) return 1.0;
    ivec2 p = shadow_texel(c.uv);
    ivec2 last = textureSize(u_shadow_map, 0) - 1;
    int r = u_kernel / 2;
    if (u_gather == 1) return gathered(c, p, r);
    float lit = 0.0, total = 0.0;
    for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
            float z = texelFetch(u_shadow_map, clamp(p + ivec2(dx, dy), ivec2(0), last), 0).r;
            float w = kernel_weight(dx, dy);
            lit += w * shadow_test(c.d, z);
            total += w;
        }
    }
    return lit / total;  // w normalised: sum w = 1
}

#include "common/light_accumulate.glsl"
