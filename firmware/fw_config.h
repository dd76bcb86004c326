/* Every size and feature switch of the firmware core, in one place (as
 * Grbl's config.h). Each can be set on the compiler's command line
 * (-DNAME=value); the defaults below are the same on every board (the Uno,
 * any avr-gcc build, has room for all of them in its 28 KB budget:
 * docs/boards/uno.md). A board's own
 * sizes (the Uno's transmit ring) are in its boards/<name>/main.c. Every
 * other header of the core includes this one first, so that no file reads
 * an option (`#if FW_ERROR_TEXTS`) before it is defined. */
#ifndef FW_CONFIG_H
#define FW_CONFIG_H

/* ---- sizes ---------------------------------------------------------------- */

#ifndef FW_RX_SIZE
#define FW_RX_SIZE 64u /* receive ring (fw_rx_byte), bytes; a power of two, at most 256 (8-bit indices) */
#endif
#ifndef FW_LINE_MAX
#define FW_LINE_MAX 64u /* longest console line with its terminator: 63 characters (docs/console.md) */
#endif
#ifndef FW_LINE_WORDS
#define FW_LINE_WORDS 6u /* most words in a console line; a line with more is answered error:2 */
#endif
#ifndef OUT_BUF_SIZE
#define OUT_BUF_SIZE 32u /* console output buffered in front of hal_serial_write, bytes */
#endif
#ifndef UP_TIMEOUT_MS
#define UP_TIMEOUT_MS 3000u /* upload mode ends after this long without a valid frame (docs/protocol.md) */
#endif
#ifndef UP_DATA_MAX
#define UP_DATA_MAX 48u /* plan bytes per DATA frame a host sends (plancc flash, the tests); the device takes any that fit a frame */
#endif

/* ---- features ------------------------------------------------------------- */

#ifndef FW_ERROR_TEXTS
#define FW_ERROR_TEXTS 1 /* `error:<code> <text>` and `[alarm:<code> <text>]`; 0: the codes alone (1.1 KB less on the Uno) */
#endif
#ifndef FW_HELP_TEXT
#define FW_HELP_TEXT 1 /* `help` prints the usage text; 0: the command words on one line (0.6 KB less) */
#endif
#ifndef FW_CONSOLE_EXTRAS
#define FW_CONSOLE_EXTRAS 1 /* `limits`, and `plan info` with the header, duration and fit; 0: neither (0.7 KB less) */
#endif
#ifndef FW_LINE_IO
#define FW_LINE_IO 1 /* line integration: start input, ready and fault outputs (hal_line_*, docs/firmware.md) */
#endif

/* ---- the rig's hard limits ----------------------------------------------
 * What the rig itself allows, whatever the settings say: `set` cannot pass
 * them (error:12), a stored record beyond them is not used, and every path
 * that moves a palm (plans, jog, home, raw pulses) is held inside the
 * settings, which are inside these. Angles in 1e-4 rad. The outer ends of
 * the travel (left <= 180 deg, right >= 0 deg: the palms horizontal) are
 * the kinematics' own (kin_cal_check). */
#ifndef FW_RIG_PHI_MIN
#define FW_RIG_PHI_MIN 3491 /* 20 deg: below this opening the palms (their thickness at the hinge) touch */
#endif
#ifndef FW_RIG_LEFT_MIN
#define FW_RIG_LEFT_MIN 3491 /* the left palm's travel starts at 20 deg or above (the right palm is at >= 0 deg) */
#endif
#ifndef FW_RIG_RIGHT_MAX
#define FW_RIG_RIGHT_MAX 27925 /* the right palm's travel ends at 160 deg or below */
#endif
#ifndef FW_CAL_MARGIN
#define FW_CAL_MARGIN 349 /* 2 deg: a raw pulse (`pulse`) may pass the ends of the configured travel by this much,
                             so that a calibration point at a travel end is reachable when the table in use is off
                             there; 0: raw pulses strictly inside the travel. Never phi < phi_min. */
#endif

/* ---- the slip test (`slip`, docs/console.md) ------------------------------ */
#ifndef FW_SLIP_OMEGA
#define FW_SLIP_OMEGA 20u /* its palm speed, 1e-3 rad/s: 0.02 rad/s = 1.15 deg/s (slow enough to stop within a
                             few hundredths of a degree of where a person sees the part slide: docs/rig-setup.md) */
#endif
#ifndef FW_SLIP_OMEGA_MAX
#define FW_SLIP_OMEGA_MAX 100u /* the fastest `slip <palm> <rad/s>` takes: 0.1 rad/s (5.7 deg/s) */
#endif
#ifndef FW_SLIP_MAX_TILT
#define FW_SLIP_MAX_TILT 10472 /* 60 deg (1e-4 rad): the furthest tilt from horizontal (mu = tan 60 deg = 1.73) */
#endif
#ifndef FW_SLIP_LEVEL_TOL
#define FW_SLIP_LEVEL_TOL 9 /* the palm counts as horizontal within 9e-4 rad (0.05 deg) of 180 / 0 deg */
#endif

/* ---- timing --------------------------------------------------------------- */

#ifndef FW_LATE_TICKS_MAX
#define FW_LATE_TICKS_MAX 2u /* alarm (motion stopped) when more ticks than this ran late during one motion; a tick
                                is late when it runs a servo frame (20 ms) or more after it was due (at 50 Hz: the
                                board found more than one tick due) */
#endif
#ifndef FW_SETTLE_MS
#define FW_SETTLE_MS 1000u /* after the outputs come on (`home`, `run` from the power-up state): the servos reach the
                              first pulse's pose at their own top speed; nothing else moves meanwhile */
#endif

/* ---- what the sizes must fit -------------------------------------------- */

#if FW_RX_SIZE < 2u || FW_RX_SIZE > 256u || (FW_RX_SIZE & (FW_RX_SIZE - 1u)) != 0u
#error "FW_RX_SIZE: a power of two, 2 ... 256"
#endif
#if FW_LINE_MAX < 2u || FW_LINE_MAX > 255u
#error "FW_LINE_MAX: 2 ... 255 (an 8-bit length)"
#endif
#if FW_LINE_WORDS < 1u || FW_LINE_WORDS > 254u
#error "FW_LINE_WORDS: 1 ... 254"
#endif
#if OUT_BUF_SIZE < 1u || OUT_BUF_SIZE > 255u
#error "OUT_BUF_SIZE: 1 ... 255 (hal_serial_write takes 8-bit lengths)"
#endif
#if FW_RIG_PHI_MIN < 1 || FW_RIG_PHI_MIN > 5000
#error "FW_RIG_PHI_MIN: 1 ... 5000 (the default phi_min, 0.5 rad, must be allowed)"
#endif
#if FW_RIG_LEFT_MIN > 5236 || FW_RIG_RIGHT_MAX < 26180
#error "FW_RIG_LEFT_MIN <= 30 deg and FW_RIG_RIGHT_MAX >= 150 deg (the default travel must be allowed)"
#endif
#if FW_CAL_MARGIN < 0 || FW_CAL_MARGIN > 1745
#error "FW_CAL_MARGIN: 0 ... 1745 (10 deg)"
#endif
#if FW_SLIP_OMEGA < 1u || FW_SLIP_OMEGA > FW_SLIP_OMEGA_MAX || FW_SLIP_OMEGA_MAX > 1000u
#error "FW_SLIP_OMEGA: 1 ... FW_SLIP_OMEGA_MAX <= 1000 (1e-3 rad/s)"
#endif
#if FW_SLIP_MAX_TILT < 175 || FW_SLIP_MAX_TILT > 15708
#error "FW_SLIP_MAX_TILT: 1 ... 90 deg (at 1e-3 rad/s a tilt of 90 deg lasts 26 min, within a segment's 30)"
#endif
#if FW_LATE_TICKS_MAX > 250u
#error "FW_LATE_TICKS_MAX: 0 ... 250"
#endif

#endif
