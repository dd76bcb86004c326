/* Settings: calibration, soft limits and options, kept in RAM and saved as
 * a versioned record with a CRC-32 in two copies (store.c). Every version
 * of the record is read (a migration path per version, as Grbl's
 * settings_restore should have been): a v1 record keeps its calibration. */
#ifndef FW_SETTINGS_H
#define FW_SETTINGS_H

#include <stdint.h>
#include "fw_config.h"
#include "kin.h"

#define SETTINGS_VERSION 2u

struct settings {
    struct servo_cal cal[2]; /* HAL_PWM_LEFT, HAL_PWM_RIGHT */
    uint16_t phi_min;        /* smallest cone opening, 1e-4 rad (>= FW_RIG_PHI_MIN) */
    uint16_t omega_max;      /* firmware top palm speed, 1e-3 rad/s */
    uint16_t accel_max;      /* largest palm acceleration a plan may ask for, 1e-3 rad/s^2 */
    uint16_t jog_omega;      /* palm speed of jog, home, raw pulses and the approach to a plan, 1e-3 rad/s */
    uint16_t jog_accel;      /* their acceleration, 1e-3 rad/s^2 */
    uint16_t tick_hz;        /* executor tick rate: 50 ... 500, divides 1 000 000 */
    uint16_t start_edge;     /* v2: the start input starts a run on: 0 never, 1 its rising edge, 2 its falling edge */
    uint16_t debounce_ms;    /* v2: the start input must be steady this long (1 ... 1000 ms) */
};

#define SETTINGS_START_OFF 0u
#define SETTINGS_START_RISING 1u
#define SETTINGS_START_FALLING 2u

/* The thesis' nominal servo table and rig (docs/firmware.md, "Defaults"). */
void settings_defaults(struct settings *s);
/* Restore only the calibration and travel of one servo to the defaults. */
void settings_default_cal(struct settings *s, uint8_t channel);
/* E_OK when every field is usable, E_RIG_LIMIT when phi_min or a travel
 * passes the rig's hard limits (fw_config.h), else E_BAD_ARGUMENT or
 * E_BAD_CALIBRATION. */
uint8_t settings_check(const struct settings *s);
uint8_t settings_tick_hz_ok(uint16_t hz);

/* Record layout (little-endian), SETTINGS_RECORD_SIZE bytes:
 * 0 magic 0x5E, 1 version, 2 seq u16, 4 left cal (a0 i16, p0 u16, a1 i16,
 * p1 u16, lo i16, hi i16), 16 right cal, 28 phi_min, 30 omega_max,
 * 32 accel_max, 34 jog_omega, 36 jog_accel, 38 tick_hz, 40 start_edge,
 * 42 debounce_ms, 44 CRC-32 of bytes 0..43.
 * Version 1 is the same up to byte 39, with bytes 40..43 reserved (0). */
#define SETTINGS_RECORD_SIZE 48u
#define SETTINGS_MAGIC 0x5Eu
void settings_encode(const struct settings *s, uint16_t seq, uint8_t *rec);

/* What settings_decode found in a record (and store_load_settings in the
 * two copies), in order of preference. */
#define SET_OK 0u         /* a record of this version */
#define SET_MIGRATED 1u   /* a v1 record: its calibration and options, the v2 fields at their defaults, phi_min
                             and the travel raised or lowered into the rig's hard limits */
#define SET_NONE 2u       /* no record (erased: no magic) */
#define SET_BAD_CRC 3u    /* a record whose CRC does not match */
#define SET_BAD_VERSION 4u /* a record of an unknown version */
#define SET_BAD_VALUES 5u /* a record whose values are unusable or beyond the rig's limits */
/* SET_OK or SET_MIGRATED with *s and *seq, or why the record is not used. */
uint8_t settings_decode(const uint8_t *rec, struct settings *s, uint16_t *seq);

#endif
