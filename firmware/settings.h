/* Settings: calibration, soft limits and options, kept in RAM and saved as
 * a versioned record with a CRC-32 in two copies (store.c). */
#ifndef FW_SETTINGS_H
#define FW_SETTINGS_H

#include <stdint.h>
#include "fw_config.h"
#include "kin.h"

#define SETTINGS_VERSION 1u

struct settings {
    struct servo_cal cal[2]; /* HAL_PWM_LEFT, HAL_PWM_RIGHT */
    uint16_t phi_min;        /* smallest cone opening, 1e-4 rad */
    uint16_t omega_max;      /* firmware top palm speed, 1e-3 rad/s */
    uint16_t accel_max;      /* largest palm acceleration a plan may ask for, 1e-3 rad/s^2 */
    uint16_t jog_omega;      /* palm speed of jog, home and the approach to a plan, 1e-3 rad/s */
    uint16_t jog_accel;      /* their acceleration, 1e-3 rad/s^2 */
    uint16_t tick_hz;        /* executor tick rate: 50 ... 500, divides 1 000 000 */
};

/* The thesis' nominal servo table and rig (docs/firmware.md, "Defaults"). */
void settings_defaults(struct settings *s);
/* Restore only the calibration and travel of one servo to the defaults. */
void settings_default_cal(struct settings *s, uint8_t channel);
/* E_OK when every field is usable, else the error code. */
uint8_t settings_check(const struct settings *s);
uint8_t settings_tick_hz_ok(uint16_t hz);

/* Record layout (little-endian), SETTINGS_RECORD_SIZE bytes:
 * 0 magic 0x5E, 1 version, 2 seq u16, 4 left cal (a0 i16, p0 u16, a1 i16,
 * p1 u16, lo i16, hi i16), 16 right cal, 28 phi_min, 30 omega_max,
 * 32 accel_max, 34 jog_omega, 36 jog_accel, 38 tick_hz, 40..43 reserved 0,
 * 44 CRC-32 of bytes 0..43. */
#define SETTINGS_RECORD_SIZE 48u
#define SETTINGS_MAGIC 0x5Eu
void settings_encode(const struct settings *s, uint16_t seq, uint8_t *rec);
/* E_OK and *s, *seq when rec is a valid record of this version. */
uint8_t settings_decode(const uint8_t *rec, struct settings *s, uint16_t *seq);

#endif
