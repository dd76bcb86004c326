#include "motion.h"
#include "fw_port.h"

uint32_t seg_length2(int32_t dphi, int32_t dbeta)
{
    int32_t l = fw_abs32(dphi + 2 * dbeta);
    int32_t r = fw_abs32(-dphi + 2 * dbeta);
    return (uint32_t)(l > r ? l : r);
}

/* Bit by bit from the top: 32 steps of one 32 x 32 -> 64 product (smaller
 * on the AVR than a shift-and-subtract root on 64-bit values). */
uint32_t isqrt64(uint64_t x)
{
    uint32_t r = 0, bit = UINT32_C(0x80000000), t;
    do {
        t = r | bit;
        if ((uint64_t)t * t <= x)
            r = t;
        bit >>= 1;
    } while (bit != 0u);
    /* r = floor(sqrt(x)); round to nearest: x - r^2 > r means sqrt(x) > r + 1/2 */
    if (x - (uint64_t)r * r > r)
        r++;
    return r;
}

uint32_t seg_recip(uint32_t t, uint16_t *lo)
{
    uint64_t r = t == 0u ? 0u : UINT64_C(0xFFFFFFFFFFFF) / t;
    *lo = (uint16_t)r;
    return (uint32_t)(r >> 16);
}

/* (n + d / 2) / d, the rounding division of seg_setup: one function, not
 * four inlined 64-bit divisions (smaller on the AVR) */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static uint64_t rdiv64(uint64_t n, uint64_t d)
{
    return (n + d / 2u) / d;
}

uint8_t seg_setup(struct seg *g, int32_t phi0, int32_t beta0, int32_t phi1, int32_t beta1,
                  uint16_t omega, uint16_t accel)
{
    /* Work in 0.5e-4 rad: a palm speed of 1e-3 rad/s is 20 of those per s. */
    uint32_t d = seg_length2(phi1 - phi0, beta1 - beta0);
    uint32_t v = (uint32_t)omega * 20u, a = (uint32_t)accel * 20u;
    uint64_t da = (uint64_t)d * a, vv = (uint64_t)v * v, tt, ta;
    g->phi0 = phi0;
    g->beta0 = beta0;
    g->dphi = phi1 - phi0;
    g->dbeta = beta1 - beta0;
    g->u_a = Q16_ONE / 2u;
    if (da == 0u || v == 0u) {
        g->t_a = g->t_c = g->t_total = 0;
        return 0;
    }
    if (da >= vv) {
        /* trapezoid: ramp v/a, cruise; T = D/v + v/a */
        uint32_t ua;
        ta = rdiv64((uint64_t)omega * 1000000u, accel);
        tt = rdiv64((da + vv) * 1000000u, (uint64_t)v * a);
        /* u_a = (v^2 / 2a) / D */
        ua = (uint32_t)rdiv64(vv << 16, 2u * da);
        if (ua < Q16_ONE / 2u)
            g->u_a = ua;
    } else {
        /* triangle: ramp sqrt(D/a), T = 2 sqrt(D/a) */
        ta = isqrt64(rdiv64((uint64_t)d * UINT64_C(1000000000000), a));
        tt = 2u * ta;
    }
    if (tt > SEG_MAX_US)
        return 1;
    if (tt < 2u * ta) /* the trapezoid's roundings */
        tt = 2u * ta;
    g->t_c = (uint32_t)(tt - 2u * ta);
    g->t_a = (uint32_t)ta;
    g->t_total = (uint32_t)tt;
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

void seg_at(const struct seg *g, uint32_t u, int32_t *phi, int32_t *beta)
{
    if (u >= Q16_ONE) {
        *phi = g->phi0 + g->dphi;
        *beta = g->beta0 + g->dbeta;
        return;
    }
    *phi = g->phi0 + scale_q16(g->dphi, u);
    *beta = g->beta0 + scale_q16(g->dbeta, u);
}
