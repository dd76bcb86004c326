/* plan.bin versions 1 and 2 (docs/plan-format.md, the single definition):
 * decode and validate, first against the format, then against this firmware's
 * settings (phi_min, the servos' travel, top speed, accel_max). The plan's
 * bytes are read where they are, in RAM or in a storage slot: the core
 * never holds a whole plan in RAM. */
#ifndef FW_PLAN_H
#define FW_PLAN_H

#include <stdint.h>
#include "fw_config.h"
#include "settings.h"

#define PLAN_HDR_SIZE 28u    /* version 1 */
#define PLAN_HDR_SIZE_V2 56u /* version 2: the model, the uncertainty and the certificate at 26..55 */
#define PLAN_STEP_SIZE 8u
#define PLAN_MIN_SIZE 36u  /* a v1 plan of one step (v2: 68) */
#define PLAN_MAX_SIZE 448u /* one storage slot */
#define PLAN_MAX_STEPS 52u /* version 1: 32 + 8n <= 448 */
#define PLAN_MAX_STEPS_V2 48u /* version 2: 60 + 8n <= 448 */
#define PLAN_VERSION 2u    /* the newest version read; every older one is read too */
#define PLAN_FLAG_UNKNOWN_START 0x01u
#define PLAN_FLAG_THESIS_MODEL 0x02u
#define PLAN_FLAG_SLIDING 0x04u
#define PLAN_STATE_UNKNOWN 0xFFu
#define PLAN_DWELL_US UINT32_C(20000) /* one dwell unit */

enum plan_step_kind {
    STEP_TILT_CW = 1,
    STEP_TILT_CCW = 2,
    STEP_SQUEEZE_HOLD_LEFT = 3,
    STEP_SQUEEZE_HOLD_RIGHT = 4,
    STEP_MOVE = 5
};

struct plan_hdr {
    uint8_t version, flags, step_count, start, goal, edge_count;
    uint16_t mu_max, restitution;
    uint16_t load_phi;
    int16_t load_beta;
    uint16_t accel;
    uint32_t fingerprint;
    uint16_t margin_min;
    uint32_t id; /* the plan's CRC-32 */
};

struct plan_step {
    uint8_t kind, dwell;
    uint16_t phi;
    int16_t beta;
    uint16_t omega;
};

/* The v2 header's model, uncertainty (1e-4; servo error 1e-2 deg) and
 * certificate (trials 0: not certified), read for `plan info`; a v1 plan
 * gives model 1 (thesis, flag bit 1) or 0 (not recorded) and zeros. */
struct plan_meta {
    uint8_t model, engine;
    uint16_t r[6]; /* mu lo, hi, restitution lo, hi, servo error left, right */
    uint16_t wilson;
    uint32_t trials, successes, seed;
};

/* Where a plan's bytes are: `ram` when not NULL, else storage from `base`. */
struct plan_src {
    const uint8_t *ram;
    uint16_t base;
    uint16_t len;
};

uint8_t plan_src_byte(const struct plan_src *src, uint16_t off);
/* Every check of the format; fills *h. E_OK or an E_PLAN_* code. */
uint8_t plan_decode(const struct plan_src *src, struct plan_hdr *h);
void plan_read_step(const struct plan_src *src, uint8_t index, struct plan_step *st);
void plan_read_meta(const struct plan_src *src, const struct plan_hdr *h, struct plan_meta *m);
/* The checks against this firmware's settings, for a decoded plan. */
uint8_t plan_check_limits(const struct plan_src *src, const struct plan_hdr *h, const struct settings *s);
/* Duration of the whole plan in ms (moves and dwells), for `plan info`. */
uint32_t plan_duration_ms(const struct plan_src *src, const struct plan_hdr *h);

/* round(beta_max(phi)) = round((pi - phi) / 2) for 0 < phi <= 31416. */
static inline int32_t plan_beta_max_rounded(int32_t phi) { return (INT32_C(31416) - phi) >> 1; }

#endif
