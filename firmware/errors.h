/* Every error code of the firmware, in one list: the console prints them as
 * `error:<code> <text>`, the upload protocol carries the code in its reply
 * frames, and compiler/plancc/device/framing.py has the same table (a test checks
 * that they agree). Codes are stable: never renumbered, and the numbers
 * left free below are not given to new codes, so a host never reads a
 * code with another meaning than the firmware that sent it. */
#ifndef FW_ERRORS_H
#define FW_ERRORS_H

#include <stdint.h>
#include "fw_config.h"

#define FW_ERROR_LIST(X)                                                       \
    X(E_OK, 0, "ok")                                                           \
    /* console */                                                              \
    X(E_UNKNOWN_COMMAND, 1, "unknown command")                                 \
    X(E_BAD_ARGUMENT, 2, "bad argument")                                       \
    X(E_LINE_TOO_LONG, 3, "line too long")                                     \
    X(E_RX_OVERFLOW, 4, "receive buffer overflow, bytes lost")                 \
    X(E_BUSY, 5, "busy: stop or wait for the motion to end")                   \
    X(E_SOFT_LIMIT, 6, "outside the soft limits")                              \
    X(E_NO_PLAN, 7, "no plan stored")                                          \
    X(E_BAD_CALIBRATION, 8, "calibration would be unusable")                   \
    X(E_STORAGE, 9, "storage write failed")                                    \
    X(E_POSE_UNKNOWN, 10, "palm pose unknown: use home")                       \
    /* 11: not used (`resume` without a hold answers ok) */                    \
    X(E_RIG_LIMIT, 12, "beyond the rig's hard limits")                         \
    X(E_ALARM, 13, "alarm: type unlock first")                                 \
    X(E_NOT_LEVEL, 14, "palm not horizontal: jog it level first")              \
    /* plan format (docs/plan-format.md, "Errors") */                          \
    X(E_PLAN_SIZE, 20, "plan: length outside 36..448")                         \
    X(E_PLAN_MAGIC, 21, "plan: bad magic")                                     \
    X(E_PLAN_VERSION, 22, "plan: unknown version")                             \
    X(E_PLAN_STEP_COUNT, 23, "plan: step count 0, too many or not matching")   \
    X(E_PLAN_CRC, 24, "plan: bad CRC")                                         \
    X(E_PLAN_RESERVED, 25, "plan: reserved bits or bytes not zero")            \
    X(E_PLAN_EDGES, 26, "plan: edge count outside 3..127")                     \
    X(E_PLAN_STATE, 27, "plan: state byte out of range")                       \
    X(E_PLAN_KIND, 28, "plan: unknown step kind")                              \
    X(E_PLAN_ZERO_RATE, 29, "plan: accel or omega is 0")                       \
    X(E_PLAN_CONE, 30, "plan: point outside the cone's range")                 \
    X(E_PLAN_STEP_SHAPE, 31, "plan: step end point does not fit its kind")     \
    X(E_PLAN_META, 32, "plan: bad model, uncertainty or certificate")          \
    /* plan against this firmware's settings */                               \
    X(E_PLAN_PHI_MIN, 40, "plan: phi below phi_min")                           \
    X(E_PLAN_PALM_RANGE, 41, "plan: palm angle outside its servo range")       \
    X(E_PLAN_SPEED, 42, "plan: omega above the firmware's top speed")          \
    X(E_PLAN_ACCEL, 43, "plan: accel above the firmware's accel_max")          \
    X(E_PLAN_DURATION, 44, "plan: a step lasts longer than 30 minutes")        \
    /* upload protocol (docs/protocol.md) */                                   \
    X(E_UP_SEQUENCE, 50, "upload: frame out of sequence")                      \
    X(E_UP_FRAME, 51, "upload: corrupt frame")                                 \
    X(E_UP_NOT_BEGUN, 52, "upload: no BEGIN frame yet")                        \
    X(E_UP_OFFSET, 53, "upload: data offset or length wrong")                  \
    X(E_UP_INCOMPLETE, 54, "upload: END before all bytes arrived")             \
    X(E_UP_ID, 55, "upload: plan id differs from BEGIN")                       \
    /* 56: not used (a storage byte that does not take is E_STORAGE) */        \
    X(E_UP_TYPE, 57, "upload: unknown frame type")
    /* 58: not used (the upload timeout is the message `[upload timeout]`) */

enum fw_error {
#define FW_ERR_ENUM(name, code, text) name = code,
    FW_ERROR_LIST(FW_ERR_ENUM)
#undef FW_ERR_ENUM
    E__END
};

/* The alarms (Grbl's ALARM:n): after one of these the firmware refuses
 * every command that moves a palm (error:13) until `unlock`. Shown as
 * `[alarm:<code> <text>]` when raised, `Alarm` in the status line. Codes
 * are stable, as the error codes. */
#define FW_ALARM_LIST(X)                                                       \
    X(A_NONE, 0, "none")                                                       \
    X(A_RESET_MOVING, 1, "reset while moving: the palms may be anywhere")      \
    X(A_WATCHDOG, 2, "watchdog reset: the firmware was stuck")                 \
    X(A_BROWN_OUT, 3, "brown-out reset: the supply sagged")                    \
    X(A_SETTINGS_LOST, 4, "settings lost: the nominal table is in use")        \
    X(A_LATE_TICKS, 5, "ticks ran late: motion stopped")

enum fw_alarm {
#define FW_ALARM_ENUM(name, code, text) name = code,
    FW_ALARM_LIST(FW_ALARM_ENUM)
#undef FW_ALARM_ENUM
    A__END
};

/* With FW_ERROR_TEXTS 0 (fw_config.h) the console prints `error:<code>`
 * only and the texts are left out of the image: `plancc`
 * (compiler/plancc/device/framing.py) and docs/console.md give the text of a code. */
#if FW_ERROR_TEXTS
/* Text of an error code, a string in ROM (FW_ROM); "unknown error" for codes
 * not in the list. */
const char *fw_error_text(uint8_t code);
/* Text of an alarm code (FW_ALARM_LIST), in ROM. */
const char *fw_alarm_text(uint8_t code);
#endif

#endif
