/* The upload protocol (docs/protocol.md) against a host written here:
 * corrupted frames (every bit flip), truncation, garbage, duplicated and
 * reordered frames never leave a wrong plan; a bad plan is refused and the
 * old one stays. */
#include <stdio.h>
#include <string.h>
#include <unity.h>
#include "crc.h"
#include "errors.h"
#include "fake_hal.h"
#include "frame.h"
#include "fw.h"
#include "fw_port.h"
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

static void feed_bytes(const uint8_t *b, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        fw_rx_byte(&fw, b[i]);
        fw_poll(&fw);
    }
}

static void feed(const char *s) { feed_bytes((const uint8_t *)s, strlen(s)); }

struct reply {
    uint8_t kind, seq, code;
    uint32_t id;
};

/* Decode the reply frames the device wrote; returns how many (at most max). */
static int replies(struct reply *r, int max)
{
    struct frame_rx rx;
    const char *out = fake_take_output();
    size_t len = fake_taken_len, i;
    int n = 0;
    frame_rx_reset(&rx);
    for (i = 0; i < len && n < max; i++) {
        if (frame_feed(&rx, (uint8_t)out[i]) == FRAME_OK && rx.buf[0] == 12) {
            r[n].seq = rx.buf[1];
            r[n].kind = rx.buf[2];
            r[n].code = rx.buf[3];
            r[n].id = fw_get_u32(&rx.buf[4]);
            n++;
        }
    }
    return n;
}

static uint8_t fr[FRAME_MAX];
static uint8_t frame_len;

static void make(uint8_t seq, const uint8_t *payload, uint8_t n) { frame_len = frame_encode(fr, seq, payload, n); }

static void make_begin(uint8_t seq, uint16_t len, uint32_t id)
{
    uint8_t p[7] = {'B'};
    fw_put_u16(p + 1, len);
    fw_put_u32(p + 3, id);
    make(seq, p, 7);
}

static void make_data(uint8_t seq, const uint8_t *plan, uint16_t off, uint8_t n)
{
    uint8_t p[3 + UP_DATA_MAX] = {'D'};
    fw_put_u16(p + 1, off);
    memcpy(p + 3, plan + off, n);
    make(seq, p, (uint8_t)(3 + n));
}

static void make_cmd(uint8_t seq, char c)
{
    uint8_t p[1];
    p[0] = (uint8_t)c;
    make(seq, p, 1);
}

/* the host's loop for one frame: send, read the reply; on NAK or silence
 * resend after a sync byte. Returns the final reply. */
static struct reply exchange(void)
{
    struct reply r[8];
    int tries, n;
    static const uint8_t sync = FRAME_SYNC;
    uint8_t seq = fr[1];
    for (tries = 0; tries < 5; tries++) {
        feed_bytes(fr, frame_len);
        n = replies(r, 8);
        if (n > 0 && r[n - 1].kind != 'N' && r[n - 1].seq == seq)
            return r[n - 1];
        feed_bytes(&sync, 1);
        replies(r, 8);
    }
    TEST_FAIL_MESSAGE("no ACK after 5 tries");
    return r[0];
}

/* a whole upload, optionally with a mangler called before every frame */
typedef void (*mangler)(uint8_t seq);
static struct reply upload(const uint8_t *plan, uint16_t len, uint32_t id, mangler m)
{
    uint8_t seq = 0;
    uint16_t off;
    struct reply r;
    TEST_ASSERT_EQUAL_STRING("ok\r\n", (feed("upload\n"), fake_take_output()));
    make_begin(seq, len, id);
    if (m)
        m(seq);
    r = exchange();
    TEST_ASSERT_EQUAL('A', r.kind);
    seq++;
    for (off = 0; off < len; off = (uint16_t)(off + UP_DATA_MAX)) {
        uint8_t n = (uint8_t)(len - off < (int)UP_DATA_MAX ? len - off : (int)UP_DATA_MAX);
        make_data(seq, plan, off, n);
        if (m)
            m(seq);
        r = exchange();
        if (r.kind != 'A')
            return r;
        seq++;
    }
    make_cmd(seq, 'E');
    if (m)
        m(seq);
    r = exchange();
    seq++;
    {
        struct reply q;
        make_cmd(seq, 'Q');
        q = exchange();
        TEST_ASSERT_EQUAL('A', q.kind);
    }
    TEST_ASSERT_FALSE(fw.rx.binary);
    return r;
}

static struct pb pa, pbb;
static uint32_t id_of(const struct pb *p) { return crc32_buf(p->buf, (uint16_t)(p->len - 4)); }

static void plans(void)
{
    pb_sample(&pa);
    pb_sample(&pbb);
    pbb.buf[24] = 0x99; /* another plan */
    pb_finish(&pbb);
}

static void test_upload_commits_and_survives_power_cycle(void)
{
    struct reply r;
    plans();
    r = upload(pa.buf, pa.len, id_of(&pa), NULL);
    TEST_ASSERT_EQUAL('A', r.kind);
    TEST_ASSERT_EQUAL_HEX32(id_of(&pa), r.id);
    TEST_ASSERT_EQUAL_HEX32(id_of(&pa), fw.plan.id);
    boot();
    TEST_ASSERT_EQUAL_HEX32(id_of(&pa), fw.plan.id);
    {
        char want[64];
        feed("plan info\n");
        snprintf(want, sizeof want, "plan: id %08X slot 0", (unsigned)id_of(&pa));
        TEST_ASSERT_NOT_NULL(strstr(fake_take_output(), want));
    }
}

/* send every single-bit corruption of the frame first */
static void flip_every_bit(uint8_t seq)
{
    uint8_t good[FRAME_MAX], len = frame_len, i, bit;
    struct reply r[8];
    static const uint8_t sync = FRAME_SYNC;
    (void)seq;
    memcpy(good, fr, len);
    for (i = 0; i < len; i++)
        for (bit = 0; bit < 8; bit++) {
            fr[i] = (uint8_t)(good[i] ^ (1u << bit));
            feed_bytes(fr, len);
            /* a host that heard nothing times out and sends a sync byte */
            feed_bytes(&sync, 1);
            replies(r, 8);
            memcpy(fr, good, len);
        }
}

static void test_every_bit_flip_of_every_frame(void)
{
    struct reply r;
    plans();
    r = upload(pa.buf, pa.len, id_of(&pa), NULL);
    r = upload(pbb.buf, pbb.len, id_of(&pbb), flip_every_bit);
    TEST_ASSERT_EQUAL('A', r.kind);
    TEST_ASSERT_EQUAL_HEX32(id_of(&pbb), fw.plan.id);
    boot();
    TEST_ASSERT_EQUAL_HEX32(id_of(&pbb), fw.plan.id);
}

static void truncate_first(uint8_t seq)
{
    static const uint8_t sync = FRAME_SYNC;
    struct reply r[8];
    (void)seq;
    feed_bytes(fr, (size_t)(frame_len / 2)); /* the line drops the rest */
    feed_bytes(&sync, 1);                   /* host timeout: sync, resend */
    replies(r, 8);
}

static void garbage_first(uint8_t seq)
{
    uint8_t g[40];
    int i;
    struct reply r[8];
    for (i = 0; i < 40; i++)
        g[i] = (uint8_t)(seq * 31 + i * 17 + 3);
    g[7] = FRAME_SYNC;
    g[20] = 12;
    feed_bytes(g, sizeof g);
    replies(r, 8);
}

static void duplicate_first(uint8_t seq)
{
    struct reply r[8];
    int n;
    (void)seq;
    feed_bytes(fr, frame_len); /* sent twice: the first ACK is "lost" */
    n = replies(r, 8);
    TEST_ASSERT_TRUE(n == 1 && r[0].kind != 'N');
}

static uint8_t saved[FRAME_MAX], saved_len;
static void reorder(uint8_t seq)
{
    /* the frame after this one arrives first: a NAK, nothing written */
    struct reply r[8];
    int n;
    uint8_t next[FRAME_MAX];
    if (seq == 0 || fr[2] != 'D')
        return;
    memcpy(saved, fr, frame_len);
    saved_len = frame_len;
    memcpy(next, fr, frame_len);
    next[1] = (uint8_t)(seq + 1);
    {
        uint16_t crc = crc16_buf(next, (uint16_t)(frame_len - 3));
        next[frame_len - 3] = (uint8_t)(crc >> 8);
        next[frame_len - 2] = (uint8_t)crc;
    }
    feed_bytes(next, frame_len);
    n = replies(r, 8);
    TEST_ASSERT_EQUAL(1, n);
    TEST_ASSERT_EQUAL('N', r[0].kind);
    TEST_ASSERT_EQUAL(seq, r[0].seq); /* the expected one */
}

static void test_truncation_garbage_duplicates_reordering(void)
{
    struct reply r;
    plans();
    r = upload(pa.buf, pa.len, id_of(&pa), truncate_first);
    TEST_ASSERT_EQUAL('A', r.kind);
    r = upload(pbb.buf, pbb.len, id_of(&pbb), garbage_first);
    TEST_ASSERT_EQUAL('A', r.kind);
    TEST_ASSERT_EQUAL_HEX32(id_of(&pbb), fw.plan.id);
    r = upload(pa.buf, pa.len, id_of(&pa), duplicate_first);
    TEST_ASSERT_EQUAL('A', r.kind);
    TEST_ASSERT_EQUAL_HEX32(id_of(&pa), fw.plan.id);
    r = upload(pbb.buf, pbb.len, id_of(&pbb), reorder);
    TEST_ASSERT_EQUAL('A', r.kind);
    TEST_ASSERT_EQUAL_HEX32(id_of(&pbb), fw.plan.id);
    boot();
    TEST_ASSERT_EQUAL_HEX32(id_of(&pbb), fw.plan.id);
}

static void test_bad_plans_are_refused_and_the_old_one_stays(void)
{
    struct reply r;
    struct pb bad;
    plans();
    TEST_ASSERT_EQUAL('A', upload(pa.buf, pa.len, id_of(&pa), NULL).kind);
    /* a wrong CRC inside the plan */
    bad = pbb;
    bad.buf[bad.len - 1] ^= 1;
    r = upload(bad.buf, bad.len, id_of(&pbb), NULL);
    TEST_ASSERT_EQUAL('F', r.kind);
    TEST_ASSERT_EQUAL(E_PLAN_CRC, r.code);
    /* a plan that asks for more than the firmware's top speed */
    bad = pbb;
    fw_put_u16(bad.buf + 28 + 6, 5000);
    pb_fix_crc(bad.buf, bad.len);
    r = upload(bad.buf, bad.len, id_of(&bad), NULL);
    TEST_ASSERT_EQUAL('F', r.kind);
    TEST_ASSERT_EQUAL(E_PLAN_SPEED, r.code);
    /* BEGIN announced another plan id */
    r = upload(pbb.buf, pbb.len, id_of(&pbb) ^ 1u, NULL);
    TEST_ASSERT_EQUAL('F', r.kind);
    TEST_ASSERT_EQUAL(E_UP_ID, r.code);
    TEST_ASSERT_EQUAL_HEX32(id_of(&pa), fw.plan.id);
    boot();
    TEST_ASSERT_EQUAL_HEX32(id_of(&pa), fw.plan.id);
}

/* version 2 plans: a bad model or certificate refused (error 32) with the
 * old plan kept; a good one committed, also after a v1 one, and back */
static void test_v2_plans_upload_and_bad_ones_are_refused(void)
{
    struct reply r;
    struct pb v2, bad;
    const struct pb_cert c = {10, 11, 0, 5000, 2}; /* more successes than trials */
    plans();
    TEST_ASSERT_EQUAL('A', upload(pa.buf, pa.len, id_of(&pa), NULL).kind);
    pb_sample(&bad);
    pb_v2(&bad, 3, PB_CALIBRATED_RANGES, &c);
    r = upload(bad.buf, bad.len, id_of(&bad), NULL);
    TEST_ASSERT_EQUAL('F', r.kind);
    TEST_ASSERT_EQUAL(E_PLAN_META, r.code);
    pb_sample(&bad);
    pb_v2(&bad, 7, PB_CALIBRATED_RANGES, NULL); /* no such model */
    r = upload(bad.buf, bad.len, id_of(&bad), NULL);
    TEST_ASSERT_EQUAL('F', r.kind);
    TEST_ASSERT_EQUAL(E_PLAN_META, r.code);
    TEST_ASSERT_EQUAL_HEX32(id_of(&pa), fw.plan.id);
    pb_sample_v2(&v2);
    r = upload(v2.buf, v2.len, id_of(&v2), NULL);
    TEST_ASSERT_EQUAL('A', r.kind);
    TEST_ASSERT_EQUAL_HEX32(id_of(&v2), fw.plan.id);
    TEST_ASSERT_EQUAL(2, fw.plan.version);
    boot();
    TEST_ASSERT_EQUAL_HEX32(id_of(&v2), fw.plan.id);
    TEST_ASSERT_EQUAL(2, fw.plan.version);
    TEST_ASSERT_EQUAL('A', upload(pbb.buf, pbb.len, id_of(&pbb), NULL).kind);
    TEST_ASSERT_EQUAL(1, fw.plan.version);
}

static void test_protocol_errors(void)
{
    struct reply r;
    plans();
    feed("upload\n");
    fake_clear_output();
    make_cmd(0, 'B'); /* BEGIN without its fields */
    r = exchange();
    TEST_ASSERT_EQUAL('F', r.kind);
    TEST_ASSERT_EQUAL(E_UP_FRAME, r.code);
    make_begin(1, 20, 0); /* too short for a plan */
    r = exchange();
    TEST_ASSERT_EQUAL(E_PLAN_SIZE, r.code);
    make_begin(2, pa.len, id_of(&pa));
    TEST_ASSERT_EQUAL('A', exchange().kind);
    make_cmd(3, 'E'); /* END before the data */
    r = exchange();
    TEST_ASSERT_EQUAL('F', r.kind);
    TEST_ASSERT_EQUAL(E_UP_INCOMPLETE, r.code);
    make_cmd(4, 'Z');
    TEST_ASSERT_EQUAL(E_UP_TYPE, exchange().code);
    make_data(5, pa.buf, 0, 10); /* the upload is over: no BEGIN */
    TEST_ASSERT_EQUAL(E_UP_NOT_BEGUN, exchange().code);
    make_cmd(6, 'Q');
    TEST_ASSERT_EQUAL('A', exchange().kind);
    TEST_ASSERT_EQUAL(ST_NONE, fw.st.active);
    feed("\n");
    TEST_ASSERT_EQUAL_STRING("ok\r\n", fake_take_output());
}

static void test_upload_mode_times_out(void)
{
    int i;
    feed("upload\n");
    fake_clear_output();
    for (i = 0; i < 50 * 3 + 5; i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
    TEST_ASSERT_EQUAL_STRING("[upload timeout]\r\n", fake_take_output());
    feed("\n");
    TEST_ASSERT_EQUAL_STRING("ok\r\n", fake_take_output());
}

static void test_upload_refused_while_moving(void)
{
    int i;
    feed("home\n"); /* the outputs come on (they are off after a reset) */
    for (i = 0; i < 1000 && fw_busy(&fw); i++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
    feed("jog left 170\n");
    fake_clear_output();
    feed("upload\n");
    TEST_ASSERT_EQUAL(0, strncmp(fake_take_output(), "error:5 ", 8));
    TEST_ASSERT_FALSE(fw.rx.binary);
}

static void test_power_cut_during_upload_keeps_old_or_new(void)
{
    long n;
    plans();
    for (n = 0; n < pbb.len + 14; n += 3) {
        fake_reset();
        boot();
        TEST_ASSERT_EQUAL('A', upload(pa.buf, pa.len, id_of(&pa), NULL).kind);
        fake_cut_after(n, FAKE_CUT_ERASED);
        /* the device dies: its replies no longer matter, we just push the frames */
        {
            uint8_t seq = 0;
            uint16_t off;
            feed("upload\n");
            make_begin(seq++, pbb.len, id_of(&pbb));
            feed_bytes(fr, frame_len);
            for (off = 0; off < pbb.len; off = (uint16_t)(off + UP_DATA_MAX)) {
                uint8_t k = (uint8_t)(pbb.len - off < (int)UP_DATA_MAX ? pbb.len - off : (int)UP_DATA_MAX);
                make_data(seq++, pbb.buf, off, k);
                feed_bytes(fr, frame_len);
            }
            make_cmd(seq++, 'E');
            feed_bytes(fr, frame_len);
        }
        boot();
        TEST_ASSERT_TRUE(fw.st.active != ST_NONE);
        if (fw.plan.id != id_of(&pa))
            TEST_ASSERT_EQUAL_HEX32(id_of(&pbb), fw.plan.id);
    }
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_upload_commits_and_survives_power_cycle);
    RUN_TEST(test_every_bit_flip_of_every_frame);
    RUN_TEST(test_truncation_garbage_duplicates_reordering);
    RUN_TEST(test_bad_plans_are_refused_and_the_old_one_stays);
    RUN_TEST(test_v2_plans_upload_and_bad_ones_are_refused);
    RUN_TEST(test_protocol_errors);
    RUN_TEST(test_upload_mode_times_out);
    RUN_TEST(test_upload_refused_while_moving);
    RUN_TEST(test_power_cut_during_upload_keeps_old_or_new);
    return UNITY_END();
}
