/* Kinematics of the two-palm rig in fixed point (docs/firmware.md,
 * "Fixed point"): (phi, beta) -> palm angles (Lemma 4 of the thesis,
 * docs/mechanics.md) -> servo pulses through each servo's two-point linear
 * calibration (the thesis' method, section 6). Angles are integers in
 * 1e-4 rad, as in plan.bin; pulses in 0.5 us units, as the HAL takes them.
 * No floating point anywhere. */
#ifndef FW_KIN_H
#define FW_KIN_H

#include <stdint.h>
#include "fw_config.h"

#define KIN_PI INT32_C(31416)         /* round(pi * 1e4) */
#define KIN_PALM_TOL 2        /* palm angle tolerance of the range checks (1e-4 rad): the format's rounding */
#define KIN_PULSE_MIN 1000u   /* 500 us, in 0.5 us */
#define KIN_PULSE_MAX 5000u   /* 2500 us */
#define KIN_CAL_MIN_SPAN 3491 /* the two calibration angles at least 20 degrees apart (1e-4 rad) */

/* One servo: two calibration points (palm angle, pulse) and the servo's
 * travel (the soft limits), all angles in 1e-4 rad, pulses in 0.5 us. */
struct servo_cal {
    int16_t a0, a1;
    uint16_t p0, p1;
    int16_t lo, hi;
};

/* Twice the palm angles, in 1e-4 rad (so odd phi loses nothing):
 * 2 psi_L = pi + phi + 2 beta, 2 psi_R = pi - phi + 2 beta. */
static inline int32_t kin_psi2_left(int32_t phi, int32_t beta) { return KIN_PI + phi + 2 * beta; }
static inline int32_t kin_psi2_right(int32_t phi, int32_t beta) { return KIN_PI - phi + 2 * beta; }

/* Pulse (0.5 us) for twice a palm angle, rounded to nearest, clamped to
 * 500 ... 2500 us as a last guard (validation keeps plans inside). */
uint16_t kin_pulse(const struct servo_cal *c, int32_t psi2);
/* The calibration line itself, not clamped, in 0.5 us / 2^q (q <= 3),
 * rounded to nearest: p0 + (psi - a0) (p1 - p0) / (a1 - a0) with
 * psi = psi2 / 2. For |psi2 - 2 a0| (p1 - p0) < 2^28: palm angles within
 * 0 ... pi, or pulses within 500 ... 2500 us, whatever the calibration. */
int32_t kin_pulse_line(const struct servo_cal *c, int32_t psi2, uint8_t q);
/* Palm angle (1e-4 rad) that a pulse drives the servo to (inverse map). */
int32_t kin_angle_of_pulse(const struct servo_cal *c, uint16_t pulse);

/* Is twice a palm angle inside the servo's travel (with KIN_PALM_TOL)? */
uint8_t kin_palm_in_range(const struct servo_cal *c, int32_t psi2);
/* Are both palms of the pose (phi, beta) inside their servos' travel
 * (kin_palm_in_range of cal[0] = left, cal[1] = right)? */
uint8_t kin_palms_in_range(const struct servo_cal *cal, int32_t phi, int32_t beta);
/* Is (phi, beta) inside the cone's range: 0 < phi <= pi and
 * |beta| <= beta_max(phi) + 1 unit (docs/plan-format.md), with beta_max
 * rounded to a unit first, as the Python side does? */
uint8_t kin_in_cone(int32_t phi, int32_t beta);
/* May a raw pulse (0.5 us, `pulse`) be put on a servo: does the calibration
 * map it to a palm angle inside the servo's travel widened by
 * FW_CAL_MARGIN (fw_config.h)? The palm angle (1e-4 rad) into *psi. */
uint8_t kin_raw_ok(const struct servo_cal *c, uint16_t pulse, int32_t *psi);
/* Is a calibration usable: angles in 0..180 deg and >= 20 deg apart,
 * pulses in 500..2500 us and different, the travel ends map to pulses in
 * 500..2500 us? 0 when usable, else E_BAD_CALIBRATION. */
uint8_t kin_cal_check(const struct servo_cal *c);

/* (phi, beta) from the two palm angles (1e-4 rad). */
void kin_pose_from_palms(int32_t psi_left, int32_t psi_right, int32_t *phi, int32_t *beta);

/* Unit conversions for the console: hundredths of a degree <-> 1e-4 rad. */
static inline int32_t kin_cdeg_to_e4(int32_t cdeg)
{
    return cdeg >= 0 ? (cdeg * INT32_C(31416) + INT32_C(9000)) / INT32_C(18000) : -((-cdeg * INT32_C(31416) + INT32_C(9000)) / INT32_C(18000));
}
static inline int32_t kin_e4_to_cdeg(int32_t e4)
{
    return e4 >= 0 ? (e4 * INT32_C(18000) + INT32_C(15708)) / INT32_C(31416) : -((-e4 * INT32_C(18000) + INT32_C(15708)) / INT32_C(31416));
}

#endif
