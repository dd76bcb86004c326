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
    TEST_ASSERT_EQUAL(E_PLAN_VERSION, poke(4, 3));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_VERSION, poke(4, 0));
    pb_sample(&p);
    TEST_ASSERT_EQUAL(E_PLAN_STEP_COUNT, poke(4, 2)); /* a v1 length (32 + 8n) as version 2 */
    pb_sample_v2(&p);
    TEST_ASSERT_EQUAL(E_PLAN_STEP_COUNT, poke(4, 1)); /* and the other way */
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

/* ---- version 2 ---- */

static void test_v2_sample_decodes_and_runs_as_v1(void)
{
    struct pb v1;
    struct plan_hdr h1;
    struct plan_step a, b;
    struct plan_src s1, s2;
    uint8_t i;
    pb_sample(&v1);
    pb_sample_v2(&p);
    TEST_ASSERT_EQUAL(v1.len + 28, p.len);
    s1 = (struct plan_src){v1.buf, 0, v1.len};
    s2 = (struct plan_src){p.buf, 0, p.len};
    TEST_ASSERT_EQUAL(E_OK, plan_decode(&s1, &h1));
    TEST_ASSERT_EQUAL(E_OK, plan_decode(&s2, &h));
    TEST_ASSERT_EQUAL(1, h1.version);
    TEST_ASSERT_EQUAL(2, h.version);
    TEST_ASSERT_EQUAL(h1.step_count, h.step_count);
    TEST_ASSERT_EQUAL(h1.load_phi, h.load_phi);
    TEST_ASSERT_EQUAL(h1.fingerprint, h.fingerprint);
    for (i = 0; i < h.step_count; i++) {
        plan_read_step(&s1, i, &a);
        plan_read_step(&s2, i, &b);
        TEST_ASSERT_EQUAL_MEMORY(&a, &b, sizeof a);
    }
    TEST_ASSERT_EQUAL(E_OK, plan_check_limits(&s2, &h, &s));
    TEST_ASSERT_EQUAL(plan_duration_ms(&s1, &h1), plan_duration_ms(&s2, &h));
}

static void test_v2_meta_is_read(void)
{
    struct plan_meta m;
    struct plan_src src;
    const struct pb_cert c = {100000, 99874, 1, 9985, 2};
    pb_sample(&p);
    pb_v2(&p, 3, PB_CALIBRATED_RANGES, &c);
    src = (struct plan_src){p.buf, 0, p.len};
    TEST_ASSERT_EQUAL(E_OK, plan_decode(&src, &h));
    plan_read_meta(&src, &h, &m);
    TEST_ASSERT_EQUAL(3, m.model);
    TEST_ASSERT_EQUAL(1000, m.r[0]);
    TEST_ASSERT_EQUAL(2000, m.r[1]);
    TEST_ASSERT_EQUAL(3000, m.r[3]);
    TEST_ASSERT_EQUAL(500, m.r[5]);
    TEST_ASSERT_EQUAL(100000, m.trials);
    TEST_ASSERT_EQUAL(99874, m.successes);
    TEST_ASSERT_EQUAL(9985, m.wilson);
    TEST_ASSERT_EQUAL(2, m.engine);
    TEST_ASSERT_EQUAL(1, m.seed);
    /* a v1 plan: the model from flag bit 1, nothing else */
    pb_sample(&p);
    p.buf[5] |= 0x02;
    pb_fix_crc(p.buf, p.len);
    src = (struct plan_src){p.buf, 0, p.len};
    TEST_ASSERT_EQUAL(E_OK, plan_decode(&src, &h));
    plan_read_meta(&src, &h, &m);
    TEST_ASSERT_EQUAL(1, m.model);
    TEST_ASSERT_EQUAL(0, m.r[1]);
    TEST_ASSERT_EQUAL(0, m.trials);
}

static void test_v2_bit_flips_are_crc_errors(void)
{
    uint16_t i;
    uint8_t bit;
    const struct pb_cert c = {1000, 998, 7, 9927, 2};
    pb_sample(&p);
    pb_v2(&p, 3, PB_CALIBRATED_RANGES, &c);
    for (i = 7; i < p.len; i++)
        for (bit = 0; bit < 8; bit++) {
            p.buf[i] ^= (uint8_t)(1u << bit);
            TEST_ASSERT_EQUAL(E_PLAN_CRC, decode());
            p.buf[i] ^= (uint8_t)(1u << bit);
        }
    TEST_ASSERT_EQUAL(E_OK, decode());
}

/* one v2 field set to `v` (little-endian, `size` bytes at `off`), the CRC fixed */
static uint8_t poke_v2(const struct pb_cert *c, uint16_t off, uint32_t v, uint8_t size)
{
    uint8_t i;
    pb_sample(&p);
    pb_v2(&p, 3, PB_CALIBRATED_RANGES, c);
    for (i = 0; i < size; i++)
        p.buf[off + i] = (uint8_t)(v >> (8 * i));
    pb_fix_crc(p.buf, p.len);
    return decode();
}

static void test_v2_corruptions_are_refused(void)
{
    const struct pb_cert c = {1000, 998, 7, 9927, 2};
    const uint16_t zero[6] = {0, 0, 0, 0, 0, 0};
    TEST_ASSERT_EQUAL(E_OK, poke_v2(&c, 26, 3, 1));
    TEST_ASSERT_EQUAL(E_PLAN_RESERVED, poke_v2(&c, 27, 1, 1));
    TEST_ASSERT_EQUAL(E_PLAN_RESERVED, poke_v2(&c, 51, 0x80, 1));
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 26, 4, 1));      /* unknown model */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 26, 1, 1));      /* thesis without flag bit 1 */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 5, 0x02, 1));    /* flag bit 1 with model 3 */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 26, 0, 1));      /* no model, but an uncertainty */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 28, 2001, 2));   /* mu lo above mu hi */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 32, 3001, 2));   /* e lo above e hi */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 34, 10001, 2));  /* e over 1 */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 36, 4501, 2));   /* left servo error over 45 deg */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 38, 4501, 2));   /* right */
    TEST_ASSERT_EQUAL(E_OK, poke_v2(&c, 38, 4500, 2));
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 44, 1001, 4));   /* successes over trials */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 48, 10001, 2));  /* Wilson bound over 1 */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 50, 0, 1));      /* engine 0 */
    TEST_ASSERT_EQUAL(E_OK, poke_v2(&c, 50, 200, 1));           /* an engine this firmware does not know */
    TEST_ASSERT_EQUAL(E_OK, poke_v2(NULL, 40, 0, 4));           /* not certified */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(NULL, 52, 1, 4));    /* not certified, but a seed */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(NULL, 50, 1, 1));    /* ... an engine */
    TEST_ASSERT_EQUAL(E_PLAN_META, poke_v2(&c, 40, 0, 4));      /* trials 0 with successes */
    /* model 0 (not recorded) with no uncertainty is a plan */
    pb_sample(&p);
    pb_v2(&p, 0, zero, NULL);
    TEST_ASSERT_EQUAL(E_OK, decode());
    /* the thesis model with its flag */
    pb_sample(&p);
    pb_v2(&p, 1, PB_CALIBRATED_RANGES, NULL);
    TEST_ASSERT_EQUAL(E_OK, decode());
    TEST_ASSERT_EQUAL(PLAN_FLAG_THESIS_MODEL, h.flags & PLAN_FLAG_THESIS_MODEL);
    /* v2 lengths: 60 + 8n */
    pb_sample_v2(&p);
    TEST_ASSERT_EQUAL(E_PLAN_STEP_COUNT, decode_len((uint16_t)(p.len - 8)));
    TEST_ASSERT_EQUAL(E_PLAN_STEP_COUNT, poke(6, 49));
}

static void test_largest_v2_plan(void)
{
    int i;
    pb_begin(&p, 15708, 0, 2000);
    for (i = 0; i < 48; i++)
        pb_step(&p, 5, 1, (uint16_t)(15708 + (i % 2) * 1000), 0, 1000);
    pb_finish(&p);
    TEST_ASSERT_EQUAL(444, pb_v2(&p, 2, PB_CALIBRATED_RANGES, NULL));
    TEST_ASSERT_EQUAL(E_OK, limits());
    TEST_ASSERT_EQUAL(E_PLAN_STEP_COUNT, poke(6, 49)); /* 49 steps would be 452 bytes */
}

/* The n-th (from 0) hex dump of docs/plan-format.md, read from the doc itself: its length. */
static uint16_t doc_dump(int which, uint8_t *buf, uint16_t max)
{
    FILE *f = fopen(PALM_DOCS_DIR "/plan-format.md", "r");
    char line[256];
    uint16_t n = 0;
    int in_dump = 0, seen = -1;
    if (!f)
        return 0;
    while (fgets(line, sizeof line, f)) {
        unsigned off;
        if (strncmp(line, "```text", 7) == 0) {
            in_dump = ++seen == which;
            continue;
        }
        if (in_dump && strncmp(line, "```", 3) == 0)
            break;
        if (in_dump && sscanf(line, "%4x", &off) == 1) {
            char *p = line + 4;
            unsigned b;
            int used;
            TEST_ASSERT_EQUAL(n, off);
            while (sscanf(p, " %2x%n", &b, &used) == 1 && n < max) {
                buf[n++] = (uint8_t)b;
                p += used;
            }
        }
    }
    fclose(f);
    return n;
}

/* The worked examples of docs/plan-format.md decode, with the ids the doc gives. */
static void test_worked_example_of_the_format_doc(void)
{
    uint8_t buf[448];
    uint16_t n = doc_dump(0, buf, sizeof buf);
    struct plan_src src = {buf, 0, 0};
    struct plan_meta m;
    if (n == 0)
        TEST_IGNORE_MESSAGE("docs/plan-format.md not found");
    TEST_ASSERT_EQUAL(56, n);
    src.len = n;
    TEST_ASSERT_EQUAL(E_OK, plan_decode(&src, &h));
    TEST_ASSERT_EQUAL_HEX32(0xFFDE1422u, h.id);
    TEST_ASSERT_EQUAL(3, h.step_count);
    TEST_ASSERT_EQUAL(9599, h.load_phi);
    TEST_ASSERT_EQUAL(E_OK, plan_check_limits(&src, &h, &s));
    /* version 2 */
    src.len = n = doc_dump(1, buf, sizeof buf);
    TEST_ASSERT_EQUAL(84, n);
    TEST_ASSERT_EQUAL(E_OK, plan_decode(&src, &h));
    TEST_ASSERT_EQUAL_HEX32(0x3287B1FDu, h.id);
    TEST_ASSERT_EQUAL(2, h.version);
    TEST_ASSERT_EQUAL(3, h.step_count);
    plan_read_meta(&src, &h, &m);
    TEST_ASSERT_EQUAL(3, m.model);
    TEST_ASSERT_EQUAL(998, m.successes);
    TEST_ASSERT_EQUAL(9927, m.wilson);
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
    RUN_TEST(test_v2_sample_decodes_and_runs_as_v1);
    RUN_TEST(test_v2_meta_is_read);
    RUN_TEST(test_v2_bit_flips_are_crc_errors);
    RUN_TEST(test_v2_corruptions_are_refused);
    RUN_TEST(test_largest_v2_plan);
    return UNITY_END();
}
