// Summed-area tables (Crow 1984) of the basis images, for a box of any size per pixel.
//
// Precision: a float32 table of a 2048^2 map holds sums up to ~4e6 with 24-bit mantissas, so
// a one-texel box (the difference of two such sums) comes out 0.04 to 0.24 off. Here values
// in [-1, 1] are stored as fixed point, q = round((v + 1) / 2 * S), in a uint table whose
// additions wrap modulo 2^32. A box sum is exact modulo 2^32, and exact outright when the
// true sum fits: S * texels < 2^32, so S = floor((2^32 - 1) / (w h)) (1023 at 2048^2, 4095
// at 1024^2), and at most 2^22 so that the float32 arithmetic below is exact. The cost: each
// value is rounded to 1/S of its range, 2/S absolute (2e-3 at 2048^2), and a box average is
// at most that far off, usually far less.
//
// A step whose values lie elsewhere declares their range in its [basis] table (range = [lo, hi],
// the engine's u_sat_range): the fixed point then covers [lo, hi], q = round((v - lo) / (hi - lo)
// * S), and a value's rounding error is (hi - lo) / (2 S). The functions without `_range` are
// those of [-1, 1], the default.

// The quantisation step (shared by both builds).
uvec4 sat_quantise_range(vec4 v, float scale, vec2 range) {
    return uvec4(floor((clamp(v, range.x, range.y) - range.x) / (range.y - range.x) * scale + 0.5));
}

uvec4 sat_quantise(vec4 v, float scale) {
    return sat_quantise_range(v, scale, vec2(-1.0, 1.0));
}

// The mean of the values in the box [lo, hi] (inclusive texel corners), clamped to the map.
vec4 sat_box_mean_range(usampler2DArray sat, int layer, ivec2 lo, ivec2 hi, float scale, vec2 range) {
    ivec2 last = textureSize(sat, 0).xy - 1;
    lo = clamp(lo, ivec2(0), last);
    hi = clamp(hi, ivec2(0), last);
    uvec4 a = texelFetch(sat, ivec3(hi, layer), 0);
    uvec4 b = (lo.x > 0) ? texelFetch(sat, ivec3(lo.x - 1, hi.y, layer), 0) : uvec4(0u);
    uvec4 c = (lo.y > 0) ? texelFetch(sat, ivec3(hi.x, lo.y - 1, layer), 0) : uvec4(0u);
    uvec4 d = (lo.x > 0 && lo.y > 0) ? texelFetch(sat, ivec3(lo - 1, layer), 0) : uvec4(0u);
    uvec4 sum = a - b - c + d;  // wraps modulo 2^32, exact since the box's true sum fits
    vec2 extent = vec2(hi - lo + 1);
    return (range.y - range.x) * vec4(sum) / (scale * extent.x * extent.y) + range.x;
}

vec4 sat_box_mean(usampler2DArray sat, int layer, ivec2 lo, ivec2 hi, float scale) {
    return sat_box_mean_range(sat, layer, lo, hi, scale, vec2(-1.0, 1.0));
}

// The mean over a box with fractional edges, [lo, hi] in continuous texel coordinates (texel i
// spans [i, i + 1]), clamped to the map. The table's continuous prefix sum is bilinear inside
// each cell, so the box integral is a weighted sum of 16 whole-texel boxes over the 4 x 4
// table entries around the corners; each of those boxes is exact in uint arithmetic before
// it is weighted. A box that moves or grows by a fraction of a texel changes its mean
// smoothly: no staircase where a per-pixel filter size changes across the screen.
// The addresses and weights are the box's, not the layer's: computed once (sat_box) and shared
// by every layer read over the same box (sat_box_mean_at).
struct SatBox {
    ivec4 x;  // the entries' columns (of lo, lo + 1, hi, hi + 1; sat_entries), -1: not read
    ivec4 y;  // and rows
    vec4 wx;  // the bilinear weights of those columns
    vec4 wy;  // and rows
    float norm;  // 1 / (scale * area): the mean in units of the fixed point's whole range
};

// The entries' columns (or rows) of a box's four edges, less one (entry i sums the texels
// before i): -1 where that prefix is 0, or where the weight is 0 (an edge on a texel
// boundary): those are not read.
ivec4 sat_entries(ivec4 i, vec4 w, int size) {
    ivec4 e = min(i, ivec4(size)) - 1;
    return ivec4((w.x == 0.0) ? -1 : e.x, (w.y == 0.0) ? -1 : e.y,
                 (w.z == 0.0) ? -1 : e.z, (w.w == 0.0) ? -1 : e.w);
}

SatBox sat_box(usampler2DArray sat, vec2 lo, vec2 hi, float scale) {
    ivec2 size = textureSize(sat, 0).xy;
    lo = clamp(lo, vec2(0.0), vec2(size) - 1e-3);
    hi = clamp(hi, lo + 1e-3, vec2(size));
    ivec2 l0 = ivec2(floor(lo)), h0 = ivec2(floor(hi));
    vec2 fl = lo - vec2(l0), fh = hi - vec2(h0);
    SatBox b;
    b.wx = vec4(1.0 - fl.x, fl.x, 1.0 - fh.x, fh.x);
    b.wy = vec4(1.0 - fl.y, fl.y, 1.0 - fh.y, fh.y);
    b.x = sat_entries(ivec4(l0.x, l0.x + 1, h0.x, h0.x + 1), b.wx, size.x);
    b.y = sat_entries(ivec4(l0.y, l0.y + 1, h0.y, h0.y + 1), b.wy, size.y);
    vec2 extent = hi - lo;
    b.norm = 1.0 / (scale * extent.x * extent.y);
    return b;
}

uvec4 sat_entry(usampler2DArray sat, int layer, int x, int y) {
    return (x >= 0 && y >= 0) ? texelFetch(sat, ivec3(x, y, layer), 0) : uvec4(0u);
}

// One row pair's four whole-texel boxes, weighted: R = S[row hy] - S[row ly] is a rectangle's
// sum too (it fits), and a box is R[hx] - R[lx], exact in uint arithmetic before it is
// weighted; the weights are separable, w = wx[hx] wx[lx] (times the rows' wy[hy] wy[ly]).
vec4 sat_row_pair(uvec4 h0, uvec4 h1, uvec4 h2, uvec4 h3, uvec4 l0, uvec4 l1, uvec4 l2, uvec4 l3,
                  vec4 wx) {
    uvec4 r0 = h0 - l0, r1 = h1 - l1, r2 = h2 - l2, r3 = h3 - l3;
    return wx[2] * wx[0] * vec4(r2 - r0) + wx[2] * wx[1] * vec4(r2 - r1)
         + wx[3] * wx[0] * vec4(r3 - r0) + wx[3] * wx[1] * vec4(r3 - r1);
}

// The 16 entries read once each, then the box row pair by row pair. Written out, with no
// array: on a CPU rasteriser (llvmpipe) a shader's arrays live in memory, and indexing them
// cost more than the fetches themselves (step 4's visibility pass took 2.7x as long).
vec4 sat_box_mean_at_range(usampler2DArray sat, int layer, SatBox b, vec2 range) {
    uvec4 a0 = sat_entry(sat, layer, b.x[0], b.y[0]), a1 = sat_entry(sat, layer, b.x[1], b.y[0]);
    uvec4 a2 = sat_entry(sat, layer, b.x[2], b.y[0]), a3 = sat_entry(sat, layer, b.x[3], b.y[0]);
    uvec4 b0 = sat_entry(sat, layer, b.x[0], b.y[1]), b1 = sat_entry(sat, layer, b.x[1], b.y[1]);
    uvec4 b2 = sat_entry(sat, layer, b.x[2], b.y[1]), b3 = sat_entry(sat, layer, b.x[3], b.y[1]);
    uvec4 c0 = sat_entry(sat, layer, b.x[0], b.y[2]), c1 = sat_entry(sat, layer, b.x[1], b.y[2]);
    uvec4 c2 = sat_entry(sat, layer, b.x[2], b.y[2]), c3 = sat_entry(sat, layer, b.x[3], b.y[2]);
    uvec4 d0 = sat_entry(sat, layer, b.x[0], b.y[3]), d1 = sat_entry(sat, layer, b.x[1], b.y[3]);
    uvec4 d2 = sat_entry(sat, layer, b.x[2], b.y[3]), d3 = sat_entry(sat, layer, b.x[3], b.y[3]);
    vec4 total = b.wy[2] * b.wy[0] * sat_row_pair(c0, c1, c2, c3, a0, a1, a2, a3, b.wx)
               + b.wy[2] * b.wy[1] * sat_row_pair(c0, c1, c2, c3, b0, b1, b2, b3, b.wx)
               + b.wy[3] * b.wy[0] * sat_row_pair(d0, d1, d2, d3, a0, a1, a2, a3, b.wx)
               + b.wy[3] * b.wy[1] * sat_row_pair(d0, d1, d2, d3, b0, b1, b2, b3, b.wx);
    return (range.y - range.x) * b.norm * total + range.x;
}

vec4 sat_box_mean_at(usampler2DArray sat, int layer, SatBox b) {
    return sat_box_mean_at_range(sat, layer, b, vec2(-1.0, 1.0));
}

vec4 sat_box_mean_smooth_range(usampler2DArray sat, int layer, vec2 lo, vec2 hi, float scale, vec2 range) {
    return sat_box_mean_at_range(sat, layer, sat_box(sat, lo, hi, scale), range);
}

