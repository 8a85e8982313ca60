// What a shadow map cannot resolve, the camera's view of the scene can: a blocker a few of the
// map's texels from its receiver (a crevice, a contact line under a mesh) falls inside one texel
// and the map's biases pass over it. A short ray march towards the light through the G-buffer
// (the "contact shadows" of production engines) sees it at the screen's resolution: a step of
// the march is occluded where the surface seen through it lies in front of it (nearer the
// camera), above the receiver's tangent plane (a surface never occludes itself) and within
// the march's reach behind it (a blocker, not a wall far in front). After common/light_pass.glsl.
uniform int u_screen_contact;  // steps of the march; 0: off
uniform mat4 u_view_proj;
uniform vec3 u_camera_position;

// How far behind the surface seen through a step the step may lie and still be inside its
// blocker: the G-buffer holds the nearest surface alone, and a step passing behind a thick
// caster (a head seen in front of a neck) is not inside it. Half the reach: at a quarter or
// less the teapot's contact line under `stage` leaks again (17 to 29 % of its umbra at 96 x 72
// and 192 x 144); a step found twice in a row (fewer false blockers at silhouettes) lets a
// sky's contacts leak 11 %. The surface's distance is its pixel's centre's, not where its
// tangent plane meets the step's own camera ray: a surface seen obliquely (a teapot's body
// curving under to the ground) is where the contact lies, and allowing for its slope across a
// pixel lost those (the teapot's contact line under `stage` at 384 x 288: 13.5 % against 8 %).
const float THICKNESS = 0.5;

// The march's length in the light's texels: the blockers the map's texel and its biases pass
// over stand within a texel or two of their receiver. At 2 the contact lines under `stage` and
// `sky` leaked again (Spot under `sky` 29 %, the teapot under `stage` 13 %, 192 x 144); at 8 (in
// 16 steps) false blockers crept in (the teapot under `sky`: leak 11 %, shadow RMSE 0.039
// against 0.031).
const float REACH_TEXELS = 4.0;

// 0 where the march towards the light meets a blocker, else 1; `reach` gets its length (world),
// which only a blocker found makes matter (0 while the march is off).
float screen_contact_visibility(Surface s, out float reach) {
    reach = 0.0;
    if (u_screen_contact <= 0 || s.cos_theta <= 0.0) return 1.0;
    reach = REACH_TEXELS * texel_world(s.position);
    ivec2 size = textureSize(u_gbuffer_position, 0);
    float lift = 0.02 * reach;  // off the surface, as a ray cast from it is
    vec3 start = s.position + s.normal * lift;
    for (int i = 1; i <= u_screen_contact; ++i) {
        vec3 p = start + s.to_light * (reach * float(i) / float(u_screen_contact));
        vec4 clip = u_view_proj * vec4(p, 1.0);
        if (clip.w <= 0.0) break;
        vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) break;
        vec4 g = texelFetch(u_gbuffer_position, ivec2(uv * vec2(size)), 0);
        if (g.w < 0.5) continue;
        float behind = distance(p, u_camera_position) - distance(g.xyz, u_camera_position);
        if (behind > 0.0 && behind < THICKNESS * reach && dot(g.xyz - s.position, s.normal) > lift)
            return 0.0;
    }
    return 1.0;
}
