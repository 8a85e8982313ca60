#version 430
// SAT build, second half: running sums down each column, in place (the buffer of sat_rows.comp).
layout(local_size_x = 64) in;
layout(std430, binding = 0) buffer Table { uvec4 table[]; };  // layer, row, column
uniform ivec3 u_size;  // width, height, layers

void main() {
    int col = int(gl_GlobalInvocationID.x), layer = int(gl_GlobalInvocationID.y);
    if (col >= u_size.x) return;
    int at = layer * u_size.x * u_size.y + col;
    uvec4 sum = uvec4(0u);
    for (int y = 0; y < u_size.y; ++y, at += u_size.x) {
        sum += table[at];
        table[at] = sum;
    }
}
