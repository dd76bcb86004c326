/* plan.bin decoding and validation: a good plan, then every error of
 * docs/plan-format.md ("Errors") and every firmware limit. */
#include <stdio.h>
#include <string.h>
#include <unity.h>
#include "errors.h"
#include "fake_hal.h"
#include "plan.h"
#include "settings.h"
#include "test_support.h"

#ifndef PALM_DOCS_DIR
#define PALM_DOCS_DIR "docs"
#endif

static struct pb p;
static struct settings s;
static struct plan_hdr h;

void setUp(void)
{
    fake_reset();
    settings_defaults(&s);
    pb_sample(&p);
}
void tearDown(void) {}

static uint8_t decode_len(uint16_t len)
{
    struct plan_src src = {p.buf, 0, len};
    return plan_decode(&src, &h);
}
static uint8_t decode(void) { return decode_len(p.len); }
static uint8_t limits(void)
{
    struct plan_src src = {p.buf, 0, p.len};
    uint8_t e = plan_decode(&src, &h);
    return e != E_OK ? e : plan_check_limits(&src, &h, &s);
}
/* change a byte, fix the CRC, decode */
static uint8_t poke(uint16_t off, uint8_t v)
{
    p.buf[off] = v;
    pb_fix_crc(p.buf, p.len);
    return decode();
}
static void put16(uint16_t off, uint16_t v)
{
    p.buf[off] = (uint8_t)v;
    p.buf[off + 1] = (uint8_t)(v >> 8);
}

static void test_sample_plan_decodes_and_fits(void)
{
    TEST_ASSERT_EQUAL(E_OK, decode());
    TEST_ASSERT_EQUAL(8, h.step_count);
    TEST_ASSERT_EQUAL(15708, h.load_phi);
    TEST_ASSERT_EQUAL(2000, h.accel);
    TEST_ASSERT_EQUAL(5, h.edge_count);
    TEST_ASSERT_EQUAL(E_OK, limits());
}

static void test_plan_read_from_storage_too(void)
{
    struct plan_src src = {NULL, 448, p.len};
    memcpy(fake.storage + 448, p.buf, p.len);
    TEST_ASSERT_EQUAL(E_OK, plan_decode(&src, &h));
    TEST_ASSERT_EQUAL(E_OK, plan_check_limits(&src, &h, &s));
}

static void test_size_errors(void)
{
    TEST_ASSERT_EQUAL(E_PLAN_SIZE, decode_len(35));
    TEST_ASSERT_EQUAL(E_PLAN_SIZE, decode_len(449));
    TEST_ASSERT_EQUAL(E_PLAN_SIZE, decode_len(0));
}

static void test_magic_version_count(void)
{
    TEST_ASSERT_EQUAL(E_PLAN_MAGIC, poke(0, 'X'));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_VERSION, poke(4, 2));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_STEP_COUNT, poke(6, 0));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_STEP_COUNT, poke(6, 53));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_STEP_COUNT, poke(6, 7)); /* length says 8 */
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_STEP_COUNT, decode_len((uint16_t)(p.len - 1)));
}

static void test_crc_error_for_every_bit_flip(void)
{
    uint16_t i;
    uint8_t bit;
    for (i = 7; i < p.len; i++) /* past magic/version/count, whose checks come first */
        for (bit = 0; bit < 8; bit++) {
            p.buf[i] ^= (uint8_t)(1u << bit);
            TEST_ASSERT_EQUAL(E_PLAN_CRC, decode());
            p.buf[i] ^= (uint8_t)(1u << bit);
        }
    TEST_ASSERT_EQUAL(E_OK, decode());
}

static void test_reserved(void)
{
    TEST_ASSERT_EQUAL(E_PLAN_RESERVED, poke(5, 0x08));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_RESERVED, poke(26, 1));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_RESERVED, poke(27, 0x80));
}

static void test_edges_and_states(void)
{
    TEST_ASSERT_EQUAL(E_PLAN_EDGES, poke(9, 2));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_EDGES, poke(9, 128));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_STATE, poke(7, 10)); /* 2N = 10 */
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_OK, poke(7, 9));
    TEST_ASSERT_EQUAL(E_PLAN_STATE, poke(8, 10));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_STATE, poke(7, 0xFF)); /* FF without flag bit 0 */
    pb_sample(&p);
    p.buf[5] = 0x01;
    TEST_ASSERT_EQUAL(E_OK, poke(7, 0xFF));          /* a homing plan */
    TEST_ASSERT_EQUAL(E_PLAN_STATE, poke(7, 3));     /* flag bit 0 needs start FF */
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_OK, poke(5, 0x06));
}

static void test_kind_rates_cone(void)
{
    TEST_ASSERT_EQUAL(E_PLAN_KIND, poke(28, 0));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_KIND, poke(28 + 8, 6));
    pb_sample(&p);
    put16(18, 0);
    pb_fix_crc(p.buf, p.len);
    TEST_ASSERT_EQUAL(E_PLAN_ZERO_RATE, decode());
    pb_sample(&p);
    put16(28 + 8 * 3 + 6, 0);
    pb_fix_crc(p.buf, p.len);
    TEST_ASSERT_EQUAL(E_PLAN_ZERO_RATE, decode());
    pb_sample(&p);
    put16(14, 0); /* load phi 0 */
    pb_fix_crc(p.buf, p.len);
    TEST_ASSERT_EQUAL(E_PLAN_CONE, decode());
    pb_sample(&p);
    put16(28 + 2, 31417); /* phi > pi */
    pb_fix_crc(p.buf, p.len);
    TEST_ASSERT_EQUAL(E_PLAN_CONE, decode());
    pb_sample(&p);
    put16(28 + 4, 10474); /* MOVE to (60 deg, beta 10474 > round(beta_max) + 1 = 10473) */
    pb_fix_crc(p.buf, p.len);
    TEST_ASSERT_EQUAL(E_PLAN_CONE, decode());
}

static void test_step_shapes(void)
{
    /* TILT_CW must keep phi and end at -round(beta_max), within one unit */
    put16(28 + 8 + 4, (uint16_t)(int16_t)-10471);
    pb_fix_crc(p.buf, p.len);
    TEST_ASSERT_EQUAL(E_OK, decode());
    put16(28 + 8 + 4, (uint16_t)(int16_t)-10470);
    pb_fix_crc(p.buf, p.len);
    TEST_ASSERT_EQUAL(E_PLAN_STEP_SHAPE, decode());
    pb_sample(&p);
    put16(28 + 8 + 2, 10473);
    pb_fix_crc(p.buf, p.len);
    TEST_ASSERT_EQUAL(E_PLAN_STEP_SHAPE, decode());
    pb_sample(&p);
    /* TILT_CCW ending at the wrong sign */
    put16(28 + 16 + 4, (uint16_t)(int16_t)-10472);
    pb_fix_crc(p.buf, p.len);
    TEST_ASSERT_EQUAL(E_PLAN_STEP_SHAPE, decode());
    pb_sample(&p);
    /* SQUEEZE_HOLD_LEFT from (10472, 10472): dbeta = -dphi/2 within two units */
    {
        static const int16_t ends[] = {11708, 11706, 11705};
        static const uint8_t want[] = {E_OK, E_OK, E_PLAN_STEP_SHAPE};
        int i;
        for (i = 0; i < 3; i++) {
            pb_begin(&p, 10472, 10472, 2000);
            pb_step(&p, 3, 0, 8000, ends[i], 300);
            pb_finish(&p);
            TEST_ASSERT_EQUAL(want[i], decode());
        }
    }
    /* SQUEEZE_HOLD_RIGHT from (8000, 11708): dbeta = +dphi/2 */
    {
        static const int16_t ends[] = {11208, 11206, 11205};
        static const uint8_t want[] = {E_OK, E_OK, E_PLAN_STEP_SHAPE};
        int i;
        for (i = 0; i < 3; i++) {
            pb_begin(&p, 8000, 11708, 2000);
            pb_step(&p, 4, 0, 7000, ends[i], 300);
            pb_finish(&p);
            TEST_ASSERT_EQUAL(want[i], decode());
        }
    }
}

static void test_firmware_limits(void)
{
    s.phi_min = 7100; /* the squeeze goes down to 7000 */
    TEST_ASSERT_EQUAL(E_PLAN_PHI_MIN, limits());
    settings_defaults(&s);
    s.cal[0].hi = 30000; /* the left palm can no longer reach 180 deg */
    TEST_ASSERT_EQUAL(E_PLAN_PALM_RANGE, limits());
    settings_defaults(&s);
    s.cal[1].lo = 100; /* the right palm cannot reach 0 deg */
    TEST_ASSERT_EQUAL(E_PLAN_PALM_RANGE, limits());
    settings_defaults(&s);
    s.omega_max = 999; /* the plan's fastest step is 1000 */
    TEST_ASSERT_EQUAL(E_PLAN_SPEED, limits());
    settings_defaults(&s);
    s.accel_max = 1999;
    TEST_ASSERT_EQUAL(E_PLAN_ACCEL, limits());
    settings_defaults(&s);
    /* a step that would take 33 minutes */
    pb_begin(&p, 10000, -10000, 1000);
    pb_step(&p, 5, 0, 10000, 10000, 1);
    pb_finish(&p);
    TEST_ASSERT_EQUAL(E_PLAN_DURATION, limits());
}

static void test_largest_plan(void)
{
    int i;
    pb_begin(&p, 15708, 0, 2000);
    for (i = 0; i < 52; i++)
        pb_step(&p, 5, 1, (uint16_t)(15708 + (i % 2) * 1000), 0, 1000);
    TEST_ASSERT_EQUAL(448, pb_finish(&p));
    TEST_ASSERT_EQUAL(E_OK, limits());
}

static void test_duration(void)
{
    struct plan_src src = {p.buf, 0, p.len};
    struct ref_plan rp;
    TEST_ASSERT_EQUAL(E_OK, decode());
    ref_from_bytes(p.buf, &rp);
    TEST_ASSERT_INT_WITHIN(2, (int64_t)(ref_duration(&rp) * 1000 + 0.5), plan_duration_ms(&src, &h));
}

/* The worked example of docs/plan-format.md (its hex dump, read from the
 * doc itself) decodes, with the id the doc gives. */
static void test_worked_example_of_the_format_doc(void)
{
    FILE *f = fopen(PALM_DOCS_DIR "/plan-format.md", "r");
    char line[256];
    uint8_t buf[448];
    uint16_t n = 0;
    int in_dump = 0;
    struct plan_src src = {buf, 0, 0};
    if (!f)
        TEST_IGNORE_MESSAGE("docs/plan-format.md not found");
    while (fgets(line, sizeof line, f)) {
        unsigned off;
        if (strncmp(line, "```text", 7) == 0) {
            in_dump = 1;
            continue;
        }
        if (in_dump && strncmp(line, "```", 3) == 0)
            break;
        if (in_dump && sscanf(line, "%4x", &off) == 1) {
            char *p = line + 4;
            unsigned b;
            int used;
            TEST_ASSERT_EQUAL(n, off);
            while (sscanf(p, " %2x%n", &b, &used) == 1 && n < sizeof buf) {
                buf[n++] = (uint8_t)b;
                p += used;
            }
        }
    }
    fclose(f);
    TEST_ASSERT_EQUAL(56, n);
    src.len = n;
    TEST_ASSERT_EQUAL(E_OK, plan_decode(&src, &h));
    TEST_ASSERT_EQUAL_HEX32(0xFFDE1422u, h.id);
    TEST_ASSERT_EQUAL(3, h.step_count);
    TEST_ASSERT_EQUAL(9599, h.load_phi);
    TEST_ASSERT_EQUAL(E_OK, plan_check_limits(&src, &h, &s));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_sample_plan_decodes_and_fits);
    RUN_TEST(test_plan_read_from_storage_too);
    RUN_TEST(test_size_errors);
    RUN_TEST(test_magic_version_count);
    RUN_TEST(test_crc_error_for_every_bit_flip);
    RUN_TEST(test_reserved);
    RUN_TEST(test_edges_and_states);
    RUN_TEST(test_kind_rates_cone);
    RUN_TEST(test_step_shapes);
    RUN_TEST(test_firmware_limits);
    RUN_TEST(test_largest_plan);
    RUN_TEST(test_duration);
    RUN_TEST(test_worked_example_of_the_format_doc);
    return UNITY_END();
}
