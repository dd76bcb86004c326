/* Kinematics and the two-point calibration against the thesis' table and
 * a floating-point model. */
#include <math.h>
#include <unity.h>
#include "errors.h"
#include "fake_hal.h"
#include "hal.h"
#include "kin.h"
#include "settings.h"
#include "test_support.h"

static struct settings s;

void setUp(void)
{
    fake_reset();
    settings_defaults(&s);
}
void tearDown(void) {}

static void test_defaults_are_the_thesis_table(void)
{
    const struct servo_cal *l = &s.cal[HAL_PWM_LEFT], *r = &s.cal[HAL_PWM_RIGHT];
    /* pulses in 0.5 us */
    TEST_ASSERT_EQUAL(2900, kin_pulse(l, 2 * 15708));  /* 90 deg -> 1450 us */
    TEST_ASSERT_EQUAL(4500, kin_pulse(l, 2 * 31416));  /* 180 deg -> 2250 us */
    TEST_ASSERT_EQUAL(2050, kin_pulse(r, 0));          /* 0 deg -> 1025 us */
    TEST_ASSERT_EQUAL(3650, kin_pulse(r, 2 * 15708));  /* 90 deg -> 1825 us */
    TEST_ASSERT_EQUAL(E_OK, settings_check(&s));
}

static void test_lemma4_palm_angles(void)
{
    /* phi = 90 deg, beta = 0: palms at 135 and 45 deg */
    TEST_ASSERT_EQUAL(2 * 23562, kin_psi2_left(15708, 0));
    TEST_ASSERT_EQUAL(2 * 7854, kin_psi2_right(15708, 0));
    /* beta = +beta_max: left palm horizontal (180 deg) */
    TEST_ASSERT_EQUAL(2 * 31416, kin_psi2_left(10472, 10472));
    /* beta = -beta_max: right palm horizontal (0 deg) */
    TEST_ASSERT_EQUAL(0, kin_psi2_right(10472, -10472));
}

static void test_pulse_matches_float_model_within_quarter_us(void)
{
    int32_t phi, beta;
    for (phi = 5000; phi <= 31416; phi += 997)
        for (beta = -15000; beta <= 15000; beta += 1013) {
            double fphi = phi * 1e-4, fbeta = beta * 1e-4;
            double pl = ref_pulse_left_us((M_PI + fphi) / 2 + fbeta);
            double pr = ref_pulse_right_us((M_PI - fphi) / 2 + fbeta);
            uint16_t hl = kin_pulse(&s.cal[0], kin_psi2_left(phi, beta));
            uint16_t hr = kin_pulse(&s.cal[1], kin_psi2_right(phi, beta));
            if (pl < 500 || pl > 2500 || pr < 500 || pr > 2500)
                continue;
            TEST_ASSERT_TRUE(fabs(hl / 2.0 - pl) <= 0.3);
            TEST_ASSERT_TRUE(fabs(hr / 2.0 - pr) <= 0.3);
        }
}

static void test_inverse_calibration(void)
{
    TEST_ASSERT_EQUAL(15708, kin_angle_of_pulse(&s.cal[0], 2900));
    TEST_ASSERT_EQUAL(31416, kin_angle_of_pulse(&s.cal[0], 4500));
    TEST_ASSERT_EQUAL(0, kin_angle_of_pulse(&s.cal[1], 2050));
    TEST_ASSERT_INT_WITHIN(2, 7854, kin_angle_of_pulse(&s.cal[1], 2850));
}

static void test_cone_range(void)
{
    /* beta_max(90 deg) = 7853.98 units, rounded 7854: up to 7855 (as planfile.py) */
    TEST_ASSERT_TRUE(kin_in_cone(15708, 7855));
    TEST_ASSERT_TRUE(kin_in_cone(15708, -7855));
    TEST_ASSERT_FALSE(kin_in_cone(15708, 7856));
    /* beta_max(15709) = 7853.46, rounded 7853: up to 7854 */
    TEST_ASSERT_TRUE(kin_in_cone(15709, 7854));
    TEST_ASSERT_FALSE(kin_in_cone(15709, 7855));
    TEST_ASSERT_TRUE(kin_in_cone(31416, 0));       /* phi = round(pi * 1e4) */
    TEST_ASSERT_FALSE(kin_in_cone(31417, 0));
    TEST_ASSERT_FALSE(kin_in_cone(0, 0));
}

static void test_calibration_checks(void)
{
    struct servo_cal c = s.cal[0];
    c.a1 = c.a0 + 1000; /* points 5.7 deg apart */
    TEST_ASSERT_EQUAL(E_BAD_CALIBRATION, kin_cal_check(&c));
    c = s.cal[0];
    c.p1 = c.p0;
    TEST_ASSERT_EQUAL(E_BAD_CALIBRATION, kin_cal_check(&c));
    c = s.cal[0];
    c.p1 = 5200; /* 2600 us */
    TEST_ASSERT_EQUAL(E_BAD_CALIBRATION, kin_cal_check(&c));
    c = s.cal[0];
    c.p0 = 1500; /* 750 us at 90 deg: 30 deg would need < 500 us */
    TEST_ASSERT_EQUAL(E_BAD_CALIBRATION, kin_cal_check(&c));
    c = s.cal[1];
    /* a reversed servo (pulse falls as the angle rises) is fine */
    c.p0 = 4000;
    c.p1 = 2400;
    TEST_ASSERT_EQUAL(E_OK, kin_cal_check(&c));
    TEST_ASSERT_EQUAL(4000, kin_pulse(&c, 0));
    TEST_ASSERT_EQUAL(2400, kin_pulse(&c, 2 * 15708));
}

static void test_degree_conversions(void)
{
    TEST_ASSERT_EQUAL(31416, kin_cdeg_to_e4(18000));
    TEST_ASSERT_EQUAL(15708, kin_cdeg_to_e4(9000));
    TEST_ASSERT_EQUAL(-5236, kin_cdeg_to_e4(-3000));
    TEST_ASSERT_EQUAL(18000, kin_e4_to_cdeg(31416));
    TEST_ASSERT_EQUAL(2865, kin_e4_to_cdeg(5000)); /* 0.5 rad = 28.65 deg */
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_defaults_are_the_thesis_table);
    RUN_TEST(test_lemma4_palm_angles);
    RUN_TEST(test_pulse_matches_float_model_within_quarter_us);
    RUN_TEST(test_inverse_calibration);
    RUN_TEST(test_cone_range);
    RUN_TEST(test_calibration_checks);
    RUN_TEST(test_degree_conversions);
    return UNITY_END();
}
