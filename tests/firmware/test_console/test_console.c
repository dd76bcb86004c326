/* The line console (docs/console.md), driven byte by byte as a terminal
 * would, with the fake board: the commands, the limits on every path that
 * moves a palm, the power-up state, the alarms, the line I/O. */
#include <stdio.h>
#include <string.h>
#include <unity.h>
#include "crc.h"
#include "errors.h"
#include "fake_hal.h"
#include "fw.h"
#include "fw_port.h"
#include "hal.h"
#include "kin.h"
#include "store.h"
#include "test_support.h"

static struct fw fw;

static void settle(void);

/* a power cycle: the outputs are off until home or run */
static void boot_off(void)
{
    fake_power_cycle();
    fw_init(&fw);
    fake_clear_output();
}

/* ... and `home`: the palms at the home pose, settled */
static void boot(void);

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

static void boot(void)
{
    boot_off();
    cmd("home");
    settle();
    fake_clear_output();
}

/* A plan stored as an upload would store it. */
static void store_plan(const struct pb *pp)
{
    struct pb p = *pp;
    uint8_t slot = store_upload_slot(&fw.st);
    TEST_ASSERT_EQUAL(E_OK, store_write(store_slot_base(slot), p.buf, p.len));
    TEST_ASSERT_EQUAL(E_OK, store_commit(&fw.st, slot, p.len, crc32_buf(p.buf, (uint16_t)(p.len - 4))));
    fw_reload_plan(&fw);
}

/* The sample plan (test_support) stored as an upload would store it. */
static void store_sample_plan(void)
{
    struct pb p;
    pb_sample(&p);
    store_plan(&p);
}

static int ends_with(const char *s, const char *tail)
{
    size_t a = strlen(s), b = strlen(tail);
    return a >= b && strcmp(s + a - b, tail) == 0;
}

/* the reply after the asynchronous messages ([jog done], ...) before it */
static const char *after_messages(const char *r)
{
    while (r[0] == '[') {
        const char *nl = strchr(r, '\n');
        if (!nl)
            break;
        r = nl + 1;
    }
    return r;
}

#define ASSERT_OK(reply) TEST_ASSERT_TRUE_MESSAGE(ends_with((reply), "ok\r\n"), (reply))
#define ASSERT_ERROR(code, reply)                                                              \
    do {                                                                                       \
        char want_[16];                                                                        \
        const char *r_ = after_messages(reply);                                                \
        snprintf(want_, sizeof want_, "error:%d ", (code));                                    \
        TEST_ASSERT_TRUE_MESSAGE(strncmp(r_, want_, strlen(want_)) == 0, r_);                  \
    } while (0)

static void test_banner_on_boot(void)
{
    fake_power_cycle();
    fw_init(&fw);
    /* the reset cause; on erased storage the settings say what they are */
    TEST_ASSERT_EQUAL_STRING("palmorient " FW_VERSION " ['help' for help] reset:power-on\r\n"
                             "[settings: none stored: the nominal table]\r\n",
                             fake_take_output());
    cmd("save");
    fake_power_cycle();
    fw_init(&fw);
    TEST_ASSERT_EQUAL_STRING("palmorient " FW_VERSION " ['help' for help] reset:power-on\r\n", fake_take_output());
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
    boot_off();
    TEST_ASSERT_EQUAL_STRING("<Off|phi:?|beta:?|left:?,0.0|right:?,0.0|plan:none|step:0/0|run:0/0|speed:100>\r\nok\r\n",
                             cmd("status"));
    boot();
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
    settle(); /* the raw pulse ramps at the jog speed */
    TEST_ASSERT_NOT_NULL(strstr(cmd("status"), "<Raw|"));
    ASSERT_OK(cmd("cal left 90"));
    ASSERT_OK(cmd("pulse left 2240"));
    settle();
    ASSERT_OK(cmd("cal left 180"));
    ASSERT_OK(cmd("pulse right 1030"));
    settle();
    ASSERT_OK(cmd("cal right 0"));
    ASSERT_OK(cmd("pulse right 1818"));
    settle();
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
    settle();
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

/* `plan info` says what the plan is (docs/console.md): for v2 the model,
 * the ranges and the certificate, for v1 what v1 knows. */
static void test_plan_info_prints_the_model_ranges_and_certificate(void)
{
    struct pb p;
    const char *out;
    const struct pb_cert c = {100000, 99874, 1, 9985, 2};
    pb_sample_v2(&p);
    store_plan(&p);
    out = cmd("plan info");
    TEST_ASSERT_NOT_NULL(strstr(out, "plan: id "));
    TEST_ASSERT_NOT_NULL(strstr(out, " bytes 124 steps 8 "));
    TEST_ASSERT_NOT_NULL(strstr(out, "fits yes\r\nplan: v2 model calibrated mu 0.1000..0.2000 e 0.0000..0.3000 "
                                     "servo 5.000 5.000 deg\r\nplan: not certified\r\nok\r\n"));
    pb_sample(&p);
    pb_v2(&p, 1, PB_CALIBRATED_RANGES, &c);
    store_plan(&p);
    out = cmd("plan info");
    TEST_ASSERT_NOT_NULL(strstr(out, "plan: v2 model thesis mu 0.1000..0.2000"));
    TEST_ASSERT_NOT_NULL(strstr(out, "\r\nplan: certified 99874/100000 wilson 0.9985 engine 2 seed 1\r\nok\r\n"));
    pb_sample(&p);
    store_plan(&p);
    TEST_ASSERT_NOT_NULL(strstr(cmd("plan info"), "fits yes\r\nplan: v1 model not recorded, no uncertainty or "
                                                  "certificate (v1)\r\nok\r\n"));
    pb_sample(&p);
    p.buf[5] |= 0x02; /* v1's thesis flag */
    pb_fix_crc(p.buf, p.len);
    store_plan(&p);
    TEST_ASSERT_NOT_NULL(strstr(cmd("plan info"), "plan: v1 model thesis, no uncertainty"));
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

/* The measurements: from home `pulse left 600` crossed the palms
 * at the hinge; from left 167.5 / right 112.5 `pulse left 1450` put the
 * left palm below the right one. Both are refused now, and so is a pulse
 * past the travel's pulse range (with the calibration margin). */
static void test_wild_pulses_are_refused(void)
{
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("pulse left 600"));  /* -8.6 deg against a right palm at 45 */
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("pulse right 600")); /* right palm below 0 deg - 2 */
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("pulse right 2000")); /* right 109.7 deg, left 135: phi 25.3 < 28.65 */
    TEST_ASSERT_EQUAL(2850, fw.ex.pulse[HAL_PWM_RIGHT]); /* nothing moved */
    TEST_ASSERT_FALSE(fw_busy(&fw));
    ASSERT_OK(cmd("jog left 167.5"));
    settle();
    ASSERT_OK(cmd("jog right 112.5"));
    settle();
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("pulse left 1450")); /* left 90 deg < right 112.5 */
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("pulse left 1850")); /* left 135: phi 22.5 < phi_min 28.65 */
    ASSERT_OK(cmd("pulse left 1930"));                  /* left 144 deg: phi 31.5 */
    settle();
}

/* A raw pulse change ramps at the jog speed (1 rad/s: 10.2 us a tick at
 * 50 Hz for these servos, 800 us per 90 deg); `force` jumps in one frame. */
static void test_raw_pulse_ramps_at_the_jog_speed(void)
{
    int i, steps = 0;
    uint16_t last = fake.pwm[HAL_PWM_LEFT], max_step = 0;
    TEST_ASSERT_EQUAL(3700, last); /* home: 1850 us */
    ASSERT_OK(cmd("pulse left 2100"));
    TEST_ASSERT_TRUE(fw_busy(&fw));
    TEST_ASSERT_EQUAL(0, strncmp(cmd("status"), "<Jog|", 5));
    for (i = 0; i < 1000 && fw_busy(&fw); i++) {
        uint16_t d;
        fw_tick(&fw);
        fw_poll(&fw);
        d = (uint16_t)(fake.pwm[HAL_PWM_LEFT] > last ? fake.pwm[HAL_PWM_LEFT] - last : last - fake.pwm[HAL_PWM_LEFT]);
        if (d > max_step)
            max_step = d;
        if (d)
            steps++;
        last = fake.pwm[HAL_PWM_LEFT];
        TEST_ASSERT_EQUAL(2850, fake.pwm[HAL_PWM_RIGHT]); /* the other palm holds, exactly */
    }
    TEST_ASSERT_EQUAL(4200, fake.pwm[HAL_PWM_LEFT]); /* exactly the pulse asked for */
    TEST_ASSERT_TRUE_MESSAGE(max_step <= 21, "a step above the jog speed");
    TEST_ASSERT_TRUE(steps > 10);
    TEST_ASSERT_NOT_NULL(strstr(fake_take_output(), "[jog done]"));
    TEST_ASSERT_EQUAL(0, strncmp(cmd("status"), "<Raw|", 5));
    /* force: at once */
    ASSERT_OK(cmd("pulse left 1900 force"));
    TEST_ASSERT_FALSE(fw_busy(&fw));
    fw_tick(&fw);
    TEST_ASSERT_EQUAL(3800, fake.pwm[HAL_PWM_LEFT]);
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("pulse left 1900 now"));
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("pulse left 600 force")); /* force waives the ramp, not the limits */
    /* a calibration point a little past the nominal table's travel end is reachable (FW_CAL_MARGIN) */
    ASSERT_OK(cmd("pulse left 2262.5"));
    settle();
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("pulse left 2300")); /* 185.6 deg */
    /* from there (past the travel, inside the margin) home moves: no jump */
    TEST_ASSERT_NOT_NULL(strstr(cmd("status"), "left:181.41,2262.5"));
    ASSERT_OK(cmd("home"));
    last = fake.pwm[HAL_PWM_LEFT];
    max_step = 0;
    for (i = 0; i < 1000 && fw_busy(&fw); i++) {
        uint16_t d;
        fw_tick(&fw);
        fw_poll(&fw);
        d = (uint16_t)(fake.pwm[HAL_PWM_LEFT] > last ? fake.pwm[HAL_PWM_LEFT] - last : last - fake.pwm[HAL_PWM_LEFT]);
        if (d > max_step)
            max_step = d;
        last = fake.pwm[HAL_PWM_LEFT];
    }
    TEST_ASSERT_EQUAL(3700, fake.pwm[HAL_PWM_LEFT]);
    TEST_ASSERT_TRUE_MESSAGE(max_step <= 21, "home jumped");
}

/* phi_min and the travel cannot pass the rig's hard limits (fw_config.h). */
static void test_rig_limits_that_set_cannot_pass(void)
{
    ASSERT_ERROR(E_RIG_LIMIT, cmd("set phi_min 0.01"));
    ASSERT_ERROR(E_RIG_LIMIT, cmd("set phi_min 19.9"));
    TEST_ASSERT_EQUAL(5000, fw.set.phi_min);
    TEST_ASSERT_EQUAL_STRING("phi_min 20.00 deg\r\nok\r\n", cmd("set phi_min 20"));
    ASSERT_ERROR(E_RIG_LIMIT, cmd("set left_min 10"));
    ASSERT_ERROR(E_RIG_LIMIT, cmd("set right_max 170"));
    ASSERT_ERROR(E_RIG_LIMIT, cmd("set left_max 185"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("set left_max 190")); /* not an angle of the record (int16, 1e-4 rad) */
    ASSERT_ERROR(E_RIG_LIMIT, cmd("set right_min -1"));
    ASSERT_ERROR(E_SOFT_LIMIT, cmd("jog phi 19"));
}

/* Grbl refuses settings writes unless idle: so does this firmware (the
 * EEPROM writes block the main loop, where the ticks run). */
static void test_set_and_save_refused_while_moving(void)
{
    ASSERT_OK(cmd("jog left 170"));
    ASSERT_ERROR(E_BUSY, cmd("set left_max 170"));
    ASSERT_ERROR(E_BUSY, cmd("save"));
    ASSERT_ERROR(E_BUSY, cmd("cal save"));
    ASSERT_ERROR(E_BUSY, cmd("plan info"));
    TEST_ASSERT_EQUAL(31416, fw.set.cal[0].hi);
    TEST_ASSERT_NOT_NULL(strstr(cmd("set"), "left_max 180.00 deg")); /* listing is fine */
    settle();
    ASSERT_OK(cmd("save"));
}

/* No pulses until home or run: after a reset the servos stay limp. */
static void test_outputs_off_until_home(void)
{
    int i;
    const char *r;
    boot_off();
    for (i = 0; i < 10; i++)
        fw_tick(&fw);
    TEST_ASSERT_EQUAL(0, fake.pwm[0]);
    TEST_ASSERT_EQUAL(0, fake.pwm[1]);
    ASSERT_ERROR(E_POSE_UNKNOWN, cmd("jog left 100"));
    ASSERT_ERROR(E_POSE_UNKNOWN, cmd("pulse left 1500"));
    ASSERT_ERROR(E_POSE_UNKNOWN, cmd("cal left 90"));
    ASSERT_OK(cmd("home"));
    fw_tick(&fw);
    TEST_ASSERT_EQUAL(3700, fake.pwm[0]); /* the first pulses: the home pose */
    TEST_ASSERT_EQUAL(2850, fake.pwm[1]);
    /* then it waits FW_SETTLE_MS for the servos to get there */
    TEST_ASSERT_EQUAL(0, strncmp(cmd("status"), "<Jog|", 5));
    for (i = 0; i < (int)(FW_SETTLE_MS / 20u) - 2; i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
    TEST_ASSERT_TRUE(fw_busy(&fw));
    settle();
    r = fake_take_output();
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "[home done]"), r);
    TEST_ASSERT_EQUAL(0, strncmp(cmd("status"), "<Idle|phi:90.00|beta:0.00|", 26));
}

static void test_run_from_the_outputs_off(void)
{
    const char *r;
    int i;
    store_sample_plan();
    boot_off();
    ASSERT_OK(cmd("run"));
    fw_tick(&fw);
    TEST_ASSERT_EQUAL(3700, fake.pwm[0]); /* at the loading pose (90 deg, 0) at once */
    for (i = 0; i < (int)(FW_SETTLE_MS / 20u) - 2; i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
    TEST_ASSERT_NULL(strstr(fake_take_output(), "[run start"));
    for (i = 0; i < 5; i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
    r = fake_take_output();
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "[run start"), r);
}

static void test_jog_and_home_report_when_done(void)
{
    const char *r;
    ASSERT_OK(cmd("jog left 120"));
    settle();
    r = fake_take_output();
    TEST_ASSERT_EQUAL_STRING("[jog done]\r\n", r);
    ASSERT_OK(cmd("home"));
    settle();
    TEST_ASSERT_EQUAL_STRING("[home done]\r\n", fake_take_output());
}

static void test_version_reports_the_limits(void)
{
    TEST_ASSERT_EQUAL_STRING("version " FW_VERSION " board:host plan:2 steps:52 bytes:448 settings:2 phi_min:0.5000 "
                             "left:0.5236..3.1416 right:0.0000..2.6180 omega_max:3.000 accel_max:50.000 tick_hz:50 "
                             "rig_phi_min:0.3491\r\nok\r\n",
                             cmd("version"));
    cmd("set right_max 120");
    TEST_ASSERT_NOT_NULL(strstr(cmd("version"), "right:0.0000..2.0944 "));
}

/* The reset cause from the board, and the alarms it raises. */
static void boot_with(uint8_t cause)
{
    fake_power_cycle();
    fake.reset_cause = cause;
    fw_init(&fw);
}

static void test_reset_cause_in_the_banner_and_the_alarms(void)
{
    const char *r;
    boot_with(FW_RESET_EXTERNAL);
    r = fake_take_output();
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "] reset:external\r\n"), r);
    TEST_ASSERT_NULL(strstr(r, "[alarm")); /* idle at the reset: no alarm */
    ASSERT_OK(cmd("home"));
    boot_with(FW_RESET_EXTERNAL | FW_RESET_MOVING);
    r = fake_take_output();
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "[alarm:1 reset while moving: the palms may be anywhere; 'unlock' to go on]"), r);
    TEST_ASSERT_EQUAL(0, strncmp(cmd("status"), "<Alarm|", 7));
    ASSERT_ERROR(E_ALARM, cmd("home"));
    ASSERT_ERROR(E_ALARM, cmd("jog left 100"));
    ASSERT_ERROR(E_ALARM, cmd("run"));
    ASSERT_ERROR(E_ALARM, cmd("pulse left 1500"));
    ASSERT_OK(cmd("cal show")); /* what does not move is allowed */
    fw_rx_byte(&fw, 0x18);      /* Ctrl-X keeps the alarm, and says so */
    fw_poll(&fw);
    r = fake_take_output();
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "reset:ctrl-x\r\n[alarm:1 "), r);
    /* a terminal that opened the port late (the host's pty) gets it all again */
    fw_banner(&fw);
    r = fake_take_output();
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "reset:ctrl-x\r\n[settings: none stored: the nominal table]\r\n[alarm:1 "), r);
    ASSERT_ERROR(E_ALARM, cmd("home"));
    ASSERT_OK(cmd("unlock"));
    ASSERT_OK(cmd("home"));
    boot_with(FW_RESET_WATCHDOG);
    r = fake_take_output();
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "reset:watchdog\r\n"), r);
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "[alarm:2 watchdog reset: the firmware was stuck"), r);
    boot_with(FW_RESET_BROWN_OUT);
    r = fake_take_output();
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "reset:brown-out\r\n"), r);
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "[alarm:3 "), r);
    boot_with(FW_RESET_UNKNOWN);
    TEST_ASSERT_NOT_NULL(strstr(fake_take_output(), "reset:unknown\r\n"));
    TEST_ASSERT_EQUAL(A_NONE, fw.alarm);
}

/* A record that is there but cannot be used: said in words, and an alarm
 * (it used to fall back to the nominal table with only the banner). */
static void test_lost_settings_raise_an_alarm(void)
{
    const char *r;
    fw.set.cal[1].p0 = 2100; /* a calibration worth keeping */
    ASSERT_OK(cmd("save"));
    ASSERT_OK(cmd("save")); /* both copies */
    fake.storage[ST_SET_BASE + 10] ^= 0x01u;
    fake.storage[ST_SET_BASE + SETTINGS_RECORD_SIZE + 10] ^= 0x01u;
    boot_off();
    fake_power_cycle();
    fw_init(&fw);
    r = fake_take_output();
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "[settings: lost (bad CRC): the nominal table]\r\n"
                                           "[alarm:4 settings lost: the nominal table is in use; 'unlock' to go on]"), r);
    TEST_ASSERT_EQUAL(2050, fw.set.cal[1].p0);
    ASSERT_ERROR(E_ALARM, cmd("run"));
    /* one copy bad, the other good: nothing lost */
    ASSERT_OK(cmd("unlock"));
    fw.set.cal[1].p0 = 2100;
    ASSERT_OK(cmd("save"));
    ASSERT_OK(cmd("save"));
    fake.storage[ST_SET_BASE + 10] ^= 0x01u;
    fake_power_cycle();
    fw_init(&fw);
    r = fake_take_output();
    TEST_ASSERT_NULL_MESSAGE(strstr(r, "[alarm"), r);
    TEST_ASSERT_EQUAL(2100, fw.set.cal[1].p0);
}

/* Late ticks (the main loop held up while something moves): counted, and
 * past FW_LATE_TICKS_MAX the motion stops with an alarm. */
static void test_late_ticks_stop_the_motion_with_an_alarm(void)
{
    int k;
    ASSERT_OK(cmd("jog left 170"));
    fw_tick(&fw);
    for (k = 0; k <= (int)FW_LATE_TICKS_MAX; k++) {
        TEST_ASSERT_TRUE(fw_busy(&fw));
        fw_tick_late(&fw, 2); /* at 50 Hz: one tick a servo frame late */
        fw_tick(&fw);
        fw_tick(&fw);
        fw_poll(&fw);
    }
    TEST_ASSERT_FALSE(fw_busy(&fw));
    TEST_ASSERT_NOT_NULL(strstr(fake_take_output(), "[alarm:5 ticks ran late: motion stopped"));
    ASSERT_ERROR(E_ALARM, cmd("jog left 100"));
    ASSERT_OK(cmd("unlock"));
    /* at 500 Hz one late tick is 2 ms: not a servo frame, not counted */
    ASSERT_OK(cmd("set tick_hz 500"));
    ASSERT_OK(cmd("jog left 100"));
    for (k = 0; k < 20; k++) {
        fw_tick_late(&fw, 9);
        for (int j = 0; j < 9; j++)
            fw_tick(&fw);
        fw_poll(&fw);
    }
    TEST_ASSERT_EQUAL(A_NONE, fw.alarm);
    settle();
    /* a backlog that built up while idle only counts the time: a motion
     * started meanwhile starts at its last tick, and nothing is late */
    {
        uint16_t before = fw.ex.ticks, p0 = fake.pwm[0];
        ASSERT_OK(cmd("jog left 120"));
        fw_tick_late(&fw, 30);
        for (k = 0; k < 30; k++)
            fw_tick(&fw);
        TEST_ASSERT_EQUAL((uint16_t)(before + 30u), fw.ex.ticks);
        TEST_ASSERT_EQUAL(A_NONE, fw.alarm);
        TEST_ASSERT_INT_WITHIN(2, p0, fake.pwm[0]); /* one tick of motion from rest, not thirty */
    }
}

/* Line I/O: the start input's debounced edge starts one run; ready while
 * idle with a plan and no alarm; fault in an alarm. */
static void test_line_start_input_and_outputs(void)
{
    int i;
    const char *r;
    TEST_ASSERT_EQUAL(0, fake.line_ready); /* no plan */
    store_sample_plan();
    fw_poll(&fw);
    TEST_ASSERT_EQUAL(1, fake.line_ready);
    TEST_ASSERT_EQUAL(0, fake.line_fault);
    /* off by default: an edge does nothing */
    fake.line_start = 1;
    for (i = 0; i < 5; i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
    TEST_ASSERT_FALSE(fw_busy(&fw));
    ASSERT_OK(cmd("set start_edge 2"));
    ASSERT_OK(cmd("set debounce_ms 40"));
    ASSERT_OK(cmd("save"));
    ASSERT_ERROR(E_BAD_ARGUMENT, cmd("set start_edge 3"));
    /* a glitch shorter than the debounce: nothing */
    fake.line_start = 0;
    fw_tick(&fw);
    fw_poll(&fw);
    fake.line_start = 1;
    for (i = 0; i < 5; i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
    TEST_ASSERT_FALSE(fw_busy(&fw));
    /* a press (falling edge, steady 40 ms): one run */
    fake.line_start = 0;
    for (i = 0; i < 3 && !fw_busy(&fw); i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
    TEST_ASSERT_TRUE(fw_busy(&fw));
    TEST_ASSERT_EQUAL(0, fake.line_ready);
    settle();
    r = fake_take_output();
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(r, "[run done"), r);
    TEST_ASSERT_EQUAL(1, fake.line_ready);
    /* in an alarm: fault, not ready, and the start is refused */
    fake.line_start = 1;
    for (i = 0; i < 4; i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
    fake_power_cycle();
    fake.reset_cause = FW_RESET_WATCHDOG;
    fake.line_start = 1; /* held at power-up: no edge */
    fw_init(&fw);
    fw_poll(&fw);
    TEST_ASSERT_EQUAL(1, fake.line_fault);
    TEST_ASSERT_EQUAL(0, fake.line_ready);
    fake_clear_output();
    fake.line_start = 0;
    for (i = 0; i < 5; i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
    TEST_ASSERT_FALSE(fw_busy(&fw));
    TEST_ASSERT_NOT_NULL(strstr(fake_take_output(), "[start refused: error:13]"));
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
    RUN_TEST(test_plan_info_prints_the_model_ranges_and_certificate);
    RUN_TEST(test_wild_pulses_are_refused);
    RUN_TEST(test_raw_pulse_ramps_at_the_jog_speed);
    RUN_TEST(test_rig_limits_that_set_cannot_pass);
    RUN_TEST(test_set_and_save_refused_while_moving);
    RUN_TEST(test_outputs_off_until_home);
    RUN_TEST(test_run_from_the_outputs_off);
    RUN_TEST(test_jog_and_home_report_when_done);
    RUN_TEST(test_version_reports_the_limits);
    RUN_TEST(test_reset_cause_in_the_banner_and_the_alarms);
    RUN_TEST(test_lost_settings_raise_an_alarm);
    RUN_TEST(test_late_ticks_stop_the_motion_with_an_alarm);
    RUN_TEST(test_line_start_input_and_outputs);
    RUN_TEST(test_error_texts_match_the_list);
    return UNITY_END();
}
