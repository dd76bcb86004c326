/* The executor: follows a plan step by step (docs/plan-format.md, "Motion
 * profile"), and moves the palms for jog, home and the approach to a
 * plan's loading pose with the same profile at the jog speed. Each move is
 * prepared once, outside the tick (exec_poll); once per tick the executor
 * advances the position in the move's current phase and turns it into two
 * pulses through lines prepared from the servo calibration, and writes
 * them to the HAL. phi/beta and the uptime follow in exec_sync.
 *
 * Time: each tick advances the motion clock by the tick period times a
 * rate (EXEC_RATE_ONE = 16384 = real time). `speed <percent>` sets the
 * rate (<= 100 %, so it only slows down), hold ramps it to 0 and resume
 * back, in EXEC_RAMP_US: the path stays exactly the plan's, only slower,
 * and a hold decelerates instead of jerking to a stop. */
#ifndef FW_EXEC_H
#define FW_EXEC_H

#include <stdint.h>
#include "fw_config.h"
#include "kin.h"
#include "motion.h"
#include "plan.h"
#include "settings.h"

#define EXEC_RATE_ONE 16384u          /* motion clock rate: real time (a power of two: no division) */
#define EXEC_RAMP_US UINT32_C(250000)         /* hold/resume/override ramp, from 100 % to 0 */
#define EXEC_APPROACH_SETTLE_US UINT32_C(200000) /* settling after the approach, before a plan's t = 0 */

/* The executor's states, each with the name the console's status line
 * shows for it (console.c adds Raw and Hold). */
#define EXEC_STATE_LIST(X)                                                     \
    X(EX_IDLE, "Idle")         /* nothing moving */                            \
    X(EX_MOVE, "Jog")          /* jog or home */                               \
    X(EX_APPROACH, "Approach") /* moving to a plan's loading pose before a run */ \
    X(EX_RUN, "Run")           /* following the plan */

enum exec_state {
#define EXEC_STATE_ENUM(name, shown) name,
    EXEC_STATE_LIST(EXEC_STATE_ENUM)
#undef EXEC_STATE_ENUM
    EX__COUNT
};

/* Events for the console to report (flags). */
#define EXEC_EV_RUN_START 0x01u
#define EXEC_EV_RUN_DONE 0x02u
#define EXEC_EV_MOVE_DONE 0x04u /* a jog or a raw pulse's ramp ended */
#define EXEC_EV_HOME_DONE 0x08u /* the move to the home pose (or the settling after its jump) ended */

/* One move (a plan step, a jog, the approach) prepared for the tick
 * (exec_tick does no division and no 64-bit arithmetic): the segment, the
 * reciprocals of its phases, and each servo's pulse at both ends and over
 * the ramp and the cruise, so a tick is a few additions and three 16 x 16
 * multiplications (docs/firmware.md, "Fixed point"). */
struct move {
    struct seg seg;       /* the segment (seg_setup) */
    uint32_t hold_us;     /* dwell after it */
    uint32_t r_a, r_c;    /* reciprocals of t_a and t_c, R = floor((2^48 - 1) / t): R / 2^16 ... */
    uint16_t rf_a, rf_c;  /* ... and R mod 2^16; 0 for an empty phase */
    struct move_servo {
        uint32_t p0, p1;  /* pulse at the start / end, 0.5 us in Q19, plus 1/2 for the rounding */
        int16_t acc;      /* pulse change over the ramp (u_a of the whole), 0.5 us in Q3 */
        int16_t cru;      /* ... over the cruise */
        uint16_t pend;    /* pulse at the end (kin_pulse, exact) */
    } sv[2];              /* left, right servo */
};

/* move phases */
#define EXEC_PH_ACC 0u
#define EXEC_PH_CRUISE 1u
#define EXEC_PH_DEC 2u
#define EXEC_PH_DWELL 3u
#define EXEC_PH_END 4u

/* A time since boot on the tick clock: ms and the us within the ms. */
struct exec_time {
    uint32_t ms;
    uint16_t us;
};

struct exec {
    /* what the tick reads and writes first: within 64 bytes of the start,
     * where the AVR reaches a field with one displacement load */
    uint8_t state;
    uint8_t phase;        /* EXEC_PH_* of the current move */
    uint8_t sq;           /* the phase's pulse goes with x^2 (ramps), not x (cruise) */
    uint8_t neg;          /* x = 1 - q (deceleration: the ramp left) */
    uint8_t scaled;       /* rate or rate_goal is not EXEC_RATE_ONE */
    uint16_t tick_us;     /* tick period */
    uint16_t ticks;       /* ticks so far (mod 2^16), for the uptime */
    uint16_t nrt;         /* real-time ticks still inside the phase (counting down from nrt0) */
    uint32_t left;        /* time left in the phase, us, when nrt was nrt0 */
    uint32_t q;           /* position in the phase, Q48 (q + qf / 2^16) / 2^32: R * time since its start */
    uint32_t qstep;       /* q's change per tick at real time, R * tick_us / 2^16 rounded */
    uint32_t base[2];     /* pulse at x = 0 (at x = 1 when flipped), Q19 + 1/2 */
    uint16_t coef[2];     /* |pulse change| from x = 0 to x = 1, Q3 */
    uint8_t flip;         /* bit ch: servo ch's pulse falls with x (it goes with 1 - x) */
    uint16_t pulse[2];    /* outputs, 0.5 us */
    uint16_t out[2];      /* what the HAL was last given (0xFFFF: nothing yet) */
    /* the rest */
    uint16_t nrt0;
    uint16_t tick_rcp;    /* floor(2^24 / tick_us), for arming nrt without dividing */
    uint16_t qf;
    uint16_t rate;        /* motion clock rate, EXEC_RATE_ONE = real time */
    uint16_t rate_goal;   /* where the rate ramps to: 0 when held, else the override */
    uint16_t ticks_seen;  /* ticks counted into the uptime */
    struct exec_time uptime; /* time since boot, from the ticks (brought up to date by exec_sync) */
    uint16_t tick_ms_part; /* tick_us / 1000 and tick_us % 1000, for the uptime */
    uint16_t tick_us_part;
    uint8_t held;         /* hold requested (rate going or gone to 0) */
    uint8_t pose_known;   /* phi/beta describe where the palms are */
    uint8_t raw;          /* outputs come from `pulse`, not from phi/beta */
    uint8_t raw_move;     /* the current move is a raw pulse's ramp: raw when it ends */
    uint8_t homing;       /* the current move is `home`'s: EXEC_EV_HOME_DONE when it ends */
    uint8_t slip;         /* the current move is a slip test's: 1 + the palm's channel (console.c), else 0 */
    uint8_t frame_ticks;  /* ticks in a servo frame (20 ms), rounded up: how late a tick is late (fw.c) */
    uint8_t override_pct; /* speed override, 1 ... 100 */
    uint8_t step;         /* current plan step */
    uint8_t events;       /* EXEC_EV_* not yet reported */
    uint8_t cur;          /* index of the current move in mv */
    uint8_t next_ok;      /* mv[cur ^ 1] holds the move that follows */
    int32_t phi, beta;    /* commanded pose, 1e-4 rad; while moving brought up to date by
                             exec_sync_pose (fw_poll calls it), not by the tick */
    uint32_t r;           /* the phase's reciprocal R (r_a, rf_a or r_c, rf_c) */
    uint16_t rf;
    uint16_t rate_rem;    /* remainder of the rate scaling */
    uint16_t ramp_step;   /* rate change per tick while ramping */
    /* the running plan */
    struct plan_src plan;
    uint8_t step_count;
    uint16_t accel;
    uint32_t plan_id;
    uint16_t load_phi;
    int16_t load_beta;
    uint16_t runs_total;  /* 0: forever */
    uint16_t run_no;      /* 1-based number of the run in progress */
    struct exec_time ev_t[2]; /* uptime of the last run end [0] and start [1] */
    uint16_t ev_run;      /* run number of the last run start / end */
    struct move mv[2];    /* the current move and the next one (exec_poll prepares it) */
};

/* The outputs off (pulse 0: no pulses, hobby servos go limp) and the pose
 * unknown, until exec_jump, exec_settle or exec_run from that state. */
void exec_init(struct exec *ex, uint16_t tick_hz);
void exec_set_tick_hz(struct exec *ex, uint16_t tick_hz);
/* Put the palms at a pose at once (the pulses jump there). */
void exec_jump(struct exec *ex, int32_t phi, int32_t beta, const struct settings *s);
/* exec_jump, then stay there for FW_SETTLE_MS as a move (EX_MOVE): the
 * servos reach the pose at their own speed (from the outputs off, or an
 * unknown pose) before anything else may move. */
void exec_settle(struct exec *ex, int32_t phi, int32_t beta, const struct settings *s);
/* Are the outputs off (the power-up state)? */
static inline uint8_t exec_off(const struct exec *ex) { return ex->pulse[0] == 0u; }
/* Move to a pose at the jog speed. The caller checked the soft limits. */
void exec_move_to(struct exec *ex, int32_t phi, int32_t beta, const struct settings *s);
/* The same at palm speed omega (1e-3 rad/s) with the jog acceleration: the
 * slip test's tilt (console.c), which sets ex->slip after it. */
void exec_move_at(struct exec *ex, int32_t phi, int32_t beta, uint16_t omega, const struct settings *s);
/* Run a decoded and checked plan `count` times (0: until stopped). From
 * the outputs off the palms jump to the loading pose and settle there for
 * FW_SETTLE_MS first. */
void exec_run(struct exec *ex, const struct plan_src *src, const struct plan_hdr *h, uint16_t count,
              const struct settings *s);
/* Raw pulse on one channel (calibration), at once; the pose becomes what
 * the inverse calibration says, or unknown outside the soft limits. The
 * caller checked the limits (console.c, cmd_pulse). */
void exec_raw_pulse(struct exec *ex, uint8_t channel, uint16_t half_us, const struct settings *s);
/* The same as a ramp: the pulse moves from where it is to half_us at the
 * jog speed and acceleration (that palm moving, the other one held), as
 * a move (EX_MOVE); raw when it ends. The outputs must be on. */
void exec_raw_move(struct exec *ex, uint8_t channel, uint16_t half_us, const struct settings *s);
void exec_hold(struct exec *ex);
void exec_resume(struct exec *ex);
void exec_stop(struct exec *ex);
void exec_set_override(struct exec *ex, uint8_t percent);
/* One tick: advance the motion, write both pulses to the HAL. */
void exec_tick(struct exec *ex, const struct settings *s);
/* Outside the tick (fw_poll, as often as it likes): prepare the move that
 * follows the current one, so the tick only switches to it (the 64-bit
 * seg_setup, the reciprocals, the pulse lines). Without it the tick
 * prepares the next move itself when it gets there (slower, same motion). */
void exec_poll(struct exec *ex, const struct settings *s);
/* The uptime and phi/beta from the ticks so far (the tick only counts and
 * computes the pulses); fw_poll calls it first. */
void exec_sync(struct exec *ex);
/* phi/beta alone: the point of the last tick. */
void exec_sync_pose(struct exec *ex);
static inline uint8_t exec_busy(const struct exec *ex) { return ex->state != EX_IDLE; }

#endif
