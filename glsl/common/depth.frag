#version 330 core
// Slide 2.3.1: depths are linear distances to the light, normalised to [0, 1].
in float v_view_z;
uniform float u_light_near;
uniform float u_light_far;
out float out_depth;

void main() {
    out_depth = (v_view_z - u_light_near) / (u_light_far - u_light_near);
#ifdef WRITE_DEPTH
    // Into a depth attachment (passes/hard_batch.py's atlas, read by hardware comparison): the
    // same linear depth, which the depth test then orders as well.
    gl_FragDepth = out_depth;
#endif
}
