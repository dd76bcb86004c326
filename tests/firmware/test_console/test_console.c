/* The line console (docs/console.md), driven byte by byte as a terminal
 * would, with the fake board. */
#include <stdio.h>
#include <string.h>
#include <unity.h>
#include "errors.h"
#include "fake_hal.h"
#include "fw.h"
#include "test_support.h"

static struct fw fw;

static void boot(void)
{
    fake_power_cycle();
    fw_init(&fw);
    fake_clear_output();
}

void setUp(void)
{
    fake_reset();
    boot();
}
void tearDown(void) {}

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
    for (i = 0; i < 100000 && fw_busy(&fw); i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
}

static int ends_with(const char *s, const char *tail)
{
    size_t a = strlen(s), b = strlen(tail);
    return a >= b && strcmp(s + a - b, tail) == 0;
}

#define ASSERT_OK(reply) TEST_ASSERT_TRUE_MESSAGE(ends_with((reply), "ok\r\n"), (reply))
#define ASSERT_ERROR(code, reply)                                                              \
    do {                                                                                       \
        char want_[16];                                                                        \
        snprintf(want_, sizeof want_, "error:%d ", (code));                                    \
        TEST_ASSERT_TRUE_MESSAGE(strncmp((reply), want_, strlen(want_)) == 0, (reply));        \
    } while (0)

static void test_banner_on_boot(void)
{
    fake_power_cycle();
    fw_init(&fw);
    TEST_ASSERT_EQUAL_STRING("palmorient " FW_VERSION " ['help' for help]\r\n", fake_take_output());
}

static void test_empty_line_and_unknown_command(void)
{
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd(""));
    TEST_ASSERT_EQUAL_STRING("error:1 unknown command\r\n", cmd("frobnicate"));
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd("   "));
}

static void test_help_lists_commands(void)
{
    const char *r = cmd("help");
    TEST_ASSERT_NOT_NULL(strstr(r, "jog"));
    TEST_ASSERT_NOT_NULL(strstr(r, "upload"));
    ASSERT_OK(r);
}

static void test_status_format(void)
{
    TEST_ASSERT_EQUAL_STRING(
        "<Idle|phi:90.00|beta:0.00|left:135.00,1850.0|right:45.00,1425.0|plan:none|step:0/0|run:0/0|speed:100>\r\nok\r\n",
        cmd("status"));
    TEST_ASSERT_EQUAL(0, strncmp(cmd("STATUS"), "<Idle|", 6)); /* commands ignore case */
}

static void test_jog_absolute_relative_and_limits(void)
{
    const char *r;
    ASSERT_OK(cmd("jog left 120"));
    r = cmd("jog left 100");
    ASSERT_ERROR(E_BUSY, r);
    settle();
    r = cmd("status");
    TEST_ASSERT_NOT_NULL(strstr(r, "left:120.00"));
    TEST_ASSERT_NOT_NULL(strstr(r, "right:45.00"));
    ASSERT_OK(cmd("jog rel right 10"));
    settle();
    TEST_ASSERT_NOT_NULL(strstr(cmd("status"), "right:55.00"));
    ASSERT_OK(cmd("jog phi 60 beta 10"));
    settle();
    r = cmd("?");
    TEST_ASSERT_NOT_NULL(strstr(cmd("status"), "phi:60.00|beta:10.00"));
    ASSERT_OK(cmd("jog rel beta -5"));
    settle();
    TEST_ASSERT_NOT_NULL(strstr(cmd("status"), "beta:5.00"));
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("jog left 20"));    /* left travel starts at 30 */
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("jog phi 20"));     /* phi_min 28.65 deg */
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("jog beta 80"));    /* outside the cone */
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("jog left"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("jog left ninety"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("jog up 3"));
    (void)r;
}

static void test_two_point_calibration_survives_power_cycle(void)
{
    /* the thesis' method: drive the left palm to 90 deg by hand (pulse),
     * record it; then 180 deg */
    ASSERT_OK(cmd("pulse left 1462.5"));
    TEST_ASSERT_NOT_NULL(strstr(cmd("status"), "<Raw|"));
    ASSERT_OK(cmd("cal left 90"));
    ASSERT_OK(cmd("pulse left 2240"));
    ASSERT_OK(cmd("cal left 180"));
    ASSERT_OK(cmd("pulse right 1030"));
    ASSERT_OK(cmd("cal right 0"));
    ASSERT_OK(cmd("pulse right 1818"));
    ASSERT_OK(cmd("cal right 90"));
    TEST_ASSERT_NOT_NULL(strstr(cmd("cal show"), "cal left: 90.00 deg = 1462.5 us, 180.00 deg = 2240.0 us"));
    ASSERT_OK(cmd("cal save"));
    boot();
    TEST_ASSERT_EQUAL(2925, fw.set.cal[0].p0);
    TEST_ASSERT_EQUAL(4480, fw.set.cal[0].p1);
    TEST_ASSERT_EQUAL(2060, fw.set.cal[1].p0);
    TEST_ASSERT_EQUAL(3636, fw.set.cal[1].p1);
    /* home: phi 90, beta 0 -> left 135 deg: 1462.5 + 45/90 * 777.5 = 1851.25 */
    TEST_ASSERT_EQUAL(3703, fw.ex.pulse[0]);
    ASSERT_OK(cmd("cal reset left"));
    TEST_ASSERT_EQUAL(2900, fw.set.cal[0].p0);
    boot();
    TEST_ASSERT_EQUAL(2925, fw.set.cal[0].p0); /* reset was not saved */
}

static void test_bad_calibration_is_refused(void)
{
    ASSERT_OK(cmd("pulse left 2250"));
    ASSERT_ERROR(E_BAD_CALIBRATION, cmd("cal left 90")); /* the same pulse as 180 deg */
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("pulse left 3000"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("cal left 200"));
    TEST_ASSERT_EQUAL(2900, fw.set.cal[0].p0);
}

static void test_line_too_long_is_reported_not_dropped(void)
{
    char line[200];
    memset(line, 'x', 150);
    line[150] = '\0';
    TEST_ASSERT_EQUAL_STRING("error:3 line too long\r\n", cmd(line));
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd(""));
    /* 63 characters is the longest line */
    memset(line, ' ', 63);
    memcpy(line + 58, "limits", 5);
    line[63] = '\0';
    TEST_ASSERT_EQUAL_STRING("error:1 unknown command\r\n", cmd(line));
}

static void test_full_receive_buffer_is_reported(void)
{
    int i;
    /* 100 bytes arrive before the main loop gets to run */
    for (i = 0; i < 100; i++)
        fw_rx_byte(&fw, (uint8_t)(i < 99 ? 'a' : '\n'));
    fw_poll(&fw);
    feed("\n");
    TEST_ASSERT_NOT_NULL(strstr(fake_take_output(), "error:4 receive buffer overflow"));
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd(""));
}

static void test_realtime_characters(void)
{
    const char *r;
    ASSERT_OK(cmd("jog left 170"));
    ticks(5);
    feed("!");
    ticks(20);
    r = cmd("?");
    TEST_ASSERT_EQUAL(0, strncmp(r, "<Hold|", 6));
    feed("~");
    ticks(2);
    r = fake_take_output();
    feed("?");
    r = fake_take_output();
    TEST_ASSERT_EQUAL(0, strncmp(r, "<Jog|", 5));
    TEST_ASSERT_TRUE(ends_with(r, ">\r\n")); /* no ok for a real-time character */
    /* Ctrl-X: stop at once, discard the partial line, banner */
    feed("jog rig");
    fw_rx_byte(&fw, 0x18);
    fw_poll(&fw);
    r = fake_take_output();
    TEST_ASSERT_NOT_NULL(strstr(r, "palmorient"));
    TEST_ASSERT_FALSE(fw_busy(&fw));
    TEST_ASSERT_EQUAL_STRING("ok\r\n", cmd(""));
}

static void test_crlf_is_one_line_end(void)
{
    feed("status\r\n");
    {
        const char *r = fake_take_output();
        TEST_ASSERT_EQUAL(0, strncmp(r, "<Idle|", 6));
        TEST_ASSERT_TRUE(ends_with(r, ">\r\nok\r\n"));
    }
    feed("\r\r");
    TEST_ASSERT_EQUAL_STRING("ok\r\nok\r\n", fake_take_output());
}

static void test_speed_set_limits(void)
{
    TEST_ASSERT_EQUAL_STRING("speed 50%\r\nok\r\n", cmd("speed 50"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("speed 150"));
    TEST_ASSERT_EQUAL_STRING("speed 50%\r\nok\r\n", cmd("speed"));
    TEST_ASSERT_EQUAL_STRING("omega_max 2.500 rad/s\r\nok\r\n", cmd("set omega_max 2.5"));
    TEST_ASSERT_EQUAL(2500, fw.set.omega_max);
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("set tick_hz 60"));
    TEST_ASSERT_EQUAL_STRING("tick_hz 100 Hz\r\nok\r\n", cmd("set tick_hz 100"));
    TEST_ASSERT_EQUAL(100, fake.tick_hz);
    TEST_ASSERT_EQUAL_STRING("left_max 175.00 deg\r\nok\r\n", cmd("set left_max 175"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("set nosuch 1"));
    TEST_ASSERT_NOT_NULL(strstr(cmd("limits"), "left 30.00..175.00 deg"));
    TEST_ASSERT_NOT_NULL(strstr(cmd("set"), "jog_accel 4.000 rad/s^2"));
    ASSERT_OK(cmd("save"));
    boot();
    TEST_ASSERT_EQUAL(100, fw.set.tick_hz);
    TEST_ASSERT_EQUAL(100, fake.tick_hz);
}

static void test_plan_commands_without_a_plan(void)
{
    TEST_ASSERT_EQUAL_STRING("plan: none\r\nok\r\n", cmd("plan info"));
    ASSERT_ERROR(E_NO_PLAN, cmd("run"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("run -1"));
    ASSERT_OK(cmd("home"));
    ASSERT_OK(cmd("hold"));
    ASSERT_OK(cmd("resume"));
    ASSERT_OK(cmd("stop"));
}

static void test_pose_unknown_after_wild_pulses(void)
{
    ASSERT_OK(cmd("pulse right 600"));
    ASSERT_ERROR(E_POSE_UNKNOWN, cmd("jog left 100"));
    TEST_ASSERT_NOT_NULL(strstr(cmd("status"), "phi:?"));
    ASSERT_OK(cmd("home")); /* jumps to the home pose */
    TEST_ASSERT_NOT_NULL(strstr(cmd("status"), "<Idle|phi:90.00"));
}

/* Every code's text is the one in errors.h's list (errors.c walks a packed
 * table); a code not in the list has "unknown error". */
static void test_error_texts_match_the_list(void)
{
    static const struct {
        int code;
        const char *text;
    } list[] = {
#define X_ENTRY(name, code, text) {code, text},
        FW_ERROR_LIST(X_ENTRY)
#undef X_ENTRY
    };
    unsigned i;
    int code, listed;
    for (i = 0; i < sizeof list / sizeof list[0]; i++)
        TEST_ASSERT_EQUAL_STRING(list[i].text, fw_error_text((uint8_t)list[i].code));
    for (code = 0; code < 256; code++) {
        listed = 0;
        for (i = 0; i < sizeof list / sizeof list[0]; i++)
            listed |= list[i].code == code;
        if (!listed)
            TEST_ASSERT_EQUAL_STRING("unknown error", fw_error_text((uint8_t)code));
    }
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_banner_on_boot);
    RUN_TEST(test_empty_line_and_unknown_command);
    RUN_TEST(test_help_lists_commands);
    RUN_TEST(test_status_format);
    RUN_TEST(test_jog_absolute_relative_and_limits);
    RUN_TEST(test_two_point_calibration_survives_power_cycle);
    RUN_TEST(test_bad_calibration_is_refused);
    RUN_TEST(test_line_too_long_is_reported_not_dropped);
    RUN_TEST(test_full_receive_buffer_is_reported);
    RUN_TEST(test_realtime_characters);
    RUN_TEST(test_crlf_is_one_line_end);
    RUN_TEST(test_speed_set_limits);
    RUN_TEST(test_plan_commands_without_a_plan);
    RUN_TEST(test_pose_unknown_after_wild_pulses);
    RUN_TEST(test_error_texts_match_the_list);
    return UNITY_END();
}
