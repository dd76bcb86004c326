/* The slip test (`slip left|right [rad/s]`, docs/console.md): from a level
 * palm the firmware tilts it slowly, the next byte stops it where it is and
 * the reply gives the tilt; it keeps within the travel and never closes the
 * cone below phi_min against the other palm. Driven byte by byte, as a
 * terminal would, with the fake board; angles checked against the pulses
 * themselves through the thesis' nominal table (test_support). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unity.h>
#include "errors.h"
#include "fake_hal.h"
#include "fw.h"
#include "hal.h"
#include "test_support.h"

static struct fw fw;

static void feed(const char *s)
{
    while (*s) {
        fw_rx_byte(&fw, (uint8_t)*s++);
        fw_poll(&fw);
    }
}

static const char *cmd(const char *line)
{
    feed(line);
    feed("\n");
    return fake_take_output();
}

static void ticks(int n)
{
    while (n--) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
}

static void settle(void)
{
    int i;
    for (i = 0; i < 200000 && fw_busy(&fw); i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
}

/* a power cycle, then `home` settled */
static void boot(void)
{
    fake_power_cycle();
    fw_init(&fw);
    cmd("home");
    settle();
    fake_clear_output();
}

/* both palms level (phi 180 deg, beta 0): where a slip test starts */
static void level(void)
{
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("jog phi 180 beta 0"));
    settle();
    fake_clear_output();
}

void setUp(void)
{
    fake_reset();
    boot();
}
void tearDown(void) {}

/* the palm angles (deg) the pulses give through the nominal table */
static double left_deg(void) { return 90.0 + (fake.pwm[HAL_PWM_LEFT] / 2.0 - 1450.0) * 90.0 / 800.0; }
static double right_deg(void) { return (fake.pwm[HAL_PWM_RIGHT] / 2.0 - 1025.0) * 90.0 / 800.0; }

/* theta from "[slip <palm> theta:<deg>]" (or " end theta:"), the message first in r */
static double theta_of(const char *r, const char *palm, int end)
{
    char want[40];
    const char *p;
    snprintf(want, sizeof want, "[slip %s%s theta:", palm, end ? " end" : "");
    p = strstr(r, want);
    TEST_ASSERT_NOT_NULL_MESSAGE(p, r);
    TEST_ASSERT_EQUAL_MESSAGE(0, (int)(p - r), r); /* the first line */
    return atof(p + strlen(want));
}

#define ASSERT_ERROR(code, reply)                                                              \
    do {                                                                                       \
        char want_[16];                                                                        \
        snprintf(want_, sizeof want_, "error:%d ", (code));                                    \
        TEST_ASSERT_TRUE_MESSAGE(strncmp((reply), want_, strlen(want_)) == 0, (reply));        \
    } while (0)

static void assert_within_deg(double tol, double want, double got, const char *what)
{
    char msg[96];
    snprintf(msg, sizeof msg, "%s: want %.4f deg, got %.4f", what, want, got);
    TEST_ASSERT_TRUE_MESSAGE(got >= want - tol && got <= want + tol, msg);
}

static void test_a_key_stops_the_tilt_and_reports_its_angle(void)
{
    const char *r;
    uint16_t right = 0;
    double theta;
    level();
    right = fake.pwm[HAL_PWM_RIGHT];
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("slip left"));
    ticks(50 * 10); /* 10 s at 50 Hz */
    /* at FW_SLIP_OMEGA (0.02 rad/s: 1.146 deg/s) less the 5 ms ramp of jog_accel */
    assert_within_deg(0.03, 10 * 0.02 * 180.0 / M_PI, 180.0 - left_deg(), "the tilt after 10 s");
    TEST_ASSERT_EQUAL(right, fake.pwm[HAL_PWM_RIGHT]); /* the other palm held */
    TEST_ASSERT_TRUE(fw_busy(&fw));
    /* any byte is the key: stopped there, the angle reported */
    feed("x");
    r = fake_take_output();
    theta = theta_of(r, "left", 0);
    TEST_ASSERT_FALSE(fw_busy(&fw));
    assert_within_deg(0.06, 180.0 - left_deg(), theta, "reported vs the pulse");
    assert_within_deg(0.06, 11.46, theta, "reported");
    /* the palm stays where the key stopped it; the byte was no command */
    {
        uint16_t p = fake.pwm[HAL_PWM_LEFT];
        ticks(100);
        TEST_ASSERT_EQUAL(p, fake.pwm[HAL_PWM_LEFT]);
    }
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd(""));
    r = cmd("status");
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "<Idle|"), r);
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "|right:0.00,1025.0|"), r); /* the other palm exactly level */
    /* and the palm goes back level with a jog */
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("jog left 180"));
    settle();
    TEST_ASSERT_EQUAL_STRING("[jog done]\r\n", fake_take_output());
}

static void test_the_tilt_ends_at_60_deg_with_no_key(void)
{
    const char *r;
    level();
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("slip right 0.1"));
    settle();
    r = fake_take_output();
    /* phi 180 - phi_min leaves room for more: the cap, 60 deg */
    assert_within_deg(0.01, 60.0, theta_of(r, "right", 1), "the end");
    assert_within_deg(0.06, 60.0, right_deg(), "the right palm");
    assert_within_deg(0.06, 180.0, left_deg(), "the left palm");
    TEST_ASSERT_NULL_MESSAGE(strstr(r, "[jog done]"), r);
    /* a jog after it says [jog done] again */
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("jog right 0"));
    settle();
    TEST_ASSERT_EQUAL_STRING("[jog done]\r\n", fake_take_output());
}

static void test_speed_argument(void)
{
    level();
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("slip right 0.1"));
    ticks(50 * 2);
    /* less the 25 ms ramp (0.07 deg) and at most a tick */
    assert_within_deg(0.12, 2 * 0.1 * 180.0 / M_PI - 0.07, right_deg(), "2 s at 0.1 rad/s");
    feed(" ");
    theta_of(fake_take_output(), "right", 0);
}

/* the other palm's clearance: the cone never closes below phi_min, tick by tick */
static void test_never_closes_on_the_other_palm(void)
{
    const char *r;
    double min_phi = 360.0;
    int i;
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("jog phi 80 beta 50")); /* left 180, right 100 */
    settle();
    fake_clear_output();
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("slip left 0.1"));
    for (i = 0; i < 200000 && fw_busy(&fw); i++) {
        double phi;
        fw_tick(&fw);
        fw_poll(&fw);
        phi = left_deg() - right_deg();
        if (phi < min_phi)
            min_phi = phi;
    }
    r = fake_take_output();
    /* 80 - 28.65 (phi_min 0.5 rad), to an even 1e-4 rad */
    assert_within_deg(0.02, 80.0 - 28.648, theta_of(r, "left", 1), "the end");
    TEST_ASSERT_TRUE_MESSAGE(min_phi >= 28.648 - 0.06, r);
    TEST_ASSERT_NOT_NULL(strstr(cmd("status"), "phi:28.6"));
}

/* the tilting palm's own travel */
static void test_stays_inside_the_travel(void)
{
    const char *r;
    TEST_ASSERT_EQUAL_STRING("left_min 150.00 deg\r\nok\r\n", cmd("set left_min 150"));
    level();
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("slip left 0.1"));
    settle();
    r = fake_take_output();
    assert_within_deg(0.07, 30.0, theta_of(r, "left", 1), "the end");
    TEST_ASSERT_TRUE(left_deg() >= 150.0 - 0.06);
    TEST_ASSERT_EQUAL_STRING("right_max 20.00 deg\r\nok\r\n", cmd("set right_max 20"));
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("jog left 180"));
    settle();
    fake_clear_output();
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("slip right 0.1"));
    settle();
    assert_within_deg(0.07, 20.0, theta_of(fake_take_output(), "right", 1), "the right end");
    TEST_ASSERT_TRUE(right_deg() <= 20.0 + 0.06);
}

static void test_refusals(void)
{
    /* after home the palms are at 135 and 45 deg: not level */
    ASSERT_ERROR(E_NOT_LEVEL, cmd("slip left"));
    ASSERT_ERROR(E_NOT_LEVEL, cmd("slip right"));
    TEST_ASSERT_EQUAL_STRING("error:14 palm not horizontal: jog it level first\r\n", cmd("slip right"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("slip"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("slip up"));
    level();
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("slip left 0"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("slip left 0.2")); /* above FW_SLIP_OMEGA_MAX */
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("slip left fast"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("slip left 0.1 0.1"));
    /* busy: a jog under way */
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("jog left 170"));
    ASSERT_ERROR(E_BUSY, cmd("slip right"));
    settle();
    fake_clear_output();
    /* outputs off after a power cycle */
    fake_power_cycle();
    fw_init(&fw);
    fake_clear_output();
    ASSERT_ERROR(E_POSE_UNKNOWN, cmd("slip left"));
}

static void test_no_room_to_tilt(void)
{
    /* right palm 150 deg (its travel's end), left 180: phi 30 deg, 1.35 deg above phi_min */
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("jog phi 30 beta 75"));
    settle();
    fake_clear_output();
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("slip left 0.1"));
    settle();
    assert_within_deg(0.02, 30.0 - 28.648, theta_of(fake_take_output(), "left", 1), "the end");
    TEST_ASSERT_TRUE(left_deg() - right_deg() >= 28.648 - 0.06);
    /* now at phi_min: nothing left to tilt (after levelling the left palm again) */
    TEST_ASSERT_EQUAL_STRING("phi_min 30.00 deg\r\nok\r\n", cmd("set phi_min 30"));
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("jog phi 30 beta 75"));
    settle();
    fake_clear_output();
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("slip left"));
}

static void test_alarm_refuses_it(void)
{
    level();
    fake.reset_cause = FW_RESET_WATCHDOG;
    fw_init(&fw);
    fake_clear_output();
    ASSERT_ERROR(E_ALARM, cmd("slip left"));
}

/* `?` reports on request and does not stop it; `!` holds it, a key then
 * stops it; Ctrl-X stops it with no result, and a later jog is a jog */
static void test_realtime_characters_during_a_slip(void)
{
    const char *r;
    double theta;
    level();
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("slip left 0.1"));
    ticks(25);
    feed("?");
    r = fake_take_output();
    TEST_ASSERT_EQUAL_MESSAGE(0, strncmp(r, "<Jog|", 5), r);
    TEST_ASSERT_TRUE(fw_busy(&fw));
    feed("!");
    ticks(50);
    feed("?");
    r = fake_take_output();
    TEST_ASSERT_EQUAL_MESSAGE(0, strncmp(r, "<Hold|", 6), r);
    TEST_ASSERT_TRUE(fw_busy(&fw)); /* held, not over */
    feed("\n");
    theta_of(fake_take_output(), "left", 0);
    TEST_ASSERT_FALSE(fw_busy(&fw));
    feed("~");
    fake_clear_output();
    level();
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("slip left 0.1"));
    ticks(25);
    fw_rx_byte(&fw, 0x18);
    fw_poll(&fw);
    r = fake_take_output();
    TEST_ASSERT_NULL_MESSAGE(strstr(r, "[slip"), r);
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "reset:ctrl-x"), r);
    TEST_ASSERT_FALSE(fw_busy(&fw));
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("jog phi 180 beta 0"));
    settle();
    TEST_ASSERT_EQUAL_STRING("[jog done]\r\n", fake_take_output());
    /* a line sent during a slip is not a command: its first byte is the key */
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("slip left 0.1"));
    ticks(25);
    r = cmd("set phi_min 40");
    theta = theta_of(r, "left", 0);
    TEST_ASSERT_TRUE(theta > 0.0);
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "error:1 unknown command"), r);
    TEST_ASSERT_NOT_NULL(strstr(cmd("set"), "phi_min 28.65 deg"));
}

static void test_help_lists_it(void)
{
    TEST_ASSERT_NOT_NULL(strstr(cmd("help"), "slip left|right [rad/s]"));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_a_key_stops_the_tilt_and_reports_its_angle);
    RUN_TEST(test_the_tilt_ends_at_60_deg_with_no_key);
    RUN_TEST(test_speed_argument);
    RUN_TEST(test_never_closes_on_the_other_palm);
    RUN_TEST(test_stays_inside_the_travel);
    RUN_TEST(test_refusals);
    RUN_TEST(test_no_room_to_tilt);
    RUN_TEST(test_alarm_refuses_it);
    RUN_TEST(test_realtime_characters_during_a_slip);
    RUN_TEST(test_help_lists_it);
    return UNITY_END();
}
