/* The motion profile of docs/plan-format.md ("Motion profile") in fixed
 * point: one straight segment in (phi, beta) with a trapezoidal (or
 * triangular) speed profile of the faster palm. seg_setup does the
 * per-segment arithmetic (64-bit, one integer square root), outside the
 * tick; the executor steps through a prepared segment tick by tick
 * (exec.c).
 * seg_fraction / seg_point evaluate a segment at any time (the tests'
 * and the documentation's reference; no division by a variable except
 * inside two 16-step shift-and-subtract fractions). */
#ifndef FW_MOTION_H
#define FW_MOTION_H

#include <stdint.h>
#include "fw_config.h"

#define SEG_MAX_US UINT32_C(1800000000) /* 30 minutes: longer segments are refused */
#define Q16_ONE UINT32_C(65536)

struct seg {
    int32_t phi0, beta0;   /* start point, 1e-4 rad */
    int32_t dphi, dbeta;   /* end - start */
    uint32_t t_a;          /* ramp time, us (acceleration = deceleration) */
    uint32_t t_c;          /* cruise time, us */
    uint32_t t_total;      /* t_a + t_c + t_a, us; 0 for a zero-length segment */
    uint32_t u_a;          /* fraction of the path covered by the ramp, Q16 */
};

/* Travel of the faster palm, in 0.5e-4 rad: max(|dphi + 2 dbeta|, |-dphi + 2 dbeta|). */
uint32_t seg_length2(int32_t dphi, int32_t dbeta);

/* Prepare a segment; omega (1e-3 rad/s) and accel (1e-3 rad/s^2) > 0.
 * Returns 0, or 1 when the segment would last longer than SEG_MAX_US.
 * Exact (the profile's roundings of the exact values) for a travel
 * seg_length2 < 2^17: every segment between two poses inside the cone
 * (at most 94 251; longer ones, never asked for, saturate). */
uint8_t seg_setup(struct seg *g, int32_t phi0, int32_t beta0, int32_t phi1, int32_t beta1,
                  uint16_t omega, uint16_t accel);

/* The same for a segment whose start and change (phi0, beta0, dphi,
 * dbeta) are set already. */
uint8_t seg_profile(struct seg *g, uint16_t omega, uint16_t accel);

/* R = floor((2^48 - 1) / t), the reciprocal of a phase of t us (0 for t = 0),
 * as R / 2^16 (returned) and R mod 2^16 (*lo). */
uint32_t seg_recip(uint32_t t, uint16_t *lo);

/* Integer square root, rounded to nearest. */
uint32_t isqrt64(uint64_t x);

/* Fraction s(t)/D of the path covered at t us after the start, Q16. */
uint32_t seg_fraction(const struct seg *g, uint32_t t);
/* The point at t us (the end point for t >= t_total). */
void seg_point(const struct seg *g, uint32_t t, int32_t *phi, int32_t *beta);
/* The point at the path fraction u (Q16; the end point for u >= 1). */
void seg_at(const struct seg *g, uint32_t u, int32_t *phi, int32_t *beta);

/* floor(num * 65536 / den) for num <= den < 2^31, by 16 shift-subtract steps. */
uint32_t frac_q16(uint32_t num, uint32_t den);

#endif
