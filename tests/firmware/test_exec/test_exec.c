/* The executor against the double-precision model of the documented
 * motion profile, tick by tick: every pulse within +-1 us (the tolerance of
 * docs/firmware.md, "Tests"), at 50 Hz and 500 Hz; speed override, hold/resume, stop,
 * repeated runs, jog. */
#include <math.h>
#include <stdio.h>
#include <unity.h>
#include "errors.h"
#include "exec.h"
#include "fake_hal.h"
#include "hal.h"
#include "kin.h"
#include "plan.h"
#include "settings.h"
#include "test_support.h"

static struct settings s;
static struct exec ex;
static struct pb p;
static struct plan_hdr h;
static struct plan_src src;
static struct ref_plan rp;

void setUp(void)
{
    fake_reset();
    settings_defaults(&s);
    pb_sample(&p);
}
void tearDown(void) {}

static void prepare(uint16_t hz)
{
    s.tick_hz = hz;
    exec_init(&ex, hz);
    src.ram = p.buf;
    src.base = 0;
    src.len = p.len;
    TEST_ASSERT_EQUAL(E_OK, plan_decode(&src, &h));
    TEST_ASSERT_EQUAL(E_OK, plan_check_limits(&src, &h, &s));
    ref_from_bytes(p.buf, &rp);
}

/* Tick until the plan's t = 0 (the RUN_START tick); returns the ticks it took. */
static long start_run(uint16_t count)
{
    long n = 0;
    exec_run(&ex, &src, &h, count, &s);
    while (ex.state != EX_RUN) {
        exec_tick(&ex, &s);
        TEST_ASSERT_TRUE(++n < 100000);
    }
    TEST_ASSERT_TRUE(ex.events & EXEC_EV_RUN_START);
    ex.events = 0;
    return n;
}

/* |pulse - model| in us at plan time t, for the outputs just written */
static double pulse_error(double t)
{
    double phi, beta, el, er;
    ref_point(&rp, t, &phi, &beta);
    el = fabs(fake.pwm[HAL_PWM_LEFT] / 2.0 - ref_pulse_left_us((M_PI + phi) / 2 + beta));
    er = fabs(fake.pwm[HAL_PWM_RIGHT] / 2.0 - ref_pulse_right_us((M_PI - phi) / 2 + beta));
    return el > er ? el : er;
}

/* Follow a whole run tick by tick; time_scale < 1 for a speed override. */
static double follow(uint16_t hz, double time_scale)
{
    long k = 0;
    double worst = 0;
    double total = ref_duration(&rp);
    for (;;) {
        double e = pulse_error(k * time_scale / hz);
        if (e > worst)
            worst = e;
        if (ex.state == EX_IDLE)
            break;
        exec_tick(&ex, &s);
        k++;
        TEST_ASSERT_TRUE(k < 10000000L);
    }
    /* the run ends on the first tick at or after the end of the last dwell */
    TEST_ASSERT_INT_WITHIN(1, (long)ceil(total * hz / time_scale - 1e-6), k);
    return worst;
}

static void check_rate(uint16_t hz)
{
    double worst;
    char msg[80];
    prepare(hz);
    exec_jump(&ex, h.load_phi, h.load_beta, &s);
    TEST_ASSERT_EQUAL(0, start_run(1) > 1); /* at the loading pose: no approach */
    worst = follow(hz, 1.0);
    snprintf(msg, sizeof msg, "worst pulse error %.3f us at %u Hz", worst, hz);
    TEST_MESSAGE(msg);
    TEST_ASSERT_TRUE_MESSAGE(worst <= 1.0, msg);
}

static void test_sample_plan_within_1us_at_50hz(void) { check_rate(50); }
static void test_sample_plan_within_1us_at_500hz(void) { check_rate(500); }
static void test_sample_plan_within_1us_at_125hz(void) { check_rate(125); }

static void test_approach_then_exact_timeline(void)
{
    prepare(50);
    exec_jump(&ex, 20000, 2000, &s);
    TEST_ASSERT_TRUE(start_run(1) > 10);
    /* the RUN_START tick outputs the loading pose */
    TEST_ASSERT_TRUE(pulse_error(0) <= 1.0);
    TEST_ASSERT_TRUE(follow(50, 1.0) <= 1.0);
}

static void test_speed_override_slows_the_same_path(void)
{
    prepare(50);
    exec_jump(&ex, h.load_phi, h.load_beta, &s);
    exec_set_override(&ex, 50);
    start_run(1);
    TEST_ASSERT_TRUE(follow(50, 0.5) <= 1.0);
    exec_set_override(&ex, 150); /* cannot speed up */
    TEST_ASSERT_EQUAL(100, ex.override_pct);
}

static void test_hold_decelerates_and_resume_continues(void)
{
    int i;
    uint16_t l0, r0;
    prepare(50);
    exec_jump(&ex, h.load_phi, h.load_beta, &s);
    start_run(1);
    for (i = 0; i < 40; i++)
        exec_tick(&ex, &s);
    exec_hold(&ex);
    for (i = 0; i < 13; i++) /* 250 ms ramp = 12.5 ticks */
        exec_tick(&ex, &s);
    TEST_ASSERT_EQUAL(0, ex.rate);
    l0 = fake.pwm[0];
    r0 = fake.pwm[1];
    for (i = 0; i < 100; i++) {
        exec_tick(&ex, &s);
        TEST_ASSERT_EQUAL(l0, fake.pwm[0]);
        TEST_ASSERT_EQUAL(r0, fake.pwm[1]);
    }
    TEST_ASSERT_EQUAL(EX_RUN, ex.state);
    exec_resume(&ex);
    for (i = 0; i < 100000 && ex.state != EX_IDLE; i++)
        exec_tick(&ex, &s);
    TEST_ASSERT_EQUAL(EX_IDLE, ex.state);
    /* ends at the plan's last point */
    TEST_ASSERT_EQUAL(15708, ex.phi);
    TEST_ASSERT_EQUAL(0, ex.beta);
}

static void test_stop_holds_the_pose(void)
{
    int i;
    int32_t phi, beta;
    prepare(50);
    exec_jump(&ex, h.load_phi, h.load_beta, &s);
    start_run(1);
    for (i = 0; i < 60; i++)
        exec_tick(&ex, &s);
    exec_stop(&ex);
    phi = ex.phi;
    beta = ex.beta;
    for (i = 0; i < 50; i++)
        exec_tick(&ex, &s);
    TEST_ASSERT_EQUAL(EX_IDLE, ex.state);
    TEST_ASSERT_EQUAL(phi, ex.phi);
    TEST_ASSERT_EQUAL(beta, ex.beta);
}

static void test_two_runs(void)
{
    int starts = 0, dones = 0;
    long i;
    prepare(50);
    exec_jump(&ex, h.load_phi, h.load_beta, &s);
    exec_run(&ex, &src, &h, 2, &s);
    for (i = 0; i < 200000 && (ex.state != EX_IDLE || i == 0); i++) {
        exec_tick(&ex, &s);
        if (ex.events & EXEC_EV_RUN_START)
            starts++;
        if (ex.events & EXEC_EV_RUN_DONE)
            dones++;
        ex.events = 0;
    }
    TEST_ASSERT_EQUAL(2, starts);
    TEST_ASSERT_EQUAL(2, dones);
    TEST_ASSERT_EQUAL(2, ex.run_no);
}

static void test_palm_speed_never_exceeds_the_step_limit(void)
{
    /* the faster palm moves at <= omega: check tick to tick at 500 Hz */
    int32_t lp, rp2, lq, rq;
    double vmax = 0;
    prepare(500);
    exec_jump(&ex, h.load_phi, h.load_beta, &s);
    start_run(1);
    lp = kin_psi2_left(ex.phi, ex.beta);
    rp2 = kin_psi2_right(ex.phi, ex.beta);
    while (ex.state != EX_IDLE) {
        double v;
        exec_tick(&ex, &s);
        exec_sync_pose(&ex); /* the tick computes only the pulses; fw_poll does this */
        lq = kin_psi2_left(ex.phi, ex.beta);
        rq = kin_psi2_right(ex.phi, ex.beta);
        v = fmax(fabs((double)(lq - lp)), fabs((double)(rq - rp2))) * 0.5e-4 * 500; /* rad/s */
        if (v > vmax)
            vmax = v;
        lp = lq;
        rp2 = rq;
    }
    /* the fastest step of the sample plan is 1 rad/s; 2 units of rounding per tick */
    TEST_ASSERT_TRUE(vmax <= 1.0 + 2e-4 * 500);
}

static void test_jog_reaches_target_at_jog_speed(void)
{
    int i;
    prepare(50);
    exec_jump(&ex, 15708, 0, &s);
    exec_move_to(&ex, 20000, 3000, &s);
    for (i = 0; i < 10000 && ex.state != EX_IDLE; i++)
        exec_tick(&ex, &s);
    TEST_ASSERT_EQUAL(EX_IDLE, ex.state);
    TEST_ASSERT_EQUAL(20000, ex.phi);
    TEST_ASSERT_EQUAL(3000, ex.beta);
    TEST_ASSERT_TRUE(ex.events & EXEC_EV_MOVE_DONE);
    /* D = max(|2146 + 3000|, |-2146 + 3000|) = 5146 units at 1 rad/s, 4 rad/s^2: 0.765 s = 39 ticks */
    TEST_ASSERT_INT_WITHIN(1, 39, i);
}

static void test_raw_pulse_and_inverse_pose(void)
{
    prepare(50);
    exec_jump(&ex, 15708, 0, &s);
    exec_raw_pulse(&ex, HAL_PWM_LEFT, 4500, &s); /* left palm to 180 deg */
    exec_tick(&ex, &s);
    TEST_ASSERT_EQUAL(4500, fake.pwm[0]);
    TEST_ASSERT_TRUE(ex.raw);
    TEST_ASSERT_TRUE(ex.pose_known);
    TEST_ASSERT_INT_WITHIN(2, 31416 - 7854, ex.phi); /* 180 - 45 deg */
    exec_raw_pulse(&ex, HAL_PWM_RIGHT, 1000, &s);   /* right palm below 0 deg: unknown pose */
    TEST_ASSERT_FALSE(ex.pose_known);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_sample_plan_within_1us_at_50hz);
    RUN_TEST(test_sample_plan_within_1us_at_500hz);
    RUN_TEST(test_sample_plan_within_1us_at_125hz);
    RUN_TEST(test_approach_then_exact_timeline);
    RUN_TEST(test_speed_override_slows_the_same_path);
    RUN_TEST(test_hold_decelerates_and_resume_continues);
    RUN_TEST(test_stop_holds_the_pose);
    RUN_TEST(test_two_runs);
    RUN_TEST(test_palm_speed_never_exceeds_the_step_limit);
    RUN_TEST(test_jog_reaches_target_at_jog_speed);
    RUN_TEST(test_raw_pulse_and_inverse_pose);
    return UNITY_END();
}
