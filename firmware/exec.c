#include "exec.h"
#include "fw_port.h"
#include "hal.h"
#include "kin.h"

/* 16 x 16 -> 32 bits. Not inlined: avr-gcc 5.4 turns an inlined product of
 * parts of 32-bit values into a full 32 x 32 multiplication. */
#if defined(__GNUC__)
#define EXEC_NOINLINE __attribute__((noinline))
#else
#define EXEC_NOINLINE
#endif
static EXEC_NOINLINE uint32_t mul16(uint16_t a, uint16_t b) { return (uint32_t)a * b; }
/* signed, for prepare_pulses (outside the tick: inlined, smaller) */
static int32_t smul16(int16_t a, uint16_t b) { return (int32_t)a * (int32_t)b; }

/* (hi, lo) = (r * 2^16 + rf) * d mod 2^48: a Q48 reciprocal times a time */
static uint32_t mul48x16(uint32_t r, uint16_t rf, uint16_t d, uint16_t *lo)
{
    uint32_t p0 = mul16(rf, d);
    *lo = (uint16_t)p0;
    return (p0 >> 16) + mul16((uint16_t)r, d) + (mul16((uint16_t)(r >> 16), d) << 16);
}

static EXEC_NOINLINE void sync_uptime(struct exec *ex);
static EXEC_NOINLINE uint8_t prepare_next(struct exec *ex, const struct settings *s);

static EXEC_NOINLINE struct move *cur_mv(struct exec *ex) { return &ex->mv[ex->cur]; }

/* ---- preparing a move (outside the tick: divisions, 64-bit seg_setup) ---- */

static EXEC_NOINLINE int16_t clamp16(int32_t v)
{
    return (int16_t)(v > INT32_C(32767) ? INT32_C(32767) : v < -INT32_C(32767) ? -INT32_C(32767) : v);
}

/* A pulse in Q3 clamped to 500 ... 2500 us (the last guard: checked plans
 * never reach it; the tick's pulses lie between a move's end pulses). */
static EXEC_NOINLINE int32_t clamp_q3(int32_t p3)
{
    if (p3 < INT32_C(8) * (int32_t)KIN_PULSE_MIN)
        p3 = INT32_C(8) * (int32_t)KIN_PULSE_MIN;
    if (p3 > INT32_C(8) * (int32_t)KIN_PULSE_MAX)
        p3 = INT32_C(8) * (int32_t)KIN_PULSE_MAX;
    return p3;
}

/* Q3 to the Q19 of ex->base, plus 1/2 for the rounding */
static uint32_t q19(int32_t p3) { return ((uint32_t)p3 << 16) + (UINT32_C(1) << 18); }

/* Each servo's pulse along the move, from the calibration; or, with raw
 * (a raw pulse's ramp), straight from raw[ch] to raw[2 + ch] (0.5 us). */
static void prepare_pulses(struct move *m, const struct settings *s, const uint16_t *raw)
{
    const struct seg *g = &m->seg;
    /* 2 psi = pi + 2 beta +- phi: + for the left palm, - for the right one */
    int32_t a = KIN_PI + 2 * g->beta0, b = a + 2 * g->dbeta;
    int32_t phi0 = g->phi0, phi1 = g->phi0 + g->dphi;
    uint8_t ch;
    for (ch = 0; ch < 2u; ch++) {
        const struct servo_cal *c = &s->cal[ch];
        struct move_servo *v = &m->sv[ch];
        int32_t p0, p1;
        int16_t d3;
        if (raw) {
            p0 = INT32_C(8) * raw[ch];
            p1 = INT32_C(8) * raw[2u + ch];
        } else {
            p0 = clamp_q3(kin_pulse_line(c, a + phi0, 3));
            p1 = clamp_q3(kin_pulse_line(c, b + phi1, 3));
        }
        d3 = clamp16(p1 - p0);
        /* u_a d3 rounded (u_a <= 1/2; >> of a negative value: arithmetic in gcc and clang) */
        int16_t acc = (int16_t)((smul16(d3, (uint16_t)g->u_a) + INT32_C(32768)) >> 16);
        v->p0 = q19(p0);
        v->p1 = q19(p1);
        v->acc = acc;
        v->cru = clamp16((int32_t)d3 - 2 * (int32_t)acc);
        v->pend = raw ? raw[2u + ch] : kin_pulse(c, b + phi1);
        phi0 = -phi0;
        phi1 = -phi1;
    }
}

/* A move from the start already in m->seg (phi0, beta0) to (phi1, beta1). */
static EXEC_NOINLINE void prepare_move(struct move *m, int32_t phi1, int32_t beta1, uint16_t omega, uint16_t accel,
                                       uint32_t hold_us, const struct settings *s, const uint16_t *raw)
{
    struct seg *g = &m->seg;
    g->dphi = phi1 - g->phi0;
    g->dbeta = beta1 - g->beta0;
    if (seg_profile(g, omega, accel) != 0u) {
        /* cannot happen for checked plans; jog speeds are >= 1e-3 rad/s
         * and jogs shorter than pi: jump rather than hang */
        g->phi0 = phi1;
        g->beta0 = beta1;
        g->dphi = g->dbeta = 0;
        seg_profile(g, omega, accel);
    }
    m->hold_us = hold_us;
    m->r_a = seg_recip(g->t_a, &m->rf_a);
    m->r_c = seg_recip(g->t_c, &m->rf_c);
    prepare_pulses(m, s, raw);
}

/* ---- the tick's phase machine ---- */

static EXEC_NOINLINE uint32_t phase_us(const struct move *m, uint8_t ph)
{
    switch (ph) {
    case EXEC_PH_ACC:
    case EXEC_PH_DEC:
        return m->seg.t_a;
    case EXEC_PH_CRUISE:
        return m->seg.t_c;
    default:
        return m->hold_us;
    }
}

/* q's change per real-time tick, rounded to 2^-32 of the phase: over n
 * ticks q is off by n / 2^33 of the phase at most (meaningless, never
 * used, when the phase is shorter than a tick) */
static void set_qstep(struct exec *ex)
{
    uint16_t f;
    uint32_t d = mul48x16(ex->r, ex->rf, ex->tick_us, &f);
    ex->qstep = d + (f >> 15);
}

/* The pulse line of the current phase: pulse = base + coef * x, with
 * coef >= 0 (a falling pulse goes with 1 - x = ~x, and its base is the
 * other end), so the tick multiplies unsigned. */
static void set_coefs(struct exec *ex)
{
    const struct move *m = cur_mv(ex);
    uint8_t ch;
    ex->flip = 0;
    for (ch = 0; ch < 2u; ch++) {
        uint32_t b;
        int16_t c;
        switch (ex->phase) {
        case EXEC_PH_ACC:
            b = m->sv[ch].p0;
            c = m->sv[ch].acc;
            break;
        case EXEC_PH_CRUISE:
            b = m->sv[ch].p0 + ((uint32_t)(int32_t)m->sv[ch].acc << 16);
            c = m->sv[ch].cru;
            break;
        default:
            b = m->sv[ch].p1;
            c = (int16_t)-m->sv[ch].acc;
            break;
        }
        if (c < 0) {
            /* b - |c| x = (b - 65535 |c|) + |c| (65535 - x) */
            c = (int16_t)-c;
            b -= ((uint32_t)(uint16_t)c << 16) - (uint16_t)c;
            ex->flip = (uint8_t)(ex->flip | (1u << ch));
        }
        ex->base[ch] = b;
        ex->coef[ch] = (uint16_t)c;
    }
}

/* Start phase ph of the current move `over` us after its start (over < its length). */
static void enter_phase(struct exec *ex, uint8_t ph, uint32_t over)
{
    const struct move *m = cur_mv(ex);
    FW_OPAQUE(m); /* smaller */
    ex->phase = ph;
    ex->left = phase_us(m, ph) - over;
    if (ph == EXEC_PH_DWELL) {
        ex->pulse[0] = m->sv[0].pend;
        ex->pulse[1] = m->sv[1].pend;
        return;
    }
    ex->sq = ph != EXEC_PH_CRUISE;
    ex->neg = ph == EXEC_PH_DEC;
    ex->r = ph == EXEC_PH_CRUISE ? m->r_c : m->r_a;
    ex->rf = ph == EXEC_PH_CRUISE ? m->rf_c : m->rf_a;
    ex->q = mul48x16(ex->r, ex->rf, (uint16_t)over, &ex->qf); /* over < dt <= tick_us < 2^16 */
    set_qstep(ex);
    set_coefs(ex); /* the pulses follow in exec_tick */
}

/* Make move `m` (already prepared) the current one, starting `over` us
 * after its start: its phases from the first that `over` does not pass.
 * Returns the time past its end (0 ... over) when over reaches beyond it,
 * with ex->phase = EXEC_PH_END; else 0. */
static EXEC_NOINLINE uint32_t run_phases(struct exec *ex, uint8_t ph, uint32_t over)
{
    const struct move *m = cur_mv(ex);
    for (; ph < EXEC_PH_END; ph++) {
        uint32_t len = phase_us(m, ph);
        if (over < len) {
            enter_phase(ex, ph, over);
            return 0;
        }
        over -= len;
    }
    ex->phase = EXEC_PH_END;
    return over;
}

/* ---- commands ---- */

static void compute_pulses(struct exec *ex, const struct settings *s)
{
    FW_OPAQUE(s); /* smaller: relative to s */
    if (ex->raw)
        return;
    ex->pulse[HAL_PWM_LEFT] = kin_pulse(&s->cal[HAL_PWM_LEFT], kin_psi2_left(ex->phi, ex->beta));
    ex->pulse[HAL_PWM_RIGHT] = kin_pulse(&s->cal[HAL_PWM_RIGHT], kin_psi2_right(ex->phi, ex->beta));
}

static EXEC_NOINLINE void set_scaled(struct exec *ex)
{
    FW_OPAQUE(ex); /* smaller: fields relative to ex */
    ex->scaled = ex->rate != EXEC_RATE_ONE || ex->rate_goal != EXEC_RATE_ONE;
}

static EXEC_NOINLINE void set_goal(struct exec *ex)
{
    ex->rate_goal = ex->held ? 0u : (uint16_t)(((uint32_t)ex->override_pct * EXEC_RATE_ONE + 50u) / 100u);
    set_scaled(ex);
}

/* the rate jumps to its goal (when nothing moves) */
static EXEC_NOINLINE void rate_at_goal(struct exec *ex)
{
    FW_OPAQUE(ex); /* smaller: relative to ex */
    ex->rate = ex->rate_goal;
    set_scaled(ex);
}

/* `left` after the real-time ticks taken since arm() */
static EXEC_NOINLINE void settle(struct exec *ex)
{
    ex->left -= mul16((uint16_t)(ex->nrt0 - ex->nrt), ex->tick_us);
    ex->nrt0 = ex->nrt;
}

/* How many real-time ticks from now stay inside the phase (dt < left),
 * at least: the tick's fast path only counts them down, and when they run
 * out before the phase does the slow path arms again. Without dividing:
 * ((left - 1) / 256) floor(2^24 / tick_us) / 2^16 <= (left - 1) / tick_us. */
static EXEC_NOINLINE void arm(struct exec *ex)
{
    uint32_t l = ex->left == 0u ? 0u : (ex->left - 1u) >> 8;
    ex->nrt = ex->nrt0 = (uint16_t)(mul16((uint16_t)(l > 65535u ? 65535u : l), ex->tick_rcp) >> 16);
}

void exec_set_tick_hz(struct exec *ex, uint16_t tick_hz)
{
    uint16_t step;
    uint32_t rcp;
    FW_OPAQUE(ex); /* smaller: the fields relative to ex, not at absolute addresses */
    sync_uptime(ex); /* the ticks so far at the old period */
    settle(ex);
    ex->tick_us = (uint16_t)(UINT32_C(1000000) / tick_hz);
    ex->tick_ms_part = (uint16_t)(ex->tick_us / 1000u);
    ex->tick_us_part = (uint16_t)(ex->tick_us % 1000u);
    rcp = UINT32_C(16777216) / ex->tick_us; /* < 2^16 for every allowed rate (<= 500 Hz) */
    ex->tick_rcp = (uint16_t)(rcp > 65535u ? 65535u : rcp);
    ex->frame_ticks = (uint8_t)((UINT32_C(19999) + ex->tick_us) / ex->tick_us); /* 1 ... 10 */
    step = (uint16_t)((uint32_t)EXEC_RATE_ONE * ex->tick_us / EXEC_RAMP_US);
    ex->ramp_step = step == 0u ? 1u : step;
    if (ex->state != EX_IDLE && ex->phase < EXEC_PH_DWELL)
        set_qstep(ex);
    arm(ex);
}

void exec_init(struct exec *ex, uint16_t tick_hz)
{
    uint8_t *p = (uint8_t *)ex;
    uint16_t i;
    for (i = 0; i < sizeof *ex; i++)
        p[i] = 0;
    ex->override_pct = 100;
    ex->out[0] = ex->out[1] = 0xFFFFu;
    set_goal(ex);
    rate_at_goal(ex);
    exec_set_tick_hz(ex, tick_hz);
}

FW_NOINLINE void exec_jump(struct exec *ex, int32_t phi, int32_t beta, const struct settings *s)
{
    FW_OPAQUE(ex); /* smaller: fields relative to ex */
    ex->state = EX_IDLE;
    ex->phi = phi;
    ex->beta = beta;
    ex->pose_known = 1;
    ex->raw = 0;
    compute_pulses(ex, s);
}

/* A move at palm speed omega (the jog speed but for the slip test) from
 * the pose to (phi1, beta1), then hold_us: the current move, in `state`
 * (raw: prepare_pulses). */
static EXEC_NOINLINE void start_move(struct exec *ex, uint8_t state, int32_t phi1, int32_t beta1, uint32_t hold_us,
                                     const struct settings *s, const uint16_t *raw, uint16_t omega)
{
    struct move *m;
    if (ex->state == EX_IDLE)
        rate_at_goal(ex);
    exec_sync_pose(ex);
    ex->next_ok = 0;
    m = cur_mv(ex);
    m->seg.phi0 = ex->phi;
    m->seg.beta0 = ex->beta;
    prepare_move(m, phi1, beta1, omega, s->jog_accel, hold_us, s, raw);
    ex->pose_known = 1;
    ex->raw = 0;
    ex->raw_move = 0;
    ex->homing = 0;
    ex->slip = 0;
    ex->state = state;
    run_phases(ex, EXEC_PH_ACC, 0);
    if (ex->phase == EXEC_PH_END) { /* already there: the move ends on the next tick */
        ex->phase = EXEC_PH_DWELL;
        ex->left = 0;
    }
    arm(ex);
}

void exec_move_to(struct exec *ex, int32_t phi, int32_t beta, const struct settings *s)
{
    start_move(ex, EX_MOVE, phi, beta, 0, s, 0, s->jog_omega);
}

void exec_move_at(struct exec *ex, int32_t phi, int32_t beta, uint16_t omega, const struct settings *s)
{
    start_move(ex, EX_MOVE, phi, beta, 0, s, 0, omega);
}

#define SETTLE_US ((uint32_t)FW_SETTLE_MS * UINT32_C(1000))

void exec_settle(struct exec *ex, int32_t phi, int32_t beta, const struct settings *s)
{
    exec_jump(ex, phi, beta, s);
    start_move(ex, EX_MOVE, phi, beta, SETTLE_US, s, 0, s->jog_omega);
}

void exec_raw_move(struct exec *ex, uint8_t channel, uint16_t half_us, const struct settings *s)
{
    uint16_t r[4]; /* from (left, right), to (left, right) */
    int32_t psi[2], phi, beta;
    uint8_t o = channel ^ 1u;
    r[0] = r[2] = ex->pulse[0];
    r[1] = r[3] = ex->pulse[1];
    r[2u + channel] = half_us;
    psi[channel] = kin_angle_of_pulse(&s->cal[channel], half_us);
    psi[o] = kin_angle_of_pulse(&s->cal[o], ex->pulse[o]);
    kin_pose_from_palms(psi[0], psi[1], &phi, &beta);
    start_move(ex, EX_MOVE, phi, beta, 0, s, r, s->jog_omega);
    ex->raw_move = 1;
}

static EXEC_NOINLINE uint32_t approach_hold(const struct exec *ex, int32_t phi, int32_t beta)
{
    return (phi == ex->load_phi && beta == ex->load_beta) ? 0u : EXEC_APPROACH_SETTLE_US;
}

void exec_run(struct exec *ex, const struct plan_src *src, const struct plan_hdr *h, uint16_t count,
              const struct settings *s)
{
    uint32_t hold;
    FW_OPAQUE(h); /* smaller: relative to h */
    ex->plan = *src;
    ex->step_count = h->step_count;
    ex->accel = h->accel;
    ex->plan_id = h->id;
    ex->load_phi = h->load_phi;
    ex->load_beta = h->load_beta;
    ex->runs_total = count;
    ex->run_no = 1;
    ex->step = 0;
    exec_sync_pose(ex);
    if (exec_off(ex)) {
        /* the first pulses: at the loading pose at once, then time to get there */
        exec_jump(ex, ex->load_phi, ex->load_beta, s);
        hold = SETTLE_US;
    } else {
        hold = approach_hold(ex, ex->phi, ex->beta);
    }
    /* the approach; at the loading pose already, the plan starts on the next tick */
    start_move(ex, EX_APPROACH, ex->load_phi, ex->load_beta, hold, s, 0, s->jog_omega);
    ex->next_ok = prepare_next(ex, s); /* the first step, now rather than in a tick */
}

/* The move that follows the current one, into mv[cur ^ 1]; 0 when none does. */
static EXEC_NOINLINE uint8_t prepare_next(struct exec *ex, const struct settings *s)
{
    struct plan_step st;
    struct move *m = &ex->mv[ex->cur ^ 1u];
    uint16_t accel = ex->accel;
    uint32_t hold;
    FW_OPAQUE(m); /* smaller: computed once */
    seg_at(&cur_mv(ex)->seg, Q16_ONE, &m->seg.phi0, &m->seg.beta0); /* where the current move ends */
    if (ex->state == EX_APPROACH || (ex->state == EX_RUN && (uint8_t)(ex->step + 1u) < ex->step_count)) {
        /* a plan step: the first after the approach */
        plan_read_step(&ex->plan, ex->state == EX_APPROACH ? 0u : (uint8_t)(ex->step + 1u), &st);
        hold = (uint32_t)st.dwell * PLAN_DWELL_US;
    } else if (ex->state == EX_RUN && (ex->runs_total == 0u || ex->run_no < ex->runs_total)) {
        /* the approach of the next run */
        st.phi = ex->load_phi;
        st.beta = ex->load_beta;
        st.omega = s->jog_omega;
        accel = s->jog_accel;
        hold = approach_hold(ex, m->seg.phi0, m->seg.beta0);
    } else {
        return 0;
    }
    prepare_move(m, st.phi, st.beta, st.omega, accel, hold, s, 0);
    return 1;
}

void exec_sync(struct exec *ex)
{
    sync_uptime(ex);
    exec_sync_pose(ex);
}

void exec_poll(struct exec *ex, const struct settings *s)
{
    if ((ex->state == EX_RUN || ex->state == EX_APPROACH) && !ex->next_ok)
        ex->next_ok = prepare_next(ex, s);
}

void exec_sync_pose(struct exec *ex)
{
    const struct seg *g = &cur_mv(ex)->seg;
    uint32_t u;
    uint16_t x = (uint16_t)(ex->q >> 16); /* as exec_tick */
    if (ex->state == EX_IDLE)
        return;
    if (ex->neg)
        x = (uint16_t)~x;
    if (ex->sq)
        x = (uint16_t)(mul16(x, x) >> 16);
    switch (ex->phase) {
    case EXEC_PH_ACC:
        u = (mul16((uint16_t)g->u_a, x) + 32768u) >> 16;
        break;
    case EXEC_PH_CRUISE:
        u = g->u_a + (((Q16_ONE - 2u * g->u_a) * x + 32768u) >> 16);
        break;
    case EXEC_PH_DEC:
        u = Q16_ONE - ((mul16((uint16_t)g->u_a, x) + 32768u) >> 16);
        break;
    default:
        u = Q16_ONE;
        break;
    }
    seg_at(g, u, &ex->phi, &ex->beta);
}

void exec_raw_pulse(struct exec *ex, uint8_t channel, uint16_t half_us, const struct settings *s)
{
    int32_t psi_l, psi_r, phi, beta;
    uint8_t ok;
    ex->state = EX_IDLE;
    ex->raw = 1;
    ex->pulse[channel] = half_us;
    /* known where a raw pulse may go (the travel widened by FW_CAL_MARGIN):
     * a jog or home from there moves, starting at these very pulses */
    ok = kin_raw_ok(&s->cal[HAL_PWM_LEFT], ex->pulse[HAL_PWM_LEFT], &psi_l);
    ok &= kin_raw_ok(&s->cal[HAL_PWM_RIGHT], ex->pulse[HAL_PWM_RIGHT], &psi_r);
    kin_pose_from_palms(psi_l, psi_r, &phi, &beta);
    ex->phi = phi;
    ex->beta = beta;
    ex->pose_known = ok; /* a palm within the margin past horizontal is outside the cone, and still known */
}

FW_NOINLINE void exec_hold(struct exec *ex)
{
    if (ex->state != EX_IDLE)
        ex->held = 1;
    set_goal(ex);
}

void exec_resume(struct exec *ex)
{
    ex->held = 0;
    set_goal(ex);
}

static EXEC_NOINLINE void go_idle(struct exec *ex)
{
    ex->state = EX_IDLE;
    ex->held = 0;
    set_goal(ex);
    rate_at_goal(ex);
}

FW_NOINLINE void exec_stop(struct exec *ex)
{
    exec_sync_pose(ex);
    go_idle(ex);
    ex->rate_rem = 0;
}

void exec_set_override(struct exec *ex, uint8_t percent)
{
    if (percent < 1u)
        percent = 1u;
    if (percent > 100u)
        percent = 100u;
    ex->override_pct = percent;
    set_goal(ex);
    if (ex->state == EX_IDLE)
        rate_at_goal(ex);
}

/* The uptime from the ticks counted since the last call. */
static EXEC_NOINLINE void sync_uptime(struct exec *ex)
{
    while (ex->ticks_seen != ex->ticks) {
        ex->ticks_seen++;
        ex->uptime.ms += ex->tick_ms_part;
        ex->uptime.us = (uint16_t)(ex->uptime.us + ex->tick_us_part);
        if (ex->uptime.us >= 1000u) {
            ex->uptime.us = (uint16_t)(ex->uptime.us - 1000u);
            ex->uptime.ms++;
        }
    }
}

static EXEC_NOINLINE void note_event(struct exec *ex, uint8_t ev)
{
    sync_uptime(ex);
    ex->events |= ev;
    ex->ev_run = ex->run_no;
    if (ev <= EXEC_EV_RUN_DONE)
        ex->ev_t[ev == EXEC_EV_RUN_START] = ex->uptime;
}

/* Switch to the move that follows (prepared by exec_poll, or now); 0 when
 * none does (a jog's end, the last run's end). */
static uint8_t take_next(struct exec *ex, const struct settings *s)
{
    if (!ex->next_ok)
        ex->next_ok = prepare_next(ex, s);
    if (!ex->next_ok)
        return 0;
    ex->cur ^= 1u;
    ex->next_ok = 0;
    return 1;
}

/* The tick passed the end of a phase, `over` us ago: the phases and moves
 * that follow (rare: a few times per move). */
static EXEC_NOINLINE void cross(struct exec *ex, const struct settings *s, uint32_t over)
{
    over = run_phases(ex, (uint8_t)(ex->phase + 1u), over);
    while (ex->phase == EXEC_PH_END) {
        struct move *m = cur_mv(ex);
        /* the move's end: its last point, at the end of its dwell */
        seg_at(&m->seg, Q16_ONE, &ex->phi, &ex->beta);
        ex->pulse[0] = m->sv[0].pend;
        ex->pulse[1] = m->sv[1].pend;
        if (!take_next(ex, s)) {
            if (ex->state == EX_RUN) {
                ex->step++;
                note_event(ex, EXEC_EV_RUN_DONE);
            } else {
                note_event(ex, ex->homing ? EXEC_EV_HOME_DONE : EXEC_EV_MOVE_DONE);
                ex->raw = ex->raw_move; /* a raw pulse's ramp: the pulses are the asked ones */
            }
            go_idle(ex);
            return;
        }
        if (ex->state == EX_APPROACH) {
            /* the plan's t = 0, at this tick, at the loading pose */
            ex->state = EX_RUN;
            ex->step = 0;
            note_event(ex, EXEC_EV_RUN_START);
            over = 0;
        } else if ((uint8_t)(ex->step + 1u) < ex->step_count) {
            ex->step++; /* steps follow each other with no gap */
        } else {
            /* the plan's end; the next run's approach starts at this tick */
            note_event(ex, EXEC_EV_RUN_DONE);
            ex->run_no++;
            ex->step = 0;
            ex->state = EX_APPROACH;
            over = 0;
        }
        over = run_phases(ex, EXEC_PH_ACC, over);
        if (ex->state == EX_APPROACH && ex->phase == EXEC_PH_END) {
            /* no approach: the plan starts on the next tick */
            ex->phase = EXEC_PH_DWELL;
            ex->left = 0;
            return;
        }
    }
}

/* Every tick but a real-time one inside the phase: a tick at another
 * rate (bring the rate one step closer to its goal, advance by the tick
 * period times the rate), or one that leaves the phase. */
static EXEC_NOINLINE void tick_slow(struct exec *ex, const struct settings *s)
{
    uint16_t dt = ex->tick_us;
    settle(ex);
    if (ex->scaled) {
        uint16_t rate = ex->rate, goal = ex->rate_goal, step = ex->ramp_step;
        if (rate < goal)
            rate = (uint16_t)(goal - rate > step ? rate + step : goal);
        else if (rate > goal)
            rate = (uint16_t)(rate - goal > step ? rate - step : goal);
        ex->rate = rate;
        set_scaled(ex);
        if (rate != EXEC_RATE_ONE) { /* at EXEC_RATE_ONE the remainder stays */
            uint32_t t = mul16(dt, rate) + ex->rate_rem;
            ex->rate_rem = (uint16_t)(t & (EXEC_RATE_ONE - 1u));
            dt = (uint16_t)(t >> 14);
        }
    }
    if (dt < ex->left) {
        ex->left -= dt;
        if (dt == ex->tick_us) {
            ex->q += ex->qstep; /* real time (as the fast path) */
        } else if (ex->phase < EXEC_PH_DWELL) {
            uint16_t df;
            uint32_t d = mul48x16(ex->r, ex->rf, dt, &df);
            uint16_t f = (uint16_t)(ex->qf + df);
            ex->q += d + (f < df);
            ex->qf = f;
        }
    } else {
        cross(ex, s, dt - ex->left);
    }
    if (!ex->scaled)
        arm(ex);
}

/* v >> 3; on the AVR unrolled (avr-gcc -Os shifts in a loop: 15 cycles, not 6) */
static inline uint16_t shr3(uint16_t v)
{
#if defined(__AVR__) && defined(__GNUC__)
    __asm__("lsr %B0\n\tror %A0\n\tlsr %B0\n\tror %A0\n\tlsr %B0\n\tror %A0" : "+r"(v));
    return v;
#else
    return (uint16_t)(v >> 3);
#endif
}

void exec_tick(struct exec *ex, const struct settings *s)
{
    ex->ticks++; /* the uptime follows in exec_sync */
    if (ex->state != EX_IDLE) {
        if (ex->nrt != 0u && !ex->scaled) {
            /* inside the phase at real time: the common case (q is not
             * used in a dwell) */
            ex->nrt--;
            ex->q += ex->qstep;
        } else {
            tick_slow(ex, s);
        }
        if (ex->phase < EXEC_PH_DWELL) {
            /* both pulses from q: three 16 x 16 products, no clamp (they
             * lie between the move's end pulses, which prepare_pulses
             * clamped) */
            uint16_t x = (uint16_t)(ex->q >> 16);
            uint8_t flip = ex->flip;
            if (ex->neg)
                x = (uint16_t)~x; /* 1 - q: the ramp left */
            if (ex->sq)
                x = (uint16_t)(((uint32_t)x * x) >> 16);
            ex->pulse[0] = shr3((uint16_t)((ex->base[0] + (uint32_t)ex->coef[0] * ((flip & 1u) ? (uint16_t)~x : x)) >> 16));
            ex->pulse[1] = shr3((uint16_t)((ex->base[1] + (uint32_t)ex->coef[1] * ((flip & 2u) ? (uint16_t)~x : x)) >> 16));
        }
    }
    /* the HAL keeps a pulse: write what changed */
    if (ex->pulse[HAL_PWM_LEFT] != ex->out[HAL_PWM_LEFT])
        hal_pwm_write(HAL_PWM_LEFT, ex->out[HAL_PWM_LEFT] = ex->pulse[HAL_PWM_LEFT]);
    if (ex->pulse[HAL_PWM_RIGHT] != ex->out[HAL_PWM_RIGHT])
        hal_pwm_write(HAL_PWM_RIGHT, ex->out[HAL_PWM_RIGHT] = ex->pulse[HAL_PWM_RIGHT]);
}
