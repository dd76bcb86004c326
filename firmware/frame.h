/* Upload framing (docs/protocol.md): <len><seq><payload><crc16 hi><crc16 lo><0x7E>.
 * len counts the whole frame, 5 ... 64; the CRC-16/CCITT-FALSE covers len,
 * seq and payload. After garbage or a corrupt frame the decoder discards
 * bytes up to the next sync byte 0x7E and starts again (Klipper's rule). */
#ifndef FW_FRAME_H
#define FW_FRAME_H

#include <stdint.h>
#include "fw_config.h"

#define FRAME_SYNC 0x7Eu
#define FRAME_MIN 5u
#define FRAME_MAX 64u
#define FRAME_MAX_PAYLOAD (FRAME_MAX - FRAME_MIN)

enum frame_result { FRAME_NONE = 0, FRAME_OK = 1, FRAME_BAD = 2 };

struct frame_rx {
    uint8_t buf[FRAME_MAX];
    uint8_t n;    /* bytes of the frame so far */
    uint8_t skip; /* discarding up to the next sync byte */
};

void frame_rx_reset(struct frame_rx *f);
/* Feed one byte. FRAME_OK: a whole valid frame is in buf (seq buf[1],
 * payload buf + 2, length frame_payload_len); FRAME_BAD: a corrupt frame or
 * garbage was dropped (reported once per bad stretch). */
uint8_t frame_feed(struct frame_rx *f, uint8_t byte);
static inline uint8_t frame_payload_len(const struct frame_rx *f) { return (uint8_t)(f->buf[0] - FRAME_MIN); }
/* Encode a frame into out (FRAME_MAX bytes); returns its length, 0 when the
 * payload is too long. */
uint8_t frame_encode(uint8_t *out, uint8_t seq, const uint8_t *payload, uint8_t plen);

#endif
