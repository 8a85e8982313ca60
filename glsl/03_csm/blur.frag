#version 330 core
// Step 3, pass 3 (blur): one direction of a separable box or Gaussian filter of k texels over
// every layer of the basis. Two of these (x, then y) make the k x k kernel of PCF.
in vec2 v_uv;
flat in int v_layer;
uniform sampler2DArray u_source;
uniform ivec2 u_direction;
uniform int u_kernel;
uniform int u_kernel_shape;  // KERNEL_SHAPE_BOX or KERNEL_SHAPE_GAUSSIAN (sigma = k / 4, as PCF)
out vec4 out_value;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 last = textureSize(u_source, 0).xy - 1;
    int r = u_kernel / 2;
    float sigma = max(float(u_kernel) / 4.0, 0.5);
    vec4 sum = vec4(0.0);
    float total = 0.0;
    for (int i = -r; i <= r; ++i) {
        float w = (u_kernel_shape == KERNEL_SHAPE_BOX) ? 1.0 : exp(-float(i * i) / (2.0 * sigma * sigma));
        ivec2 q = clamp(p + i * u_direction, ivec2(0), last);  // clamp to edge, as PCF
        sum += w * texelFetch(u_source, ivec3(q, v_layer), 0);
        total += w;
    }
    out_value = sum / total;
}
