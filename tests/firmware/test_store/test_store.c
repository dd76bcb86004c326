/* Storage: settings in two copies and plans in two slots survive a power
 * cut at every byte of a save or an upload; writes skip unchanged bytes. */
#include <string.h>
#include <unity.h>
#include "crc.h"
#include "errors.h"
#include "fake_hal.h"
#include "fw.h"
#include "fw_port.h"
#include "plan.h"
#include "settings.h"
#include "store.h"
#include "test_support.h"

static struct fw fw;

void setUp(void) { fake_reset(); }
void tearDown(void) {}

static void boot(void)
{
    fake_power_cycle();
    fw_init(&fw);
}

/* What the upload protocol does, without the framing: stream the plan
 * into the upload slot, check it, commit. */
static uint8_t store_plan(const uint8_t *plan, uint16_t len)
{
    uint8_t slot = store_upload_slot(&fw.st), err;
    struct plan_src src = {NULL, store_slot_base(slot), len};
    struct plan_hdr h;
    err = store_write(store_slot_base(slot), plan, len);
    if (err != E_OK)
        return err;
    err = plan_decode(&src, &h);
    if (err != E_OK)
        return err;
    err = store_commit(&fw.st, slot, len, h.id);
    if (err == E_OK)
        fw_reload_plan(&fw);
    return err;
}

static void make_plan(struct pb *p, uint16_t variant)
{
    pb_sample(p);
    p->buf[24] = (uint8_t)variant; /* margin_min: a different plan, same steps */
    p->buf[25] = (uint8_t)(variant >> 8);
    pb_finish(p);
}

static uint32_t plan_id(const struct pb *p) { return crc32_buf(p->buf, (uint16_t)(p->len - 4)); }

static void test_fresh_storage_gives_defaults_and_no_plan(void)
{
    struct settings d;
    boot();
    settings_defaults(&d);
    TEST_ASSERT_EQUAL_MEMORY(&d, &fw.set, sizeof d);
    TEST_ASSERT_EQUAL(ST_NONE, fw.st.active);
}

static void test_settings_round_trip_and_alternate_copies(void)
{
    boot();
    fw.set.cal[0].p1 = 4400;
    TEST_ASSERT_EQUAL(E_OK, store_save_settings(&fw.st, &fw.set));
    TEST_ASSERT_EQUAL(0, fw.st.set_copy);
    fw.set.cal[0].p1 = 4410;
    TEST_ASSERT_EQUAL(E_OK, store_save_settings(&fw.st, &fw.set));
    TEST_ASSERT_EQUAL(1, fw.st.set_copy);
    boot();
    TEST_ASSERT_EQUAL(4410, fw.set.cal[0].p1);
    TEST_ASSERT_EQUAL(2, fw.st.set_seq);
}

static void test_settings_record_uses_a_real_crc(void)
{
    uint8_t rec[SETTINGS_RECORD_SIZE];
    struct settings s, t;
    uint16_t seq;
    int i, bit;
    settings_defaults(&s);
    settings_encode(&s, 7, rec);
    TEST_ASSERT_EQUAL(E_OK, settings_decode(rec, &t, &seq));
    TEST_ASSERT_EQUAL(7, seq);
    /* every single-bit error, and swapping two bytes (which a sum misses) */
    for (i = 0; i < (int)SETTINGS_RECORD_SIZE; i++)
        for (bit = 0; bit < 8; bit++) {
            rec[i] ^= (uint8_t)(1u << bit);
            TEST_ASSERT_TRUE(settings_decode(rec, &t, &seq) != E_OK);
            rec[i] ^= (uint8_t)(1u << bit);
        }
    {
        uint8_t x = rec[4];
        rec[4] = rec[6];
        rec[6] = x;
        TEST_ASSERT_TRUE(settings_decode(rec, &t, &seq) != E_OK);
    }
    /* a version this firmware does not know is not read as this one */
    settings_encode(&s, 7, rec);
    rec[1] = 3;
    fw_put_u32(rec + 44, crc32_buf(rec, 44));
    TEST_ASSERT_EQUAL(SET_BAD_VERSION, settings_decode(rec, &t, &seq));
}

/* The record byte by byte as settings.h documents it (a field-by-field
 * reading of the comment, not of settings.c), with every field distinct. */
static void test_settings_record_layout(void)
{
    static const uint16_t w[20] = {0x0102, 0x0304, 0x0506, 0x0708, 0x090A, 0x0B0C, 0x1112, 0x1314, 0x1516, 0x1718,
                                   0x191A, 0x1B1C, 0x2122, 0x2324, 0x2526, 0x2728, 0x292A, 0x2B2C, 0x3132, 0x3334};
    uint8_t rec[SETTINGS_RECORD_SIZE], want[SETTINGS_RECORD_SIZE];
    struct settings s, t;
    uint16_t seq;
    int i, ch;
    for (ch = 0; ch < 2; ch++) {
        s.cal[ch].a0 = (int16_t)w[6 * ch + 0];
        s.cal[ch].p0 = w[6 * ch + 1];
        s.cal[ch].a1 = (int16_t)w[6 * ch + 2];
        s.cal[ch].p1 = w[6 * ch + 3];
        s.cal[ch].lo = (int16_t)w[6 * ch + 4];
        s.cal[ch].hi = (int16_t)w[6 * ch + 5];
    }
    s.phi_min = w[12];
    s.omega_max = w[13];
    s.accel_max = w[14];
    s.jog_omega = w[15];
    s.jog_accel = w[16];
    s.tick_hz = w[17];
    s.start_edge = w[18];
    s.debounce_ms = w[19];
    memset(want, 0, sizeof want);
    want[0] = SETTINGS_MAGIC;
    want[1] = SETTINGS_VERSION;
    want[2] = 0x34;
    want[3] = 0x12;
    for (i = 0; i < 20; i++) {
        want[4 + 2 * i] = (uint8_t)(w[i] & 0xFFu);
        want[5 + 2 * i] = (uint8_t)(w[i] >> 8);
    }
    fw_put_u32(want + 44, crc32_buf(want, 44));
    settings_encode(&s, 0x1234, rec);
    TEST_ASSERT_EQUAL_INT(0, memcmp(want, rec, sizeof rec));
    /* a usable record decodes back field by field */
    settings_defaults(&s);
    s.cal[1].p1 = 3651;
    s.jog_accel = 4001;
    s.start_edge = SETTINGS_START_FALLING;
    s.debounce_ms = 35;
    settings_encode(&s, 9, rec);
    TEST_ASSERT_EQUAL(SET_OK, settings_decode(rec, &t, &seq));
    TEST_ASSERT_EQUAL_INT(0, memcmp(&s, &t, sizeof s));
    TEST_ASSERT_EQUAL(9, seq);
}

/* A v1 record, byte by byte as the v1 firmware wrote it (settings.h: the
 * same layout up to byte 39, bytes 40..43 zero), with a calibration of its
 * own and limits the v1 firmware allowed but the rig does not. */
static void v1_record(uint8_t *rec, uint16_t seq)
{
    static const uint16_t w[18] = {/* left: a0, p0, a1, p1, lo, hi */ 15708, 2925, 31416, 4480, 1745, 31418,
                                   /* right */ 0, 2060, 15708, 3636, (uint16_t)-2, 26180,
                                   /* phi_min 0.01 rad, omega, accel, jog, jog accel, tick */ 100, 2500, 40000,
                                   900, 3000, 100};
    int i;
    memset(rec, 0, SETTINGS_RECORD_SIZE);
    rec[0] = SETTINGS_MAGIC;
    rec[1] = 1;
    fw_put_u16(rec + 2, seq);
    for (i = 0; i < 18; i++)
        fw_put_u16(rec + 4 + 2 * i, w[i]);
    fw_put_u32(rec + 44, crc32_buf(rec, 44));
}

static void test_a_v1_record_keeps_its_calibration(void)
{
    uint8_t rec[SETTINGS_RECORD_SIZE];
    struct settings t;
    uint16_t seq;
    v1_record(rec, 5);
    TEST_ASSERT_EQUAL(SET_MIGRATED, settings_decode(rec, &t, &seq));
    TEST_ASSERT_EQUAL(5, seq);
    TEST_ASSERT_EQUAL(2925, t.cal[0].p0);
    TEST_ASSERT_EQUAL(4480, t.cal[0].p1);
    TEST_ASSERT_EQUAL(2060, t.cal[1].p0);
    TEST_ASSERT_EQUAL(3636, t.cal[1].p1);
    TEST_ASSERT_EQUAL(2500, t.omega_max);
    TEST_ASSERT_EQUAL(100, t.tick_hz);
    /* into the rig's hard limits: phi_min to the floor, the travel inside */
    TEST_ASSERT_EQUAL(FW_RIG_PHI_MIN, t.phi_min);
    TEST_ASSERT_EQUAL(FW_RIG_LEFT_MIN, t.cal[0].lo);
    TEST_ASSERT_EQUAL(31416, t.cal[0].hi);
    TEST_ASSERT_EQUAL(0, t.cal[1].lo);
    /* the v2 fields at their defaults */
    TEST_ASSERT_EQUAL(SETTINGS_START_OFF, t.start_edge);
    TEST_ASSERT_EQUAL(20, t.debounce_ms);
    /* in storage: loaded, reported, and a save stores it as v2 in the other copy */
    memcpy(fake.storage + ST_SET_BASE, rec, sizeof rec);
    boot();
    TEST_ASSERT_EQUAL(2925, fw.set.cal[0].p0);
    TEST_ASSERT_EQUAL(A_NONE, fw.alarm);
    TEST_ASSERT_NOT_NULL(strstr(fake.out, "[settings: v1 record migrated ('save' stores it as v2)]"));
    TEST_ASSERT_EQUAL(E_OK, store_save_settings(&fw.st, &fw.set));
    TEST_ASSERT_EQUAL(1, fw.st.set_copy);
    TEST_ASSERT_EQUAL(SETTINGS_VERSION, fake.storage[ST_SET_BASE + SETTINGS_RECORD_SIZE + 1]);
    boot();
    TEST_ASSERT_EQUAL(2925, fw.set.cal[0].p0);
    TEST_ASSERT_EQUAL(6, fw.st.set_seq);
    TEST_ASSERT_NULL(strstr(fake.out, "[settings"));
}

/* What store_load_settings says about the two copies. */
static void test_why_settings_were_not_loaded(void)
{
    uint8_t rec[SETTINGS_RECORD_SIZE];
    struct settings s;
    boot();
    TEST_ASSERT_EQUAL(SET_NONE, store_load_settings(&fw.st, &s));
    settings_defaults(&s);
    settings_encode(&s, 1, rec);
    rec[10] ^= 0x40u;
    memcpy(fake.storage + ST_SET_BASE, rec, sizeof rec);
    TEST_ASSERT_EQUAL(SET_BAD_CRC, store_load_settings(&fw.st, &s));
    rec[10] ^= 0x40u;
    rec[1] = 9;
    fw_put_u32(rec + 44, crc32_buf(rec, 44));
    memcpy(fake.storage + ST_SET_BASE + SETTINGS_RECORD_SIZE, rec, sizeof rec);
    TEST_ASSERT_EQUAL(SET_BAD_VERSION, store_load_settings(&fw.st, &s));
    settings_defaults(&s);
    s.phi_min = 100; /* below the rig's floor: a v2 record never holds it */
    settings_encode(&s, 2, rec);
    memcpy(fake.storage + ST_SET_BASE, rec, sizeof rec);
    TEST_ASSERT_EQUAL(SET_BAD_VALUES, store_load_settings(&fw.st, &s));
    settings_defaults(&s);
    settings_encode(&s, 3, rec);
    memcpy(fake.storage + ST_SET_BASE, rec, sizeof rec);
    TEST_ASSERT_EQUAL(SET_OK, store_load_settings(&fw.st, &s)); /* one good copy is enough */
}

static void test_unchanged_bytes_are_not_rewritten(void)
{
    long before;
    boot();
    TEST_ASSERT_EQUAL(E_OK, store_save_settings(&fw.st, &fw.set)); /* copy A, seq 1 */
    TEST_ASSERT_EQUAL(E_OK, store_save_settings(&fw.st, &fw.set)); /* copy B, seq 2 */
    before = fake.writes;
    TEST_ASSERT_EQUAL(E_OK, store_save_settings(&fw.st, &fw.set)); /* copy A again, seq 3 */
    /* only the sequence number and the CRC changed */
    TEST_ASSERT_TRUE(fake.writes - before <= 6);
    TEST_ASSERT_TRUE(fake.writes - before >= 1);
    before = fake.writes;
    TEST_ASSERT_EQUAL(E_OK, store_write(0, fake.storage, 448));
    TEST_ASSERT_EQUAL(before, fake.writes);
}

static void cut_settings_at(long n, int mode)
{
    struct settings old, neu;
    fake_reset();
    boot();
    fw.set.cal[1].p0 = 2060;
    TEST_ASSERT_EQUAL(E_OK, store_save_settings(&fw.st, &fw.set));
    fw.set.cal[1].p0 = 2070;
    TEST_ASSERT_EQUAL(E_OK, store_save_settings(&fw.st, &fw.set));
    old = fw.set;
    neu = old;
    neu.cal[1].p0 = 2080;
    neu.jog_omega = 1500;
    fake_cut_after(n, mode);
    store_save_settings(&fw.st, &neu);
    boot();
    /* old or new, never the defaults, never a mixture */
    if (memcmp(&fw.set, &old, sizeof old) != 0)
        TEST_ASSERT_EQUAL_MEMORY(&neu, &fw.set, sizeof neu);
}

static void test_power_cut_at_every_byte_of_a_settings_save(void)
{
    long n;
    int mode;
    for (mode = 0; mode < 3; mode++)
        for (n = 0; n <= (long)SETTINGS_RECORD_SIZE; n++)
            cut_settings_at(n, mode);
}

static void test_two_slots_and_generations(void)
{
    struct pb a, b, c;
    make_plan(&a, 1);
    make_plan(&b, 2);
    make_plan(&c, 3);
    boot();
    TEST_ASSERT_EQUAL(E_OK, store_plan(a.buf, a.len));
    TEST_ASSERT_EQUAL(0, fw.st.active);
    TEST_ASSERT_EQUAL(E_OK, store_plan(b.buf, b.len));
    TEST_ASSERT_EQUAL(1, fw.st.active);
    TEST_ASSERT_EQUAL(E_OK, store_plan(c.buf, c.len));
    TEST_ASSERT_EQUAL(0, fw.st.active);
    boot();
    TEST_ASSERT_EQUAL(0, fw.st.active);
    TEST_ASSERT_EQUAL_HEX32(plan_id(&c), fw.plan.id);
    TEST_ASSERT_EQUAL(3, fw.st.gen[0]);
}

static void test_generation_wraps(void)
{
    struct pb a, b;
    uint8_t m[ST_META_SIZE];
    make_plan(&a, 1);
    make_plan(&b, 2);
    boot();
    TEST_ASSERT_EQUAL(E_OK, store_plan(a.buf, a.len));
    /* force slot 0's generation to 0xFFFF: the next commit is generation 0 */
    store_read(ST_META_BASE, m, ST_META_SIZE);
    m[2] = 0xFF;
    m[3] = 0xFF;
    fw_put_u16(m + 10, crc16_buf(m, 10));
    store_write(ST_META_BASE, m, ST_META_SIZE);
    boot();
    TEST_ASSERT_EQUAL(E_OK, store_plan(b.buf, b.len));
    TEST_ASSERT_EQUAL(0, fw.st.gen[1]);
    boot();
    TEST_ASSERT_EQUAL(1, fw.st.active); /* 0 is newer than 0xFFFF */
}

/* Cut the power at write n of an upload of plan B over a store holding A
 * (and an older plan in the other slot); after a reboot the active plan is
 * A or, if the commit finished, B. */
static void cut_upload_at(long n, int mode, int other_slot_used)
{
    struct pb a, b, z;
    uint32_t got;
    fake_reset();
    make_plan(&z, 9);
    make_plan(&a, 10);
    make_plan(&b, 11);
    boot();
    if (other_slot_used)
        TEST_ASSERT_EQUAL(E_OK, store_plan(z.buf, z.len));
    TEST_ASSERT_EQUAL(E_OK, store_plan(a.buf, a.len));
    fake_cut_after(n, mode);
    store_plan(b.buf, b.len);
    boot();
    TEST_ASSERT_TRUE(fw.st.active != ST_NONE);
    got = fw.plan.id;
    if (got != plan_id(&a))
        TEST_ASSERT_EQUAL_HEX32(plan_id(&b), got);
    /* and the active plan's bytes are all there */
    {
        uint8_t buf[448];
        store_read(store_slot_base(fw.st.active), buf, fw.st.len[fw.st.active]);
        TEST_ASSERT_EQUAL_MEMORY(got == plan_id(&a) ? a.buf : b.buf, buf, a.len);
    }
}

static void test_power_cut_at_every_byte_of_an_upload(void)
{
    long n, total;
    int mode;
    struct pb b;
    make_plan(&b, 11);
    /* plan bytes + meta bytes is the most an upload writes */
    total = b.len + ST_META_SIZE;
    for (mode = 0; mode < 3; mode++)
        for (n = 0; n <= total; n++) {
            cut_upload_at(n, mode, 0);
            cut_upload_at(n, mode, 1);
        }
}

static void test_corrupt_active_slot_falls_back_to_the_other(void)
{
    struct pb a, b;
    make_plan(&a, 1);
    make_plan(&b, 2);
    boot();
    TEST_ASSERT_EQUAL(E_OK, store_plan(a.buf, a.len));
    TEST_ASSERT_EQUAL(E_OK, store_plan(b.buf, b.len));
    fake.storage[store_slot_base(1) + 40] ^= 0x10; /* a bit rots in B */
    boot();
    TEST_ASSERT_EQUAL(0, fw.st.active);
    TEST_ASSERT_EQUAL_HEX32(plan_id(&a), fw.plan.id);
}

static void test_layout_fits_the_atmega328p_eeprom(void)
{
    TEST_ASSERT_TRUE(FW_STORAGE_NEEDED <= 1024u);
    TEST_ASSERT_EQUAL(448, ST_SLOT_SIZE);
    TEST_ASSERT_TRUE(ST_META_BASE >= 2u * ST_SLOT_SIZE);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_fresh_storage_gives_defaults_and_no_plan);
    RUN_TEST(test_settings_round_trip_and_alternate_copies);
    RUN_TEST(test_settings_record_uses_a_real_crc);
    RUN_TEST(test_unchanged_bytes_are_not_rewritten);
    RUN_TEST(test_power_cut_at_every_byte_of_a_settings_save);
    RUN_TEST(test_two_slots_and_generations);
    RUN_TEST(test_generation_wraps);
    RUN_TEST(test_power_cut_at_every_byte_of_an_upload);
    RUN_TEST(test_corrupt_active_slot_falls_back_to_the_other);
    RUN_TEST(test_layout_fits_the_atmega328p_eeprom);
    RUN_TEST(test_settings_record_layout);
    RUN_TEST(test_a_v1_record_keeps_its_calibration);
    RUN_TEST(test_why_settings_were_not_loaded);
    return UNITY_END();
}
