#include "exec.h"
#include "hal.h"
#include "kin.h"

/* Each servo's calibration constants, prepared again only when the
 * calibration changes, so a tick divides by nothing (kin_pulse_lin). */
static uint16_t pulse_of(struct exec *ex, const struct settings *s, uint8_t ch, int32_t psi2)
{
    if (!kin_lin_fresh(&ex->lin[ch], &s->cal[ch]))
        kin_lin_init(&ex->lin[ch], &s->cal[ch]);
    return kin_pulse_lin(&ex->lin[ch], &s->cal[ch], psi2);
}

static void compute_pulses(struct exec *ex, const struct settings *s)
{
    if (ex->raw)
        return;
    ex->pulse[HAL_PWM_LEFT] = pulse_of(ex, s, HAL_PWM_LEFT, kin_psi2_left(ex->phi, ex->beta));
    ex->pulse[HAL_PWM_RIGHT] = pulse_of(ex, s, HAL_PWM_RIGHT, kin_psi2_right(ex->phi, ex->beta));
}

void exec_set_tick_hz(struct exec *ex, uint16_t tick_hz)
{
    uint16_t step;
    ex->tick_us = (uint16_t)(UINT32_C(1000000) / tick_hz);
    ex->tick_ms_part = (uint16_t)(ex->tick_us / 1000u);
    ex->tick_us_part = (uint16_t)(ex->tick_us % 1000u);
    step = (uint16_t)((uint32_t)EXEC_RATE_ONE * ex->tick_us / EXEC_RAMP_US);
    ex->ramp_step = step == 0u ? 1u : step;
}

void exec_init(struct exec *ex, uint16_t tick_hz)
{
    uint8_t *p = (uint8_t *)ex;
    uint16_t i;
    for (i = 0; i < sizeof *ex; i++)
        p[i] = 0;
    ex->override_pct = 100;
    ex->rate = EXEC_RATE_ONE;
    exec_set_tick_hz(ex, tick_hz);
}

void exec_jump(struct exec *ex, int32_t phi, int32_t beta, const struct settings *s)
{
    ex->state = EX_IDLE;
    ex->phi = phi;
    ex->beta = beta;
    ex->pose_known = 1;
    ex->raw = 0;
    compute_pulses(ex, s);
}

static uint16_t rate_target(const struct exec *ex)
{
    return ex->held ? 0u : (uint16_t)(ex->override_pct * 100u);
}

static void start_segment(struct exec *ex, int32_t phi1, int32_t beta1, uint16_t omega, uint16_t accel,
                          uint32_t hold_us)
{
    if (seg_setup(&ex->seg, ex->phi, ex->beta, phi1, beta1, omega, accel) != 0u) {
        /* cannot happen for checked plans; jog speeds are >= 1e-3 rad/s
         * and jogs shorter than pi: jump rather than hang */
        seg_setup(&ex->seg, phi1, beta1, phi1, beta1, omega, accel);
    }
    ex->seg_hold_us = hold_us;
    ex->t = 0;
}

void exec_move_to(struct exec *ex, int32_t phi, int32_t beta, const struct settings *s)
{
    if (ex->state == EX_IDLE)
        ex->rate = rate_target(ex);
    ex->raw = 0;
    ex->state = EX_MOVE;
    start_segment(ex, phi, beta, s->jog_omega, s->jog_accel, 0);
}

static void start_approach(struct exec *ex, const struct settings *s)
{
    ex->state = EX_APPROACH;
    ex->raw = 0;
    start_segment(ex, ex->load_phi, ex->load_beta, s->jog_omega, s->jog_accel,
                  (ex->phi == ex->load_phi && ex->beta == ex->load_beta) ? 0u : EXEC_APPROACH_SETTLE_US);
}

void exec_run(struct exec *ex, const struct plan_src *src, const struct plan_hdr *h, uint16_t count,
              const struct settings *s)
{
    ex->plan = *src;
    ex->step_count = h->step_count;
    ex->accel = h->accel;
    ex->plan_id = h->id;
    ex->load_phi = h->load_phi;
    ex->load_beta = h->load_beta;
    if (ex->state == EX_IDLE)
        ex->rate = rate_target(ex);
    ex->runs_total = count;
    ex->run_no = 1;
    ex->step = 0;
    start_approach(ex, s);
}

static void load_step(struct exec *ex)
{
    struct plan_step st;
    plan_read_step(&ex->plan, ex->step, &st);
    start_segment(ex, st.phi, st.beta, st.omega, ex->accel, (uint32_t)st.dwell * PLAN_DWELL_US);
}

void exec_raw_pulse(struct exec *ex, uint8_t channel, uint16_t half_us, const struct settings *s)
{
    int32_t psi_l, psi_r, phi, beta;
    ex->state = EX_IDLE;
    ex->raw = 1;
    ex->pulse[channel] = half_us;
    psi_l = kin_angle_of_pulse(&s->cal[HAL_PWM_LEFT], ex->pulse[HAL_PWM_LEFT]);
    psi_r = kin_angle_of_pulse(&s->cal[HAL_PWM_RIGHT], ex->pulse[HAL_PWM_RIGHT]);
    kin_pose_from_palms(psi_l, psi_r, &phi, &beta);
    ex->phi = phi;
    ex->beta = beta;
    ex->pose_known = kin_in_cone(phi, beta) && kin_palm_in_range(&s->cal[HAL_PWM_LEFT], 2 * psi_l) &&
                     kin_palm_in_range(&s->cal[HAL_PWM_RIGHT], 2 * psi_r);
}

void exec_hold(struct exec *ex)
{
    if (ex->state != EX_IDLE)
        ex->held = 1;
}

void exec_resume(struct exec *ex) { ex->held = 0; }

void exec_stop(struct exec *ex)
{
    ex->state = EX_IDLE;
    ex->held = 0;
    ex->rate = rate_target(ex);
    ex->rate_rem = 0;
}

void exec_set_override(struct exec *ex, uint8_t percent)
{
    if (percent < 1u)
        percent = 1u;
    if (percent > 100u)
        percent = 100u;
    ex->override_pct = percent;
    if (ex->state == EX_IDLE)
        ex->rate = rate_target(ex);
}

void exec_refresh(struct exec *ex, const struct settings *s) { compute_pulses(ex, s); }

static void note_event(struct exec *ex, uint8_t ev)
{
    ex->events |= ev;
    ex->ev_run = ex->run_no;
    if (ev == EXEC_EV_RUN_START) {
        ex->ev_start_ms = ex->uptime_ms;
        ex->ev_start_us = ex->uptime_us;
    } else if (ev == EXEC_EV_RUN_DONE) {
        ex->ev_done_ms = ex->uptime_ms;
        ex->ev_done_us = ex->uptime_us;
    }
}

/* Bring the rate one step closer to its target: EXEC_RATE_ONE per EXEC_RAMP_US. */
static void ramp_rate(struct exec *ex)
{
    uint16_t target = rate_target(ex);
    uint16_t step = ex->ramp_step;
    if (ex->rate < target)
        ex->rate = (uint16_t)(target - ex->rate > step ? ex->rate + step : target);
    else if (ex->rate > target)
        ex->rate = (uint16_t)(ex->rate - target > step ? ex->rate - step : target);
}

/* Advance the running plan across finished steps; returns 0 when the
 * executor left EX_RUN. */
static uint8_t advance_run(struct exec *ex, const struct settings *s)
{
    while (ex->t >= ex->seg.t_total + ex->seg_hold_us) {
        ex->t -= ex->seg.t_total + ex->seg_hold_us;
        ex->phi = ex->seg.phi0 + ex->seg.dphi;
        ex->beta = ex->seg.beta0 + ex->seg.dbeta;
        ex->step++;
        if (ex->step < ex->step_count) {
            uint32_t carry = ex->t;
            load_step(ex);
            ex->t = carry; /* steps follow each other with no gap */
            continue;
        }
        /* the plan's end: its last point, at the end of the last dwell */
        if (ex->runs_total == 0u || ex->run_no < ex->runs_total) {
            note_event(ex, EXEC_EV_RUN_DONE);
            ex->run_no++;
            ex->step = 0;
            start_approach(ex, s);
        } else {
            ex->state = EX_IDLE;
            ex->held = 0;
            note_event(ex, EXEC_EV_RUN_DONE);
        }
        return 0;
    }
    return 1;
}

void exec_tick(struct exec *ex, const struct settings *s)
{
    uint32_t dt;
    ex->uptime_ms += ex->tick_ms_part;
    ex->uptime_us = (uint16_t)(ex->uptime_us + ex->tick_us_part);
    if (ex->uptime_us >= 1000u) {
        ex->uptime_us = (uint16_t)(ex->uptime_us - 1000u);
        ex->uptime_ms++;
    }
    if (ex->state != EX_IDLE) {
        ramp_rate(ex);
        if (ex->rate == EXEC_RATE_ONE) {
            /* real time: dt = tick_us exactly, the remainder stays */
            dt = ex->tick_us;
        } else if (ex->rate == 0u) {
            dt = 0; /* held: rate_rem < EXEC_RATE_ONE stays */
        } else {
            dt = (uint32_t)ex->tick_us * ex->rate + ex->rate_rem;
            ex->rate_rem = (uint16_t)(dt % EXEC_RATE_ONE);
            dt /= EXEC_RATE_ONE;
        }
        ex->t += dt;
        switch (ex->state) {
        case EX_MOVE:
            if (ex->t >= ex->seg.t_total) {
                ex->state = EX_IDLE;
                ex->held = 0;
                note_event(ex, EXEC_EV_MOVE_DONE);
            }
            seg_point(&ex->seg, ex->t, &ex->phi, &ex->beta);
            break;
        case EX_APPROACH:
            if (ex->t >= ex->seg.t_total + ex->seg_hold_us) {
                /* the plan's t = 0, at this tick, at the loading pose */
                ex->phi = ex->load_phi;
                ex->beta = ex->load_beta;
                ex->state = EX_RUN;
                ex->step = 0;
                load_step(ex);
                note_event(ex, EXEC_EV_RUN_START);
            } else {
                seg_point(&ex->seg, ex->t, &ex->phi, &ex->beta);
            }
            break;
        case EX_RUN:
            if (advance_run(ex, s))
                seg_point(&ex->seg, ex->t, &ex->phi, &ex->beta);
            break;
        default:
            ex->state = EX_IDLE;
            break;
        }
        if (ex->state == EX_IDLE)
            ex->rate = rate_target(ex);
        ex->pose_known = 1;
        compute_pulses(ex, s);
    }
    hal_pwm_write(HAL_PWM_LEFT, ex->pulse[HAL_PWM_LEFT]);
    hal_pwm_write(HAL_PWM_RIGHT, ex->pulse[HAL_PWM_RIGHT]);
}
