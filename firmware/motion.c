#include "motion.h"
#include "fw_port.h"

uint32_t seg_length2(int32_t dphi, int32_t dbeta)
{
    int32_t l = fw_abs32(dphi + 2 * dbeta);
    int32_t r = fw_abs32(-dphi + 2 * dbeta);
    return (uint32_t)(l > r ? l : r);
}

#if defined(__GNUC__)
#define MOTION_NOINLINE __attribute__((noinline))
#else
#define MOTION_NOINLINE
#endif

/* The segment set-up's 64-bit arithmetic on 8-byte little-endian numbers
 * in a few small byte loops (on the AVR much smaller than C's 64-bit
 * operators and libgcc's 64-bit multiplication and division). */
#define U64_BYTES 8u

/* 16 x 16 -> 32 bits (inlined avr-gcc 5.4 multiplies 32 x 32: smaller here,
 * outside the tick) */
static uint32_t mul16(uint16_t a, uint16_t b) { return (uint32_t)a * b; }

static void u64_clear(uint8_t *n)
{
    uint8_t i;
    for (i = 0; i < U64_BYTES; i++)
        n[i] = 0;
}

/* n += a * b: byte by byte (16 products of 8 x 8 bits) */
static MOTION_NOINLINE void u64_mac(uint8_t *n, uint32_t a, uint32_t b)
{
    uint8_t i, j, k;
    for (i = 0; i < 4u; i++, a >>= 8) {
        uint32_t bb = b;
        for (j = i; j < (uint8_t)(i + 4u); j++, bb >>= 8) {
            uint16_t c = (uint16_t)((uint16_t)(uint8_t)a * (uint8_t)bb);
            for (k = j; c != 0u && k < U64_BYTES; k++) {
                c = (uint16_t)(c + n[k]);
                n[k] = (uint8_t)c;
                c >>= 8;
            }
        }
    }
}

/* the 64-bit number as (hi, lo) and back */
static uint32_t u64_word(const uint8_t *n)
{
    return (uint32_t)n[0] | ((uint32_t)n[1] << 8) | ((uint32_t)n[2] << 16) | ((uint32_t)n[3] << 24);
}

/* n = floor(n / d) for d > 0, returned saturated to 32 bits: shift and
 * subtract on 32-bit halves, the quotient shifted into n as the dividend
 * leaves it (leading zero bytes skipped) */
static uint32_t u64_div(uint8_t *n, uint32_t d)
{
    uint32_t hi = u64_word(n + 4), lo = u64_word(n), r = 0;
    uint8_t i = 64, c;
    while (i > 8u && hi < UINT32_C(0x1000000)) {
        hi = (hi << 8) | (lo >> 24);
        lo <<= 8;
        i = (uint8_t)(i - 8u);
    }
    while (i--) {
        /* (c r) = 2 r + the top bit of hi; (hi lo) shifted left */
        c = (int32_t)r < 0;
        r <<= 1;
        if ((int32_t)hi < 0)
            r |= 1u;
        hi <<= 1;
        if ((int32_t)lo < 0)
            hi |= 1u;
        lo <<= 1;
        if (c || r >= d) {
            r -= d;
            lo |= 1u;
        }
    }
    for (i = 0; i < 4u; i++) {
        n[i] = (uint8_t)lo;
        n[i + 4u] = (uint8_t)hi;
        lo >>= 8;
        hi >>= 8;
    }
    return u64_word(n + 4) ? UINT32_C(0xFFFFFFFF) : u64_word(n);
}

/* n = floor((n + c + a b) / d), saturated to 32 bits */
static MOTION_NOINLINE uint32_t u64_muldiv(uint8_t *n, uint32_t a, uint32_t b, uint32_t c, uint32_t d)
{
    u64_mac(n, c, 1u);
    u64_mac(n, a, b);
    return u64_div(n, d);
}

/* the same from n = 0 */
static uint32_t muldiv(uint8_t *n, uint32_t a, uint32_t b, uint32_t c, uint32_t d)
{
    u64_clear(n);
    return u64_muldiv(n, a, b, c, d);
}

/* the sign of t (t + e) - x (-1, 0, 1), for e 0 or 1 */
static MOTION_NOINLINE int8_t sq_cmp(const uint8_t *x, uint32_t t, uint8_t e)
{
    uint8_t sq[U64_BYTES], i = U64_BYTES;
    u64_clear(sq);
    u64_mac(sq, t, t + e);
    while (i--)
        if (sq[i] != x[i])
            return sq[i] < x[i] ? -1 : 1;
    return 0;
}

/* floor(sqrt(x)) rounded to nearest, bit by bit from the top */
static uint32_t u64_isqrt(const uint8_t *x)
{
    uint32_t r = 0, bit = UINT32_C(0x80000000), t;
    do {
        t = r | bit;
        if (sq_cmp(x, t, 0) <= 0)
            r = t;
        bit >>= 1;
    } while (bit != 0u);
    /* round to nearest: x - r^2 > r means sqrt(x) > r + 1/2, i.e.
     * r (r + 1) < x */
    if (r != UINT32_C(0xFFFFFFFF) && sq_cmp(x, r, 1) < 0)
        r++;
    return r;
}

uint32_t isqrt64(uint64_t x)
{
    uint8_t n[U64_BYTES], i;
    for (i = 0; i < U64_BYTES; i++, x >>= 8)
        n[i] = (uint8_t)x;
    return u64_isqrt(n);
}

uint32_t seg_recip(uint32_t t, uint16_t *lo)
{
    FW_OPAQUE(lo); /* smaller: relative to lo */
    uint8_t n[U64_BYTES];
    if (t == 0u) {
        *lo = 0;
        return 0;
    }
    muldiv(n, UINT32_C(0xFFFFFFFF), UINT32_C(0x10000), UINT32_C(0xFFFF), t); /* 2^48 - 1 */
    *lo = (uint16_t)u64_word(n);
    return (u64_word(n) >> 16) | (u64_word(n + 4) << 16);
}

/* The profile of docs/plan-format.md with v = 20 omega and a = 20 accel (in
 * 0.5e-4 rad), D = d: ramp v/a and T = D/v + v/a (trapezoid, D a >= v^2), or
 * ramp sqrt(D/a) and T = 2 sqrt(D/a) (triangle), each rounded to the
 * nearest us, and u_a = v^2 / (2 a D) rounded. Each rounding division
 * (n + floor(m/2)) / m is computed with the common factor of n and m
 * (400, 40 or 20: even) cancelled, which gives the same quotient. For the
 * cone's segments, d < 2^17. */
uint8_t seg_setup(struct seg *g, int32_t phi0, int32_t beta0, int32_t phi1, int32_t beta1,
                  uint16_t omega, uint16_t accel)
{
    g->phi0 = phi0;
    g->beta0 = beta0;
    g->dphi = phi1 - phi0;
    g->dbeta = beta1 - beta0;
    return seg_profile(g, omega, accel);
}

uint8_t seg_profile(struct seg *g, uint16_t omega, uint16_t accel)
{
    uint32_t d = seg_length2(g->dphi, g->dbeta);
    uint32_t p = mul16(omega, accel), ta, tt;
    uint8_t n[U64_BYTES];
    g->u_a = Q16_ONE / 2u;
    if (d == 0u || p == 0u) {
        g->t_a = g->t_c = g->t_total = 0;
        return 0;
    }
    if (d >= muldiv(n, mul16(20u, omega), omega, accel - 1u, accel)) {
        /* trapezoid (d accel >= 20 omega^2): ta = omega 1e6 / accel,
         * T = (50000 d accel + 1e6 omega^2) / (omega accel) */
        uint32_t ua, w = mul16(1000u, omega);
        ta = muldiv(n, omega, UINT32_C(1000000), accel / 2u, accel);
        u64_clear(n);
        u64_mac(n, w, w);
        tt = u64_muldiv(n, mul16(50000u, accel), d, p / 2u, p);
        /* u_a = (1310720 omega^2 + d accel) / (2 d accel): divided by
         * 2 accel, then by d */
        u64_clear(n);
        u64_mac(n, mul16(10240u, omega), mul16(128u, omega));
        ua = u64_muldiv(n, d, accel, 0, UINT32_C(2) * accel) / d;
        if (ua < Q16_ONE / 2u)
            g->u_a = ua;
    } else {
        /* triangle: ta = sqrt(5e10 d / accel) */
        muldiv(n, UINT32_C(15625) * d, UINT32_C(3200000), accel / 2u, accel);
        ta = u64_isqrt(n);
        tt = 2u * ta;
    }
    if (tt > SEG_MAX_US)
        return 1;
    if (tt < 2u * ta) /* the trapezoid's roundings */
        tt = 2u * ta;
    g->t_c = tt - 2u * ta;
    g->t_a = ta;
    g->t_total = tt;
    return 0;
}

uint32_t frac_q16(uint32_t num, uint32_t den)
{
    uint16_t q = 0; /* 16 quotient bits: num < den */
    uint8_t i;
    if (den == 0u || num >= den)
        return Q16_ONE;
    for (i = 0; i < 16u; i++) {
        num <<= 1;
        q = (uint16_t)(q << 1);
        if (num >= den) {
            num -= den;
            q |= 1u;
        }
    }
    return q;
}

/* u_a * rho^2 in Q16 for a ramp fraction rho (Q16). */
static uint32_t ramp_part(uint32_t u_a, uint32_t rho)
{
    uint32_t rho2;
    if (rho > 65535u)
        rho = 65535u;
    rho2 = (rho * rho) >> 16;
    return (u_a * rho2 + 32768u) >> 16;
}

uint32_t seg_fraction(const struct seg *g, uint32_t t)
{
    if (t >= g->t_total)
        return Q16_ONE;
    if (t < g->t_a)
        return ramp_part(g->u_a, frac_q16(t, g->t_a));
    if (t < g->t_a + g->t_c) {
        uint32_t f = frac_q16(t - g->t_a, g->t_c);
        return g->u_a + (((Q16_ONE - 2u * g->u_a) * f + 32768u) >> 16);
    }
    return Q16_ONE - ramp_part(g->u_a, frac_q16(g->t_total - t, g->t_a));
}

/* d * u / 65536 rounded, for |d| < 65536 and u <= 65536: m * u < 2^32. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int32_t scale_q16(int32_t d, uint32_t u)
{
    uint32_t m = (uint32_t)fw_abs32(d);
    uint32_t r = (m * u + 32768u) >> 16;
    return d < 0 ? -(int32_t)r : (int32_t)r;
}

void seg_point(const struct seg *g, uint32_t t, int32_t *phi, int32_t *beta)
{
    seg_at(g, seg_fraction(g, t), phi, beta);
}

FW_NOINLINE void seg_at(const struct seg *g, uint32_t u, int32_t *phi, int32_t *beta)
{
    if (u >= Q16_ONE) {
        *phi = g->phi0 + g->dphi;
        *beta = g->beta0 + g->dbeta;
        return;
    }
    *phi = g->phi0 + scale_q16(g->dphi, u);
    *beta = g->beta0 + scale_q16(g->dbeta, u);
}
