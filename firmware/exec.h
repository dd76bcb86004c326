/* The executor: follows a plan step by step (docs/plan-format.md, "Motion
 * profile"), and moves the palms for jog, home and the approach to a
 * plan's loading pose with the same profile at the jog speed. Once per tick
 * it turns the commanded (phi, beta) into two pulses through the servo
 * calibration and writes them to the HAL.
 *
 * Time: each tick advances the motion clock by the tick period times a
 * rate (10000 = real time). `speed <percent>` sets the rate (<= 100 %, so
 * it only slows down), hold ramps it to 0 and resume back, in
 * EXEC_RAMP_US: the path stays exactly the plan's, only slower, and a hold
 * decelerates instead of jerking to a stop. */
#ifndef FW_EXEC_H
#define FW_EXEC_H

#include <stdint.h>
#include "kin.h"
#include "motion.h"
#include "plan.h"
#include "settings.h"

#define EXEC_RATE_ONE 10000u          /* motion clock rate: 1/100 of a percent */
#define EXEC_RAMP_US UINT32_C(250000)         /* hold/resume/override ramp, from 100 % to 0 */
#define EXEC_APPROACH_SETTLE_US UINT32_C(200000) /* settling after the approach, before a plan's t = 0 */

enum exec_state {
    EX_IDLE = 0,     /* nothing moving */
    EX_MOVE = 1,     /* jog or home */
    EX_APPROACH = 2, /* moving to a plan's loading pose before a run */
    EX_RUN = 3       /* following the plan */
};

/* Events for the console to report (flags). */
#define EXEC_EV_RUN_START 0x01u
#define EXEC_EV_RUN_DONE 0x02u
#define EXEC_EV_MOVE_DONE 0x04u

struct exec {
    uint8_t state;
    uint8_t held;         /* hold requested (rate going or gone to 0) */
    uint8_t pose_known;   /* phi/beta describe where the palms are */
    uint8_t raw;          /* outputs come from `pulse`, not from phi/beta */
    uint8_t override_pct; /* speed override, 1 ... 100 */
    uint8_t step;         /* current plan step */
    uint8_t events;       /* EXEC_EV_* not yet reported */
    int32_t phi, beta;    /* commanded pose, 1e-4 rad */
    uint16_t pulse[2];    /* outputs, 0.5 us */
    struct seg seg;       /* current segment */
    uint32_t seg_hold_us; /* dwell after the current segment */
    uint32_t t;           /* motion clock since the segment started, us */
    uint16_t rate;        /* motion clock rate, EXEC_RATE_ONE = real time */
    uint16_t rate_rem;    /* remainder of the rate scaling */
    uint16_t tick_us;     /* tick period */
    uint16_t tick_ms_part; /* tick_us / 1000 and tick_us % 1000, for the uptime */
    uint16_t tick_us_part;
    uint16_t ramp_step;   /* rate change per tick while ramping */
    struct kin_lin lin[2]; /* each servo's calibration prepared for the tick */
    uint32_t uptime_ms;   /* time since boot, from the ticks */
    uint16_t uptime_us;   /* sub-millisecond part */
    /* the running plan */
    struct plan_src plan;
    uint8_t step_count;
    uint16_t accel;
    uint32_t plan_id;
    uint16_t load_phi;
    int16_t load_beta;
    uint16_t runs_total;  /* 0: forever */
    uint16_t run_no;      /* 1-based number of the run in progress */
    uint32_t ev_start_ms; /* time of the last run start (uptime) */
    uint16_t ev_start_us;
    uint32_t ev_done_ms;  /* time of the last run end */
    uint16_t ev_done_us;
    uint16_t ev_run;      /* run number of the last run start / end */
};

void exec_init(struct exec *ex, uint16_t tick_hz);
void exec_set_tick_hz(struct exec *ex, uint16_t tick_hz);
/* Put the palms at a pose at once (power-up, home from an unknown pose). */
void exec_jump(struct exec *ex, int32_t phi, int32_t beta, const struct settings *s);
/* Move to a pose at the jog speed. The caller checked the soft limits. */
void exec_move_to(struct exec *ex, int32_t phi, int32_t beta, const struct settings *s);
/* Run a decoded and checked plan `count` times (0: until stopped). */
void exec_run(struct exec *ex, const struct plan_src *src, const struct plan_hdr *h, uint16_t count,
              const struct settings *s);
/* Raw pulse on one channel (calibration); the pose becomes what the
 * inverse calibration says, or unknown outside the soft limits. */
void exec_raw_pulse(struct exec *ex, uint8_t channel, uint16_t half_us, const struct settings *s);
void exec_hold(struct exec *ex);
void exec_resume(struct exec *ex);
void exec_stop(struct exec *ex);
void exec_set_override(struct exec *ex, uint8_t percent);
/* Recompute the outputs from the pose (after a calibration change). */
void exec_refresh(struct exec *ex, const struct settings *s);
/* One tick: advance the motion, write both pulses to the HAL. */
void exec_tick(struct exec *ex, const struct settings *s);
static inline uint8_t exec_busy(const struct exec *ex) { return ex->state != EX_IDLE; }

#endif
