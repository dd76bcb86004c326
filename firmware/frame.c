#include "frame.h"
#include "crc.h"

void frame_rx_reset(struct frame_rx *f)
{
    f->n = 0;
    f->skip = 0;
}

uint8_t frame_feed(struct frame_rx *f, uint8_t byte)
{
    uint8_t len;
    uint16_t crc;
    if (f->skip) {
        if (byte == FRAME_SYNC)
            f->skip = 0;
        return FRAME_NONE;
    }
    if (f->n == 0u) {
        if (byte == FRAME_SYNC)
            return FRAME_NONE; /* idle sync bytes between frames */
        if (byte < FRAME_MIN || byte > FRAME_MAX) {
            f->skip = 1;
            return FRAME_BAD;
        }
    }
    f->buf[f->n++] = byte;
    len = f->buf[0];
    if (f->n < len)
        return FRAME_NONE;
    f->n = 0;
    if (f->buf[len - 1u] != FRAME_SYNC) {
        f->skip = 1;
        return FRAME_BAD;
    }
    crc = crc16_buf(f->buf, (uint16_t)(len - 3u));
    if ((uint8_t)(crc >> 8) != f->buf[len - 3u] || (uint8_t)(crc & 0xFFu) != f->buf[len - 2u])
        return FRAME_BAD; /* ended on a sync byte: already aligned */
    return FRAME_OK;
}

uint8_t frame_encode(uint8_t *out, uint8_t seq, const uint8_t *payload, uint8_t plen)
{
    uint8_t len = (uint8_t)(plen + FRAME_MIN), i;
    uint16_t crc;
    if (plen > FRAME_MAX_PAYLOAD)
        return 0;
    out[0] = len;
    out[1] = seq;
    for (i = 0; i < plen; i++)
        out[2u + i] = payload[i];
    crc = crc16_buf(out, (uint16_t)(len - 3u));
    out[len - 3u] = (uint8_t)(crc >> 8);
    out[len - 2u] = (uint8_t)(crc & 0xFFu);
    out[len - 1u] = FRAME_SYNC;
    return len;
}
