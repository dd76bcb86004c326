#include "kin.h"
#include "errors.h"
#include "fw_port.h"

#if defined(__GNUC__)
#define KIN_NOINLINE __attribute__((noinline))
#else
#define KIN_NOINLINE
#endif

static uint16_t clamp_pulse(int32_t p)
{
    if (p < (int32_t)KIN_PULSE_MIN)
        p = KIN_PULSE_MIN;
    if (p > (int32_t)KIN_PULSE_MAX)
        p = KIN_PULSE_MAX;
    return (uint16_t)p;
}

KIN_NOINLINE int32_t fw_div_round(int32_t n, int32_t d)
{
    uint32_t m = (uint32_t)fw_abs32(n), q = (m + (uint32_t)d / 2u) / (uint32_t)d;
    return n < 0 ? -(int32_t)q : (int32_t)q;
}

/* lo <= v <= hi */
static uint8_t within(int32_t v, int32_t lo, int32_t hi) { return v >= lo && v <= hi; }

/* The calibration line at x, rounded to nearest (half away from zero):
 * y0 + (x - x0) (y1 - y0) / (x1 - x0), y0 when x1 = x0; through (2 a0,
 * p0 2^q) and (2 a1, p1 2^q) (twice a palm angle to a pulse), or with
 * q = LINE_INVERSE through (p0, a0) and (p1, a1) (a pulse to a palm angle).
 * One function for the line and its inverse. */
#define LINE_INVERSE 0xFFu
static KIN_NOINLINE int32_t line_at(const struct servo_cal *c, int32_t x, uint8_t q)
{
    int32_t x0, x1, y0, y1, num, den;
    if (q == LINE_INVERSE) {
        x0 = c->p0;
        x1 = c->p1;
        y0 = c->a0;
        y1 = c->a1;
    } else {
        x0 = INT32_C(2) * c->a0;
        x1 = INT32_C(2) * c->a1;
        y0 = (int32_t)c->p0 << q;
        y1 = (int32_t)c->p1 << q;
    }
    num = (x - x0) * (y1 - y0);
    den = x1 - x0;
    if (den == 0)
        return y0;
    if (den < 0) {
        den = -den;
        num = -num;
    }
    return y0 + fw_div_round(num, den);
}

int32_t kin_pulse_line(const struct servo_cal *c, int32_t psi2, uint8_t q)
{
    /* |psi2 - 2 a0| (p1 - p0) 2^q < 2^31 (see kin.h) */
    return line_at(c, psi2, q);
}

uint16_t kin_pulse(const struct servo_cal *c, int32_t psi2) { return clamp_pulse(kin_pulse_line(c, psi2, 0)); }

/* Does twice a palm angle map inside 500 ... 2500 us without clamping? */
static KIN_NOINLINE uint8_t pulse_fits(const struct servo_cal *c, int32_t psi2)
{
    return within(kin_pulse_line(c, psi2, 0), KIN_PULSE_MIN, KIN_PULSE_MAX);
}

int32_t kin_angle_of_pulse(const struct servo_cal *c, uint16_t pulse)
{
    return line_at(c, pulse, LINE_INVERSE);
}

KIN_NOINLINE uint8_t kin_palm_in_range(const struct servo_cal *c, int32_t psi2)
{
    return within(psi2, INT32_C(2) * (c->lo - KIN_PALM_TOL), INT32_C(2) * (c->hi + KIN_PALM_TOL));
}

uint8_t kin_raw_ok(const struct servo_cal *c, uint16_t pulse, int32_t *psi)
{
    int32_t a = kin_angle_of_pulse(c, pulse);
    *psi = a;
    return within(a, (int32_t)c->lo - FW_CAL_MARGIN, (int32_t)c->hi + FW_CAL_MARGIN);
}

uint8_t kin_palms_in_range(const struct servo_cal *cal, int32_t phi, int32_t beta)
{
    return kin_palm_in_range(&cal[0], kin_psi2_left(phi, beta)) && kin_palm_in_range(&cal[1], kin_psi2_right(phi, beta));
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
    FW_OPAQUE(c); /* smaller: fields relative to c */
    int32_t span = (int32_t)c->a1 - (int32_t)c->a0;
    if (!within(c->a0, 0, KIN_PI) || !within(c->a1, 0, KIN_PI))
        return E_BAD_CALIBRATION;
    if (fw_abs32(span) < KIN_CAL_MIN_SPAN)
        return E_BAD_CALIBRATION;
    if (!within(c->p0, KIN_PULSE_MIN, KIN_PULSE_MAX) || !within(c->p1, KIN_PULSE_MIN, KIN_PULSE_MAX))
        return E_BAD_CALIBRATION;
    if (c->p0 == c->p1)
        return E_BAD_CALIBRATION;
    if (c->lo >= c->hi || c->lo < -KIN_PALM_TOL || c->hi > KIN_PI + KIN_PALM_TOL)
        return E_BAD_CALIBRATION;
    /* The travel ends (with the range tolerance) must map inside
     * 500..2500 us without clamping. */
    if (!pulse_fits(c, INT32_C(2) * (c->lo - KIN_PALM_TOL)) || !pulse_fits(c, INT32_C(2) * (c->hi + KIN_PALM_TOL)))
        return E_BAD_CALIBRATION;
    return E_OK;
}

void kin_pose_from_palms(int32_t psi_left, int32_t psi_right, int32_t *phi, int32_t *beta)
{
    /* phi = psi_L - psi_R; beta = (psi_L + psi_R - pi) / 2 (Lemma 4 inverted) */
    *phi = psi_left - psi_right;
    *beta = fw_div_round(psi_left + psi_right - KIN_PI, 2);
}
