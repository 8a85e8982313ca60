#version 330 core
// Step 2, percentage-closer filtering (slide 2.3.1): filter the *results* of the test over the
// k x k texels q around p with a normalised kernel w, [w * f(d, z(q))](p). The depths cannot be
// filtered first: f is not linear in z. The cost is k^2 lookups per pixel.
#include "common/light_pass.glsl"

uniform int u_kernel;  // k, odd
uniform int u_kernel_shape;  // KERNEL_SHAPE_BOX or KERNEL_SHAPE_GAUSSIAN

float kernel_weight(int dx, int dy) {
    if (u_kernel_shape == KERNEL_SHAPE_BOX) return 1.0;
    float sigma = max(float(u_kernel) / 4.0, 0.5);  // the kernel spans +-2 sigma
    return exp(-float(dx * dx + dy * dy) / (2.0 * sigma * sigma));
}

float visibility(Surface s) {
    ShadowCoord c = shadow_coord(s, float(u_kernel / 2));
    if (!c.inside) return 1.0;
    ivec2 p = shadow_texel(c.uv);
    ivec2 last = textureSize(u_shadow_map, 0) - 1;
    int r = u_kernel / 2;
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
