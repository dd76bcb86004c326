/* What the console (console.c) and the upload (upload.c) ask fw_poll to do
 * when they return. They change the state of the modules below them
 * (exec, store, settings) directly, but never call into fw.c or into each
 * other: what crosses from one to the other, or needs fw.c's receive path
 * or the active plan, is returned as one of these and carried out by
 * fw_poll before it reads the next byte. The functions return the value
 * as a uint8_t (an enum is 16 bits on the AVR). */
#ifndef FW_ACTION_H
#define FW_ACTION_H

#include "fw_config.h"

enum fw_action {
    FW_ACT_NONE = 0,
    FW_ACT_UPLOAD_BEGIN,   /* `upload` was answered ok: the next bytes are frames (upload_begin) */
    FW_ACT_UPLOAD_END,     /* QUIT or the timeout: the next bytes are console lines again */
    FW_ACT_PLAN_COMMITTED, /* an upload's END committed a plan to storage: make it the active plan */
    FW_ACT_HOME            /* `home` was answered ok: move (or jump) to the home pose */
};

#endif
