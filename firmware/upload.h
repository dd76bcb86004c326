/* The upload state machine (docs/protocol.md): BEGIN, DATA..., END, QUIT,
 * stop-and-wait with sequence numbers, into the inactive storage slot.
 * Called by fw_poll only, while the receive path is in upload mode; entering
 * and leaving that mode, and loading a committed plan, are fw.c's
 * (actions, fw_action.h). */
#ifndef FW_UPLOAD_H
#define FW_UPLOAD_H

#include <stdint.h>
#include "frame.h"
#include "fw_action.h"
#include "fw_config.h"

struct fw;

struct upload {
    struct frame_rx rx;
    uint8_t begun;
    uint8_t expect_seq;
    uint8_t slot;
    uint16_t total;
    uint16_t received;
    uint32_t id;
    uint8_t have_reply;
    uint8_t reply_seq;
    uint8_t reply[7];   /* kind, code, id u32, spare */
    uint32_t last_ms;   /* time of the last valid frame */
};

/* A new upload session: no frame yet, sequence 0, the timeout from now. */
void upload_begin(struct fw *fw);
/* One received byte in upload mode. FW_ACT_PLAN_COMMITTED after an END
 * that committed a plan (its ACK sent), FW_ACT_UPLOAD_END after QUIT. */
uint8_t upload_byte(struct fw *fw, uint8_t byte);
/* FW_ACT_UPLOAD_END (and `[upload timeout]` printed) when no valid frame
 * came for UP_TIMEOUT_MS. */
uint8_t upload_poll(struct fw *fw);

#endif
