#version 430
// SAT build on OpenGL 4.3+: one invocation per row (then per column, sat_cols.comp) with a
// sequential running sum. On a CPU rasteriser this is ~10x faster than a parallel scan, and
// on a GPU the rows are many enough to fill it. The table is built in a storage buffer, copied
// into the texture the visibility passes read afterwards: on llvmpipe a buffer's loads and
// stores cost half an image's (the format conversion and the per-texel bounds checks).
#include "common/sat.glsl"
layout(local_size_x = 64) in;
uniform sampler2DArray u_source;  // a sampler, so any channel count and storage format reads
layout(std430, binding = 0) writeonly buffer Table { uvec4 table[]; };  // layer, row, column
uniform float u_sat_scale;
uniform vec2 u_sat_range;  // the values' declared range: what the fixed point covers

void main() {
    ivec3 size = textureSize(u_source, 0);
    int row = int(gl_GlobalInvocationID.x), layer = int(gl_GlobalInvocationID.y);
    if (row >= size.y) return;
    int base = (layer * size.y + row) * size.x;
    uvec4 sum = uvec4(0u);
    for (int x = 0; x < size.x; ++x) {
        sum += sat_quantise_range(texelFetch(u_source, ivec3(x, row, layer), 0), u_sat_scale, u_sat_range);
        table[base + x] = sum;
    }
}
