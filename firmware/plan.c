#include "plan.h"
#include "crc.h"
#include "errors.h"
#include "fw_port.h"
#include "hal.h"
#include "kin.h"
#include "motion.h"

FW_NOINLINE uint8_t plan_src_byte(const struct plan_src *src, uint16_t off)
{
    FW_OPAQUE(src); /* smaller: fields relative to src */
    if (src->ram)
        return src->ram[off];
    return hal_storage_read((uint16_t)(src->base + off));
}

static void read_bytes(const struct plan_src *src, uint16_t off, uint8_t *buf, uint8_t n)
{
    uint8_t i;
    for (i = 0; i < n; i++)
        buf[i] = plan_src_byte(src, (uint16_t)(off + i));
}

static uint16_t src_u16(const struct plan_src *src, uint16_t off)
{
    return (uint16_t)(plan_src_byte(src, off) | (uint16_t)plan_src_byte(src, (uint16_t)(off + 1u)) << 8);
}

static uint32_t src_u32(const struct plan_src *src, uint16_t off)
{
    return src_u16(src, off) | (uint32_t)src_u16(src, (uint16_t)(off + 2u)) << 16;
}

/* Where the steps start: after the header of the plan's version (byte 4;
 * plan_decode checked it). */
static uint16_t steps_base(const struct plan_src *src)
{
    return plan_src_byte(src, 4) == 1u ? PLAN_HDR_SIZE : PLAN_HDR_SIZE_V2;
}

void plan_read_step(const struct plan_src *src, uint8_t index, struct plan_step *st)
{
    uint8_t b[PLAN_STEP_SIZE];
    read_bytes(src, (uint16_t)(steps_base(src) + (uint16_t)index * PLAN_STEP_SIZE), b, PLAN_STEP_SIZE);
    st->kind = b[0];
    st->dwell = b[1];
    st->phi = fw_get_u16(b + 2);
    st->beta = fw_get_i16(b + 4);
    st->omega = fw_get_u16(b + 6);
}

/* Does the step from (phi0, beta0) to its end point fit its kind?
 *   tilt cw:  ends with the right palm horizontal: dphi = 0, beta = -round(beta_max)
 *   tilt ccw: ends with the left palm horizontal:  dphi = 0, beta = +round(beta_max)
 *     (both within one unit)
 *   squeeze-hold left:  psi_L constant: dbeta = -dphi/2 (2 dbeta + dphi within 4)
 *   squeeze-hold right: psi_R constant: dbeta = +dphi/2 (2 dbeta - dphi within 4)
 *   move: any end point.
 * The odd kinds add, the even ones subtract. */
static uint8_t step_shape_ok(const struct plan_step *st, int32_t phi0, int32_t beta0)
{
    int32_t phi = st->phi, a, b, lim = 4;
    uint8_t kind = st->kind;
    if (kind == STEP_MOVE)
        return 1;
    if (kind == STEP_TILT_CW || kind == STEP_TILT_CCW) {
        if (phi != phi0)
            return 0;
        a = st->beta;
        b = plan_beta_max_rounded(phi);
        lim = 1;
    } else if (kind == STEP_SQUEEZE_HOLD_LEFT || kind == STEP_SQUEEZE_HOLD_RIGHT) {
        a = 2 * (st->beta - beta0);
        b = phi - phi0;
    } else {
        return 0;
    }
    return fw_abs32((kind & 1u) ? a + b : a - b) <= lim;
}

void plan_read_meta(const struct plan_src *src, const struct plan_hdr *h, struct plan_meta *m)
{
    uint8_t i;
    if (h->version == 1u) {
        uint8_t *p = (uint8_t *)m;
        for (i = 0; i < sizeof *m; i++)
            p[i] = 0;
        m->model = (h->flags & PLAN_FLAG_THESIS_MODEL) ? 1u : 0u;
        return;
    }
    m->model = plan_src_byte(src, 26);
    for (i = 0; i < 6u; i++) /* mu lo, hi, e lo, hi, servo left, right: 28..39 */
        m->r[i] = src_u16(src, (uint16_t)(28u + 2u * i));
    m->trials = src_u32(src, 40);
    m->successes = src_u32(src, 44);
    m->wilson = src_u16(src, 48);
    m->engine = plan_src_byte(src, 50);
    m->seed = src_u32(src, 52);
}

/* The v2 fields (docs/plan-format.md, "Version 2"): a known model that
 * agrees with flag bit 1, no uncertainty without a model, ordered ranges,
 * restitution <= 1, servo errors <= 45 deg; a certificate all zeros (not
 * certified) or with successes <= trials, the bound <= 1 and an engine. */
static uint8_t meta_ok(const struct plan_src *src, const struct plan_hdr *h)
{
    struct plan_meta m;
    plan_read_meta(src, h, &m);
    if (m.model > 3u || ((h->flags & PLAN_FLAG_THESIS_MODEL) != 0u) != (m.model == 1u))
        return 0;
    if (m.model == 0u && (m.r[0] | m.r[1] | m.r[2] | m.r[3] | m.r[4] | m.r[5]) != 0u)
        return 0;
    if (m.r[0] > m.r[1] || m.r[2] > m.r[3] || m.r[3] > 10000u || m.r[4] > 4500u || m.r[5] > 4500u)
        return 0;
    if (m.trials == 0u)
        return (m.successes | m.seed | m.wilson | m.engine) == 0u;
    return m.successes <= m.trials && m.wilson <= 10000u && m.engine != 0u;
}

uint8_t plan_decode(const struct plan_src *src, struct plan_hdr *h)
{
    uint8_t b[PLAN_HDR_SIZE];
    uint16_t len = src->len, i;
    uint32_t crc = CRC32_INIT;
    uint8_t states;
    int32_t phi0, beta0;

    if (len < PLAN_MIN_SIZE || len > PLAN_MAX_SIZE)
        return E_PLAN_SIZE;
    read_bytes(src, 0, b, PLAN_HDR_SIZE);
    if (b[0] != 'P' || b[1] != 'A' || b[2] != 'L' || b[3] != 'M')
        return E_PLAN_MAGIC;
    h->version = b[4];
    if (h->version != 1u && h->version != 2u)
        return E_PLAN_VERSION;
    h->flags = b[5];
    h->step_count = b[6];
    {
        /* v1: 32 + 8n bytes, n <= 52; v2: 60 + 8n, n <= 48 */
        uint8_t v2 = h->version == 2u;
        uint16_t base = v2 ? PLAN_HDR_SIZE_V2 + 4u : PLAN_HDR_SIZE + 4u;
        if (h->step_count == 0u || h->step_count > (v2 ? PLAN_MAX_STEPS_V2 : PLAN_MAX_STEPS) ||
            len != (uint16_t)(base + (uint16_t)h->step_count * PLAN_STEP_SIZE))
            return E_PLAN_STEP_COUNT;
    }
    for (i = 0; i < (uint16_t)(len - 4u); i++)
        crc = crc32_update(crc, plan_src_byte(src, i));
    {
        uint8_t c[4];
        read_bytes(src, (uint16_t)(len - 4u), c, 4);
        h->id = fw_get_u32(c);
    }
    if (~crc != h->id)
        return E_PLAN_CRC;
    /* reserved: v1 bytes 26-27; v2 bytes 27 and 51 */
    if ((h->flags & 0xF8u) != 0u || b[27] != 0u ||
        (h->version == 1u ? b[26] : plan_src_byte(src, 51)) != 0u)
        return E_PLAN_RESERVED;
    h->start = b[7];
    h->goal = b[8];
    h->edge_count = b[9];
    if (h->edge_count < 3u || h->edge_count > 127u)
        return E_PLAN_EDGES;
    states = (uint8_t)(2u * h->edge_count);
    if (h->flags & PLAN_FLAG_UNKNOWN_START) {
        if (h->start != PLAN_STATE_UNKNOWN)
            return E_PLAN_STATE;
    } else if (h->start >= states) {
        return E_PLAN_STATE;
    }
    if (h->goal >= states)
        return E_PLAN_STATE;
    h->mu_max = fw_get_u16(b + 10);
    h->restitution = fw_get_u16(b + 12);
    h->load_phi = fw_get_u16(b + 14);
    h->load_beta = fw_get_i16(b + 16);
    h->accel = fw_get_u16(b + 18);
    h->fingerprint = fw_get_u32(b + 20);
    h->margin_min = fw_get_u16(b + 24);
    if (h->accel == 0u)
        return E_PLAN_ZERO_RATE;
    phi0 = h->load_phi;
    beta0 = h->load_beta;
    if (!kin_in_cone(phi0, beta0))
        return E_PLAN_CONE;
    if (h->version == 2u && !meta_ok(src, h))
        return E_PLAN_META;
    for (i = 0; i < h->step_count; i++) {
        struct plan_step st;
        plan_read_step(src, (uint8_t)i, &st);
        if (st.kind < STEP_TILT_CW || st.kind > STEP_MOVE)
            return E_PLAN_KIND;
        if (st.omega == 0u)
            return E_PLAN_ZERO_RATE;
        if (!kin_in_cone(st.phi, st.beta))
            return E_PLAN_CONE;
        if (!step_shape_ok(&st, phi0, beta0))
            return E_PLAN_STEP_SHAPE;
        phi0 = st.phi;
        beta0 = st.beta;
    }
    return E_OK;
}

/* A point against phi_min and both servos' travel. Segments are straight
 * in (phi, beta) and the palm angles are linear in (phi, beta), so checking
 * the end points checks every point between them. */
static uint8_t point_ok(int32_t phi, int32_t beta, const struct settings *s)
{
    if (phi < (int32_t)s->phi_min)
        return E_PLAN_PHI_MIN;
    if (!kin_palms_in_range(s->cal, phi, beta))
        return E_PLAN_PALM_RANGE;
    return E_OK;
}

/* One walk over the steps for both: with s, every check against the
 * settings (the first failing one is returned); the duration in ms into
 * *ms when the walk completes. */
static uint8_t walk(const struct plan_src *src, const struct plan_hdr *h, const struct settings *s, uint32_t *ms_out)
{
    int32_t phi0 = h->load_phi, beta0 = h->load_beta;
    uint32_t us = 0, ms = 0;
    uint8_t i, err;
    if (s) {
        if (h->accel > s->accel_max)
            return E_PLAN_ACCEL;
        err = point_ok(phi0, beta0, s);
        if (err != E_OK)
            return err;
    }
    for (i = 0; i < h->step_count; i++) {
        struct plan_step st;
        struct seg g;
        plan_read_step(src, i, &st);
        if (s) {
            err = point_ok(st.phi, st.beta, s);
            if (err != E_OK)
                return err;
            if (st.omega > s->omega_max)
                return E_PLAN_SPEED;
        }
        if (seg_setup(&g, phi0, beta0, st.phi, st.beta, st.omega, h->accel) == 0u)
            us += g.t_total;
        else if (s)
            return E_PLAN_DURATION;
        us += (uint32_t)st.dwell * PLAN_DWELL_US;
        ms += us / 1000u;
        us %= 1000u;
        phi0 = st.phi;
        beta0 = st.beta;
    }
    *ms_out = ms + (us + 500u) / 1000u;
    return E_OK;
}

FW_NOINLINE uint8_t plan_check_limits(const struct plan_src *src, const struct plan_hdr *h, const struct settings *s)
{
    uint32_t ms;
    return walk(src, h, s, &ms);
}

uint32_t plan_duration_ms(const struct plan_src *src, const struct plan_hdr *h)
{
    uint32_t ms = 0;
    walk(src, h, 0, &ms);
    return ms;
}
