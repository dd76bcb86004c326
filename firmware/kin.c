#include "kin.h"
#include "errors.h"
#include "fw_port.h"

/* 16 x 16 -> 32 bits. Not inlined: avr-gcc 5.4 turns an inlined product of
 * parts of 32-bit values into a full 32 x 32 multiplication. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static uint32_t mul16(uint16_t a, uint16_t b)
{
    return (uint32_t)a * b;
}

/* floor(m / d) for m < 2^28, 4096 <= d < 2^16, r = floor((2^28 - 1) / d):
 * the estimate (m / 2^12) r / 2^16 is at most the quotient (< 2^16) and at
 * most 3 below it; the loop corrects it exactly. */
static uint16_t div_rcp(uint32_t m, uint16_t d, uint16_t r)
{
    uint16_t t = (uint16_t)((uint16_t)((uint16_t)(m >> 16) << 4) | (uint16_t)((uint16_t)m >> 12));
    uint16_t q = (uint16_t)(mul16(t, r) >> 16);
    uint32_t rem = m - mul16(q, d);
    while (rem >= d) {
        rem -= d;
        q++;
    }
    return q;
}

static uint16_t clamp_pulse(int32_t p)
{
    if (p < (int32_t)KIN_PULSE_MIN)
        p = KIN_PULSE_MIN;
    if (p > (int32_t)KIN_PULSE_MAX)
        p = KIN_PULSE_MAX;
    return (uint16_t)p;
}

uint16_t kin_pulse(const struct servo_cal *c, int32_t psi2)
{
    /* pulse = p0 + (psi - a0) (p1 - p0) / (a1 - a0), with psi = psi2 / 2.
     * |psi2 - 2 a0| < 2^18 and |p1 - p0| <= 4000: the product fits 32 bits. */
    int32_t num = (psi2 - INT32_C(2) * c->a0) * ((int32_t)c->p1 - (int32_t)c->p0);
    int32_t den = INT32_C(2) * ((int32_t)c->a1 - (int32_t)c->a0);
    if (den < 0) {
        den = -den;
        num = -num;
    }
    return clamp_pulse((int32_t)c->p0 + fw_div_round(num, den));
}

void kin_lin_init(struct kin_lin *l, const struct servo_cal *c)
{
    int32_t dp = (int32_t)c->p1 - (int32_t)c->p0;
    int32_t den = INT32_C(2) * ((int32_t)c->a1 - (int32_t)c->a0);
    l->key = *c;
    l->x0 = INT32_C(2) * c->a0;
    l->dp = (uint16_t)fw_abs32(dp);
    l->d = (uint16_t)fw_abs32(den);
    l->neg = (uint8_t)((dp < 0) ^ (den < 0));
    l->rcp = 0;
    if (fw_abs32(den) >= INT32_C(4096) && fw_abs32(den) <= INT32_C(65535) && fw_abs32(dp) < INT32_C(4096))
        l->rcp = (uint16_t)((UINT32_C(268435456) - 1u) / l->d);
}

uint16_t kin_pulse_lin(const struct kin_lin *l, const struct servo_cal *c, int32_t psi2)
{
    /* kin_pulse's fw_div_round(x dp, den), half away from zero, without
     * dividing: |x| < 2^16, dp < 2^12, so |x dp| + d / 2 < 2^28 */
    int32_t x = psi2 - l->x0;
    uint8_t neg = l->neg;
    uint16_t q;
    if (l->rcp == 0u || x <= -INT32_C(65536) || x >= INT32_C(65536))
        return kin_pulse(c, psi2);
    if (x < 0) {
        x = -x;
        neg ^= 1u;
    }
    q = div_rcp(mul16((uint16_t)x, l->dp) + (uint16_t)(l->d >> 1), l->d, l->rcp);
    return clamp_pulse(neg ? (int32_t)c->p0 - (int32_t)q : (int32_t)c->p0 + (int32_t)q);
}

int32_t kin_angle_of_pulse(const struct servo_cal *c, uint16_t pulse)
{
    int32_t num = ((int32_t)pulse - (int32_t)c->p0) * ((int32_t)c->a1 - (int32_t)c->a0);
    int32_t den = (int32_t)c->p1 - (int32_t)c->p0;
    if (den == 0)
        return c->a0;
    if (den < 0) {
        den = -den;
        num = -num;
    }
    return (int32_t)c->a0 + fw_div_round(num, den);
}

uint8_t kin_palm_in_range(const struct servo_cal *c, int32_t psi2)
{
    return psi2 >= INT32_C(2) * (c->lo - KIN_PALM_TOL) && psi2 <= INT32_C(2) * (c->hi + KIN_PALM_TOL);
}

uint8_t kin_in_cone(int32_t phi, int32_t beta)
{
    /* 0 < phi <= round(pi * 1e4) and |beta| <= round(beta_max(phi)) + 1, in
     * integers exactly as compiler/plancc/planfile.py checks it
     * (round(beta_max) = (31416 - phi) >> 1, see plan.h) */
    return phi > 0 && phi <= KIN_PI && fw_abs32(beta) <= ((KIN_PI - phi) >> 1) + 1;
}

uint8_t kin_cal_check(const struct servo_cal *c)
{
    int32_t span = (int32_t)c->a1 - (int32_t)c->a0;
    int32_t e;
    if (c->a0 < 0 || c->a0 > KIN_PI || c->a1 < 0 || c->a1 > KIN_PI)
        return E_BAD_CALIBRATION;
    if (fw_abs32(span) < KIN_CAL_MIN_SPAN)
        return E_BAD_CALIBRATION;
    if (c->p0 < KIN_PULSE_MIN || c->p0 > KIN_PULSE_MAX || c->p1 < KIN_PULSE_MIN || c->p1 > KIN_PULSE_MAX)
        return E_BAD_CALIBRATION;
    if (c->p0 == c->p1)
        return E_BAD_CALIBRATION;
    if (c->lo >= c->hi || c->lo < -KIN_PALM_TOL || c->hi > KIN_PI + KIN_PALM_TOL)
        return E_BAD_CALIBRATION;
    /* The travel ends (with the range tolerance) must map inside
     * 500..2500 us without clamping. */
    e = (int32_t)c->p0 + fw_div_round(((int32_t)c->lo - KIN_PALM_TOL - c->a0) * ((int32_t)c->p1 - (int32_t)c->p0) * (span < 0 ? -1 : 1), fw_abs32(span));
    if (e < (int32_t)KIN_PULSE_MIN || e > (int32_t)KIN_PULSE_MAX)
        return E_BAD_CALIBRATION;
    e = (int32_t)c->p0 + fw_div_round(((int32_t)c->hi + KIN_PALM_TOL - c->a0) * ((int32_t)c->p1 - (int32_t)c->p0) * (span < 0 ? -1 : 1), fw_abs32(span));
    if (e < (int32_t)KIN_PULSE_MIN || e > (int32_t)KIN_PULSE_MAX)
        return E_BAD_CALIBRATION;
    return E_OK;
}

void kin_pose_from_palms(int32_t psi_left, int32_t psi_right, int32_t *phi, int32_t *beta)
{
    /* phi = psi_L - psi_R; beta = (psi_L + psi_R - pi) / 2 (Lemma 4 inverted) */
    *phi = psi_left - psi_right;
    *beta = fw_div_round(psi_left + psi_right - KIN_PI, 2);
}
