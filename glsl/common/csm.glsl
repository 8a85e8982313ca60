// Convolution shadow maps (slide 2.3.2; Annen et al. 2007): the shadow test as a truncated
// Fourier series, separated into a function of d times a function of z.
//
//   f(d, z) ~= 1/2 - 2 sum_{k=1..M} (1/c_k) sin(c_k (d - z)),   c_k = pi (2k - 1)
//          =  1/2 + sum_k a_k(d) B_k(z),
//   B = (cos c_k z, sin c_k z),  a = (-(2/c_k) sin c_k d, (2/c_k) cos c_k d)
//
// Why c_k = pi (2k - 1) and not 2 pi (2k - 1) (the slides write both): d - z ranges over
// [-1, 1] for depths in [0, 1]. pi (2k - 1) makes a square wave of period 2 that is 1 on
// (-1, 0) and 0 on (0, 1): the whole range. 2 pi (2k - 1) has period 1 and is 1 again on
// (1/2, 1): a receiver far behind its blocker would be lit (tests/test_step3_csm.py).
//
// Layer l of a basis texture array holds harmonics k = 2l + 1 and 2l + 2:
//   (cos c_k z, sin c_k z, cos c_{k+1} z, sin c_{k+1} z).

const float CSM_PI = 3.14159265358979;

// The square wave jumps back at d - z = +-1; depths are squeezed into [0.1, 0.9] so that
// d - z never comes closer than 0.2 to that wrap (a receiver at the far plane behind a
// blocker at the near plane stays dark). A texel with no caster holds 1 (the cleared map) and
// goes to 1.0, beyond every receiver: an empty map lights every receiver, d - z in
// [-0.9, -0.1]. The price: the step is 1 / 0.8 wider in depth.
const float CSM_RANGE = 0.8;
// The squeeze also leaves room below 0: a receiver at the near plane (the nearest caster's lit
// face, since the light's frustum starts there) can still be moved towards the light by its
// offset, down to -0.1 (0.02 once squeezed), instead of being clamped onto its own depth.
const float CSM_RECEIVER_MIN = -0.1;

float csm_receiver_depth(float d) {
    return 0.5 * (1.0 - CSM_RANGE) + CSM_RANGE * d;
}

float csm_caster_depth(float z) {
    return (z >= 1.0) ? 1.0 : 0.5 * (1.0 - CSM_RANGE) + CSM_RANGE * z;
}

float csm_ck(int k) {
    return CSM_PI * float(2 * k - 1);
}

vec4 csm_basis(float z, int layer) {
    float z1 = csm_caster_depth(z);
    float c1 = csm_ck(2 * layer + 1), c2 = csm_ck(2 * layer + 2);
    return vec4(cos(c1 * z1), sin(c1 * z1), cos(c2 * z1), sin(c2 * z1));
}

// One harmonic's term a_k(d) . D_k from its coefficients a = sigma_k (2/c_k) (cos c_k d1,
// sin c_k d1) (d1 the squeezed receiver depth, csm_next below); D_k = (cos c_k z, sin c_k z)
// filtered: a_{2k-1} cos(c z) + a_{2k} sin(c z) = (2/c)(cos(c d) sin(c z) - sin(c d) cos(c z)).
float csm_term(vec2 a, vec2 Dk) {
    return a.x * Dk.y - a.y * Dk.x;
}

// 1/2 + sum, then the scale-and-clamp of the reconstruction: sharpen about 1/2 by `scale`
// and clamp to [0, 1]. Ringing below 0 and above 1 disappears, the transition narrows by
// 1/scale, ringing inside (0, 1) grows by `scale`.
float csm_finish(float sum, float scale) {
    return clamp(scale * sum + 0.5, 0.0, 1.0);
}

// The same, with the reconstruction divided by the empty kernel's value first: what the series
// gives for a kernel with no caster in it (every texel at the empty map's 1.0, where sin(c_k) = 0
// and cos(c_k) = -1), 1/2 + sum sigma_k (2/c_k) sin(c_k d), that is 1/2 plus the sum of the
// coefficients' a.y. Not exactly 1: the truncated, damped series ripples about 1 on the lit side.
// Dividing by it makes an unoccluded receiver exactly lit (the `normalise` knob; this project's
// addition).
float csm_finish_normalised(float sum, float empty, float scale) {
    return clamp(scale * ((0.5 + sum) / max(empty, 0.5) - 0.5) + 0.5, 0.0, 1.0);
}

int csm_layers(int M) {
    return (M + 1) / 2;
}

// The coefficients a_k(d) = sigma_k (2/c_k) (cos c_k d1, sin c_k d1) of k = 1, 2, ... in turn,
// d the receiver's depth (the caller has subtracted its offset). Damping against Gibbs ringing:
// sigma_k = exp(-alpha (k / M)^2) (Annen et al. 2007, sec. 4). Walked by rotation rather than a
// sine, a cosine and an exponential each: c_k d1 = (2k - 1) pi d1, so each angle is the one
// before it turned by 2 pi d1; and sigma_{k+1} / sigma_k = exp(-alpha (2k + 1) / M^2), each ratio
// the one before times exp(-2 alpha / M^2). One sine/cosine pair and one exponential a pixel,
// whatever M.
struct CsmSeries {
    vec2 h;  // (cos c_k d1, sin c_k d1) of the next k
    vec2 turn;  // (cos 2 pi d1, sin 2 pi d1)
    float sigma;  // sigma_k
    float ratio;  // sigma_{k+1} / sigma_k
    float q;  // exp(-2 alpha / M^2)
    float k;
};

CsmSeries csm_series(float d, int M, float alpha) {
    float d1 = csm_receiver_depth(d), e = exp(-alpha / float(M * M));
    CsmSeries s;
    s.h = vec2(cos(CSM_PI * d1), sin(CSM_PI * d1));
    s.turn = vec2(cos(2.0 * CSM_PI * d1), sin(2.0 * CSM_PI * d1));
    s.sigma = e;
    s.q = e * e;
    s.ratio = e * s.q;
    s.k = 1.0;
    return s;
}

// a_k of the series' next k, then on to k + 1.
vec2 csm_next(inout CsmSeries s) {
    vec2 a = s.sigma * (2.0 / (CSM_PI * (2.0 * s.k - 1.0))) * s.h;
    s.h = vec2(s.h.x * s.turn.x - s.h.y * s.turn.y, s.h.y * s.turn.x + s.h.x * s.turn.y);
    s.sigma *= s.ratio;
    s.ratio *= s.q;
    s.k += 1.0;
    return a;
}
