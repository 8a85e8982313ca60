#version 330 core
// The frame: the lights' radiance plus an unshadowed ambient term on surfaces, the background
// (a colour, or the environment map seen through the camera) elsewhere; alpha carries V, the
// step's visibility, for the EXR and the checks. A second target holds what is shown: the same
// radiance after exposure and tone mapping (still linear light; sRGB comes last).
in vec2 v_uv;
uniform sampler2D u_radiance;
uniform sampler2D u_visibility;
uniform sampler2D u_gbuffer_position;
uniform sampler2D u_gbuffer_albedo;
uniform sampler2D u_shadow_map;
uniform samplerCube u_env;
uniform samplerCube u_env_borders;
uniform int u_has_env;  // 1: the background is the environment map
uniform int u_show_split;  // 1: outline the split's rectangles on the background
uniform mat4 u_inv_view_proj;
uniform vec3 u_camera_position;
uniform vec3 u_background;
uniform float u_ambient;
// The enum knobs `debug_view` and `tonemap` as every step's program gets them: the index of the
// choice and each choice's #define (knobs.py). A step without the knob shows no debug view and
// no tone map: u_ 0, and its other choices' names match nothing.
uniform int u_debug_view;  // none, the shadow map inset, V
uniform float u_exposure;  // stops
uniform int u_tonemap;  // none (clamp), Reinhard, ACES (Narkowicz's fit)
#ifndef DEBUG_VIEW_NONE
#define DEBUG_VIEW_SHADOW_MAP -1
#define DEBUG_VIEW_VISIBILITY -1
#endif
#ifndef TONEMAP_NONE
#define TONEMAP_REINHARD -1
#define TONEMAP_ACES -1
#endif
layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_display;

vec3 view_direction() {
    vec4 far = u_inv_view_proj * vec4(v_uv * 2.0 - 1.0, 1.0, 1.0);
    return normalize(far.xyz / far.w - u_camera_position);
}

vec3 tonemap(vec3 x) {
    if (u_tonemap == TONEMAP_REINHARD) return x / (1.0 + x);
    if (u_tonemap == TONEMAP_ACES) return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
    return x;
}

void main() {
    vec4 pos = texture(u_gbuffer_position, v_uv);
    vec4 acc = texture(u_visibility, v_uv);
    // V: irradiance-weighted over the lights; where every light is behind the surface
    // (no irradiance), the plain average; 1 where no light casts a shadow.
    float v = (acc.y > 1e-8) ? acc.x / acc.y : ((acc.w > 0.0) ? acc.z / acc.w : 1.0);
    v = (pos.w < 0.5) ? 1.0 : clamp(v, 0.0, 1.0);
    vec3 albedo = texture(u_gbuffer_albedo, v_uv).rgb;
    vec3 background = u_background;
    bool border = false;
    if (u_has_env == 1 && pos.w < 0.5) {
        vec3 dir = view_direction();
        background = texture(u_env, dir).rgb;
        border = u_show_split == 1 && texture(u_env_borders, dir).r > 0.5;
    }
    vec3 rgb = (pos.w < 0.5) ? background : texture(u_radiance, v_uv).rgb + u_ambient * albedo;
    if (u_debug_view == DEBUG_VIEW_VISIBILITY && pos.w > 0.5) rgb = vec3(v);
    if (u_debug_view == DEBUG_VIEW_SHADOW_MAP) {
        // The light's depth map, in the lower-left third of the frame (1 = far, white).
        vec2 frame = vec2(textureSize(u_radiance, 0));
        float side = min(frame.x, frame.y) / 3.0;
        vec2 q = v_uv * frame / side;
        if (q.x < 1.0 && q.y < 1.0) rgb = vec3(texture(u_shadow_map, q).r);
    }
    out_color = vec4(rgb, v);
    vec3 shown = tonemap(rgb * exp2(u_exposure));
    if (border) shown = mix(shown, vec3(0.1, 1.0, 0.3), 0.6);
    out_display = vec4(shown, 1.0);
}
