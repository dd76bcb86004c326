/* The fixed-point motion profile against the double-precision model of
 * docs/plan-format.md, on random segments. */
#include <math.h>
#include <stdlib.h>
#include <unity.h>
#include "fake_hal.h"
#include "motion.h"
#include "test_support.h"

void setUp(void) { fake_reset(); }
void tearDown(void) {}

static uint32_t rng = 12345u;
static uint32_t rnd(void)
{
    rng = rng * 1103515245u + 12345u;
    return (rng >> 8) & 0xFFFFFFu;
}

static void test_frac_q16(void)
{
    TEST_ASSERT_EQUAL(32768u, frac_q16(1, 2));
    TEST_ASSERT_EQUAL(0u, frac_q16(0, 7));
    TEST_ASSERT_EQUAL(65536u, frac_q16(7, 7));
    TEST_ASSERT_EQUAL(21845u, frac_q16(700000000u, 2100000000u));
    TEST_ASSERT_EQUAL((uint32_t)((uint64_t)123456789u * 65536u / 2000000000u), frac_q16(123456789u, 2000000000u));
}

static void test_isqrt(void)
{
    TEST_ASSERT_EQUAL(0u, isqrt64(0));
    TEST_ASSERT_EQUAL(1u, isqrt64(1));
    TEST_ASSERT_EQUAL(1u, isqrt64(2));
    TEST_ASSERT_EQUAL(2u, isqrt64(3)); /* rounded: sqrt(3) = 1.73 */
    TEST_ASSERT_EQUAL(1000000u, isqrt64(UINT64_C(1000000000000)));
    TEST_ASSERT_EQUAL(3037000500u, isqrt64(UINT64_C(9223372036854775807)));
}

static double ref_s_over_d(double d, double v, double a, double t, double *T_out)
{
    double T, ta;
    if (d >= v * v / a) {
        T = d / v + v / a;
        ta = v / a;
    } else {
        T = 2 * sqrt(d / a);
        ta = T / 2;
    }
    *T_out = T;
    if (t >= T)
        return 1;
    if (t < ta)
        return a * t * t / 2 / d;
    if (t < T - ta)
        return (a * ta * ta / 2 + v * (t - ta)) / d;
    return (d - a * (T - t) * (T - t) / 2) / d;
}

static void test_profile_matches_model_on_random_segments(void)
{
    int k;
    for (k = 0; k < 3000; k++) {
        struct seg g;
        int32_t phi0 = 5000 + (int32_t)(rnd() % 26000), phi1 = 5000 + (int32_t)(rnd() % 26000);
        int32_t beta0 = (int32_t)(rnd() % 20000) - 10000, beta1 = (int32_t)(rnd() % 20000) - 10000;
        uint16_t omega = (uint16_t)(50 + rnd() % 5000), accel = (uint16_t)(100 + rnd() % 60000);
        double d, T;
        int i;
        if (k % 50 == 0)
            phi1 = phi0, beta1 = beta0 + (int32_t)(k % 3); /* zero and tiny segments */
        d = seg_length2(phi1 - phi0, beta1 - beta0) * 0.5e-4;
        TEST_ASSERT_EQUAL(0, seg_setup(&g, phi0, beta0, phi1, beta1, omega, accel));
        if (d == 0) {
            TEST_ASSERT_EQUAL(0u, g.t_total);
            continue;
        }
        ref_s_over_d(d, omega * 1e-3, accel * 1e-3, 0, &T);
        TEST_ASSERT_INT_WITHIN(2, (int64_t)llround(T * 1e6), g.t_total);
        for (i = 0; i <= 40; i++) {
            double t = T * i / 40.0;
            double u = ref_s_over_d(d, omega * 1e-3, accel * 1e-3, t, &T);
            int32_t phi, beta;
            seg_point(&g, (uint32_t)llround(t * 1e6), &phi, &beta);
            /* 3 units of 1e-4 rad = 0.15 us of pulse */
            TEST_ASSERT_INT_WITHIN(3, (int64_t)llround(phi0 + u * (phi1 - phi0)), phi);
            TEST_ASSERT_INT_WITHIN(3, (int64_t)llround(beta0 + u * (beta1 - beta0)), beta);
        }
    }
}

static void test_fraction_is_monotonic_and_ends_exactly(void)
{
    struct seg g;
    uint32_t t, last = 0;
    seg_setup(&g, 10000, 0, 20000, 3000, 500, 2000);
    for (t = 0; t <= g.t_total + 20000u; t += 997u) {
        uint32_t u = seg_fraction(&g, t);
        TEST_ASSERT_TRUE(u >= last);
        TEST_ASSERT_TRUE(u <= 65536u);
        last = u;
    }
    TEST_ASSERT_EQUAL(65536u, seg_fraction(&g, g.t_total));
}

static void test_too_slow_segment_is_refused(void)
{
    struct seg g;
    /* 2.6 rad of palm travel at 1e-3 rad/s: 43 minutes */
    TEST_ASSERT_EQUAL(1, seg_setup(&g, 5000, -13000, 5000, 13000, 1, 1000));
    /* 1.3 rad at the same speed: 22 minutes, accepted */
    TEST_ASSERT_EQUAL(0, seg_setup(&g, 31416, 0, 5000, 0, 1, 1000));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_frac_q16);
    RUN_TEST(test_isqrt);
    RUN_TEST(test_profile_matches_model_on_random_segments);
    RUN_TEST(test_fraction_is_monotonic_and_ends_exactly);
    RUN_TEST(test_too_slow_segment_is_refused);
    return UNITY_END();
}
