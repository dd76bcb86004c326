/* The upload state machine (docs/protocol.md): BEGIN, DATA..., END, QUIT,
 * stop-and-wait with sequence numbers. Plan bytes stream into the inactive
 * slot as they arrive; END checks the whole plan (CRC-32, format, limits)
 * read back from storage, and only then writes the slot's meta (commit).
 * fw_poll feeds it the bytes of upload mode and carries out what it
 * returns: the committed plan made active, the end of upload mode. */
#include "upload.h"
#include "crc.h"
#include "errors.h"
#include "fw.h"
#include "fw_port.h"
#include "hal.h"

/* a DATA frame of UP_DATA_MAX plan bytes fits a frame (kind, offset u16, data) */
typedef char up_data_fits_a_frame[(3u + UP_DATA_MAX <= FRAME_MAX_PAYLOAD) ? 1 : -1];

#define UP_ACK 'A'
#define UP_NAK 'N'
#define UP_FAIL 'F'

static void send_frame(struct fw *fw, uint8_t seq, const uint8_t *payload)
{
    uint8_t fr[FRAME_MIN + 7u];
    uint8_t i, n;
    uint16_t crc;
    /* frame_encode inlined for a 7-byte payload, to keep the stack small */
    n = (uint8_t)(FRAME_MIN + 7u);
    fr[0] = n;
    fr[1] = seq;
    for (i = 0; i < 7u; i++)
        fr[2u + i] = payload[i];
    crc = crc16_buf(fr, (uint16_t)(n - 3u));
    fr[n - 3u] = (uint8_t)(crc >> 8);
    fr[n - 2u] = (uint8_t)(crc & 0xFFu);
    fr[n - 1u] = FRAME_SYNC;
    out_flush(&fw->out);
    hal_serial_write(fr, n);
}

static void send_reply(struct fw *fw) { send_frame(fw, fw->up.reply_seq, fw->up.reply); }

/* ACK and FAIL are kept to answer a duplicate of the same frame again; a NAK
 * is sent and forgotten. */
static void reply(struct fw *fw, uint8_t kind, uint8_t seq, uint8_t code, uint32_t id)
{
    struct upload *u = &fw->up;
    uint8_t pl[7];
    pl[0] = kind;
    pl[1] = code;
    fw_put_u32(&pl[2], id);
    pl[6] = 0;
    if (kind == UP_NAK) {
        send_frame(fw, seq, pl);
        return;
    }
    for (code = 0; code < 7u; code++)
        u->reply[code] = pl[code];
    u->reply_seq = seq;
    u->have_reply = 1;
    send_reply(fw);
}

void upload_begin(struct fw *fw)
{
    struct upload *u = &fw->up;
    frame_rx_reset(&u->rx);
    u->begun = 0;
    u->expect_seq = 0;
    u->have_reply = 0;
    u->received = 0;
    u->total = 0;
    u->last_ms = fw->ex.uptime.ms;
}

uint8_t upload_poll(struct fw *fw)
{
    if ((uint32_t)(fw->ex.uptime.ms - fw->up.last_ms) <= UP_TIMEOUT_MS)
        return FW_ACT_NONE;
    fw->up.begun = 0;
    out_rom(&fw->out, FW_STR("[upload timeout]"));
    out_nl(&fw->out);
    return FW_ACT_UPLOAD_END;
}

/* END: the whole plan, read back from the slot; E_OK when it is committed
 * (fw_poll then makes it the active plan). */
static FW_NOINLINE uint8_t finish(struct fw *fw, uint32_t *id)
{
    FW_OPAQUE(fw); /* smaller: fields relative to fw */
    struct upload *u = &fw->up;
    struct plan_src src;
    struct plan_hdr h;
    uint8_t err;
    if (!u->begun)
        return E_UP_NOT_BEGUN;
    if (u->received != u->total)
        return E_UP_INCOMPLETE;
    src.ram = 0;
    src.base = store_slot_base(u->slot);
    src.len = u->total;
    err = plan_decode(&src, &h);
    if (err != E_OK)
        return err;
    if (h.id != u->id)
        return E_UP_ID;
    err = plan_check_limits(&src, &h, &fw->set);
    if (err != E_OK)
        return err;
    err = store_commit(&fw->st, u->slot, u->total, h.id);
    if (err != E_OK)
        return err;
    *id = h.id;
    u->begun = 0;
    return E_OK;
}

static uint8_t handle_frame(struct fw *fw)
{
    struct upload *u = &fw->up;
    uint8_t seq = u->rx.buf[1];
    const uint8_t *p = &u->rx.buf[2];
    uint8_t plen = frame_payload_len(&u->rx);
    uint8_t err = E_OK;
    uint32_t id = 0;
    uint8_t a = FW_ACT_NONE;

    u->last_ms = fw->ex.uptime.ms;
    if (seq != u->expect_seq) {
        if (u->have_reply && seq == u->reply_seq)
            send_reply(fw); /* a duplicate: our reply was lost */
        else
            reply(fw, UP_NAK, u->expect_seq, E_UP_SEQUENCE, 0);
        return FW_ACT_NONE;
    }
    if (plen == 0u) {
        reply(fw, UP_FAIL, seq, E_UP_TYPE, 0);
        u->expect_seq++;
        return FW_ACT_NONE;
    }
    switch (p[0]) {
    case 'B':
        if (plen != 7u) {
            err = E_UP_FRAME;
            break;
        }
        u->total = fw_get_u16(p + 1);
        u->id = fw_get_u32(p + 3);
        if (u->total < PLAN_MIN_SIZE || u->total > PLAN_MAX_SIZE) {
            err = E_PLAN_SIZE;
            break;
        }
        u->slot = store_upload_slot(&fw->st);
        u->received = 0;
        u->begun = 1;
        break;
    case 'D': {
        uint16_t off;
        uint8_t n;
        if (!u->begun) {
            err = E_UP_NOT_BEGUN;
            break;
        }
        if (plen < 4u) {
            err = E_UP_FRAME;
            break;
        }
        off = fw_get_u16(p + 1);
        n = (uint8_t)(plen - 3u);
        if (off != u->received || (uint16_t)(off + n) > u->total) {
            err = E_UP_OFFSET;
            break;
        }
        err = store_write((uint16_t)(store_slot_base(u->slot) + off), p + 3, n);
        if (err == E_OK)
            u->received = (uint16_t)(u->received + n);
        break;
    }
    case 'E':
        err = finish(fw, &id);
        a = FW_ACT_PLAN_COMMITTED; /* when err is E_OK */
        break;
    case 'Q':
        reply(fw, UP_ACK, seq, E_OK, 0);
        u->begun = 0;
        return FW_ACT_UPLOAD_END;
    default:
        err = E_UP_TYPE;
        break;
    }
    u->expect_seq++;
    if (err != E_OK) {
        u->begun = 0; /* this upload is over; the old plan stays */
        reply(fw, UP_FAIL, seq, err, 0);
        return FW_ACT_NONE;
    }
    reply(fw, UP_ACK, seq, E_OK, id);
    return a;
}

uint8_t upload_byte(struct fw *fw, uint8_t byte)
{
    uint8_t r = frame_feed(&fw->up.rx, byte);
    if (r == FRAME_OK)
        return handle_frame(fw);
    if (r == FRAME_BAD)
        reply(fw, UP_NAK, fw->up.expect_seq, E_UP_FRAME, 0);
    return FW_ACT_NONE;
}
