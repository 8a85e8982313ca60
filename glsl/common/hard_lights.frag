#version 330 core
// Many hard distant lights in one screen pass (passes/hard_batch.py): for each light the same
// test and shading as one light pass of the exact test would add (light_pass.glsl's shadow_coord
// and step 1's binary test, light_accumulate.glsl's sums), summed here instead of by blending,
// the maps read from one depth atlas through the hardware's depth comparison (sampler2DShadow):
// one draw, one read of the G-buffer, for any number of lights.
#include "common/light_pass.glsl"

#ifndef MAX_BATCH
#define MAX_BATCH 256
#endif
const int ROWS = 12;  // vec4s a light: view (4), proj (4), range, axis, radiance, tile
layout(std140) uniform HardLights {
    vec4 u_lights[MAX_BATCH * ROWS];
};
uniform int u_count;
uniform sampler2DShadow u_atlas;  // compare mode LEQUAL, nearest: (d <= z) ? 1 : 0

layout(location = 0) out vec4 out_radiance;
layout(location = 1) out vec4 out_visibility;  // (sum w V, sum w, sum e V, sum e)
layout(location = 2) out vec4 out_debug;

float cosine_of(float cos_theta, float angle) {  // light_accumulate.glsl's light_cosine
    float sin_half = sin(0.5 * angle);
    return (angle > 0.0) ? cap_irradiance(cos_theta, sin_half * sin_half) : max(cos_theta, 0.0);
}

// Step 1's test of light i at the surface point: light_pass.glsl's shadow_coord written out
// with this light's numbers, then the one texel the point falls in, compared by the sampler.
float hard_visibility(int i, vec3 p, vec3 normal, float cos_theta) {
    int b = i * ROWS;
    mat4 view = mat4(u_lights[b], u_lights[b + 1], u_lights[b + 2], u_lights[b + 3]);
    mat4 proj = mat4(u_lights[b + 4], u_lights[b + 5], u_lights[b + 6], u_lights[b + 7]);
    vec4 range = u_lights[b + 8];  // near, far, half width of the window, map size
    vec3 axis = u_lights[b + 9].xyz;
    vec4 tile = u_lights[b + 11];  // the map's first texel in the atlas, ortho
    vec4 clip = proj * (view * vec4(p, 1.0));
    vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
    if (!(all(greaterThanEqual(uv, vec2(0.0))) && all(lessThanEqual(uv, vec2(1.0))))) return 1.0;
    float z = -(view * vec4(p, 1.0)).z;
    float half_width = range.z * ((tile.z > 0.5) ? 1.0 : z / range.x);
    float texel = 2.0 * half_width / range.w;
    float cos_ray = clamp(abs(cos_theta), 0.05, 1.0);
    float cos_axis = clamp(abs(dot(normal, axis)), 0.0, 1.0);
    float gradient = sqrt(1.0 - cos_axis * cos_axis) / cos_ray;
    float slope = u_slope_bias * gradient * texel / (range.y - range.x);  // reach 0
    float d = (z - range.x) / (range.y - range.x) - (u_depth_bias + slope);
    ivec2 size = ivec2(range.w);
    vec2 at = vec2(clamp(ivec2(floor(uv * vec2(size))), ivec2(0), size - 1)) + tile.xy + 0.5;
    return texture(u_atlas, vec3(at / vec2(textureSize(u_atlas, 0)), d));
}

void main() {
    vec4 pos = texture(u_gbuffer_position, v_uv);
    if (pos.w < 0.5) discard;  // background
    vec3 n = normalize(texture(u_gbuffer_normal, v_uv).xyz);
    vec3 albedo = texture(u_gbuffer_albedo, v_uv).rgb;
    vec3 radiance = vec3(0.0);
    vec4 sums = vec4(0.0);
    for (int i = 0; i < u_count; ++i) {
        vec3 to_light = -u_lights[i * ROWS + 9].xyz;
        float cos_theta = dot(n, to_light);
        float cosine = cosine_of(cos_theta, u_lights[i * ROWS + 9].w);
        vec4 light = u_lights[i * ROWS + 10];  // radiance, luminance weight
        sums.w += light.w;
        if (cosine == 0.0) continue;  // adds nothing but to the fallback (below)
        float v = clamp(hard_visibility(i, pos.xyz, n, cos_theta), 0.0, 1.0);
        vec3 e = light.rgb * cosine;
        float w = dot(e, vec3(0.2126, 0.7152, 0.0722));
        radiance += albedo * e * v;
        sums += vec4(w * v, w, light.w * v, 0.0);
    }
    // Where none of these lights reaches the point, compose may show the plain average of V over
    // the lights (sum e V / sum e): then the lights behind the surface are tested too.
    if (sums.y <= 1e-8) {
        sums.z = 0.0;
        for (int i = 0; i < u_count; ++i) {
            float cos_theta = dot(n, -u_lights[i * ROWS + 9].xyz);
            sums.z += u_lights[i * ROWS + 10].w * clamp(hard_visibility(i, pos.xyz, n, cos_theta), 0.0, 1.0);
        }
    }
    out_radiance = vec4(radiance, 0.0);
    out_visibility = sums;
    out_debug = vec4(0.0);
}
