/* libFuzzer target: the frame decoder and the upload state machine. The
 * first input byte picks the mode: even, the rest goes in as raw bytes
 * (garbage, truncation, resync); odd, the rest is cut into payloads that
 * are framed correctly with running sequence numbers (so the fuzzer
 * reaches BEGIN/DATA/END handling). A valid plan is stored first.
 * Invariants: every FRAME_OK frame has a length in range and a good CRC;
 * after any input the active plan is a plan that decodes and fits the
 * limits: either the one stored first or one the input uploaded whole. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "crc.h"
#include "errors.h"
#include "fake_hal.h"
#include "frame.h"
#include "fw.h"
#include "plan.h"
#include "store.h"

static struct fw fw;

static void check_at(int ok, const char *what, int line)
{
    if (!ok) {
        fprintf(stderr, "%s:%d: invariant failed: %s\n", __FILE__, line, what);
        abort();
    }
}
#define check(x) check_at((x), #x, __LINE__)

static void put_plan(void)
{
    /* a one-step plan: load (90 deg, 0), MOVE to (60 deg, 0) */
    static uint8_t p[40];
    uint32_t c;
    memset(p, 0, sizeof p);
    memcpy(p, "PALM", 4);
    p[4] = 1;
    p[6] = 1;
    p[8] = 1;
    p[9] = 3;
    p[14] = 0x5C; p[15] = 0x3D; /* 15708 */
    p[18] = 0xD0; p[19] = 0x07; /* accel 2000 */
    p[28] = 5;
    p[30] = 0xE8; p[31] = 0x28; /* 10472 */
    p[34] = 0xF4; p[35] = 0x01; /* omega 500 */
    c = crc32_buf(p, 36);
    p[36] = (uint8_t)c; p[37] = (uint8_t)(c >> 8); p[38] = (uint8_t)(c >> 16); p[39] = (uint8_t)(c >> 24);
    store_write(0, p, 40);
    store_init(&fw.st);
    check(store_commit(&fw.st, 0, 40, c) == E_OK);
}

static void feed(uint8_t b)
{
    fw_rx_byte(&fw, b);
    fw_poll(&fw);
    if (fake.out_len > FAKE_OUT_SIZE / 2)
        fake_clear_output();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    struct frame_rx rx;
    size_t i;
    if (size < 1 || size > 8192)
        return 0;
    /* the decoder alone */
    frame_rx_reset(&rx);
    for (i = 0; i < size; i++) {
        if (frame_feed(&rx, data[i]) == FRAME_OK) {
            uint8_t len = rx.buf[0];
            uint16_t crc = crc16_buf(rx.buf, (uint16_t)(len - 3u));
            check(len >= FRAME_MIN && len <= FRAME_MAX);
            check(rx.buf[len - 1u] == FRAME_SYNC);
            check(rx.buf[len - 3u] == (uint8_t)(crc >> 8) && rx.buf[len - 2u] == (uint8_t)crc);
        }
    }
    /* the upload state machine behind it */
    fake_reset();
    fw_init(&fw);
    put_plan();
    fw_reload_plan(&fw);
    for (i = 0; i < 7u; i++)
        feed((uint8_t)"upload\n"[i]); /* upload mode, as a host enters it */
    if ((data[0] & 1u) == 0u) {
        for (i = 1; i < size; i++)
            feed(data[i]);
    } else {
        uint8_t seq = 0, fr[FRAME_MAX], n;
        i = 1;
        while (i < size) {
            uint8_t plen = (uint8_t)(data[i] % (FRAME_MAX_PAYLOAD + 1u));
            uint8_t k;
            i++;
            if (i + plen > size)
                plen = (uint8_t)(size - i);
            n = frame_encode(fr, seq++, data + i, plen);
            i += plen;
            for (k = 0; k < n; k++)
                feed(fr[k]);
        }
    }
    /* whatever happened, the active plan is a whole, valid plan */
    store_init(&fw.st);
    check(fw.st.active != ST_NONE);
    {
        struct plan_src src = {NULL, store_slot_base(fw.st.active), fw.st.len[fw.st.active]};
        struct plan_hdr h;
        check(plan_decode(&src, &h) == E_OK);
        check(plan_check_limits(&src, &h, &fw.set) == E_OK);
    }
    return 0;
}
