/* The firmware core as a whole: one struct holding each module's state,
 * and the three entry points a board calls. A board's main is:
 *
 *     static struct fw fw;
 *     ... set up hardware, start the watchdog ...
 *     fw_init(&fw);                      // loads settings and plan, prints the banner
 *     receive interrupt:  fw_rx_byte(&fw, UDR0);
 *     main loop:          fw_poll(&fw); if (tick due) fw_tick(&fw);
 */
#ifndef FW_FW_H
#define FW_FW_H

#include <stdint.h>
#include "fw_config.h"
#include "console.h"
#include "exec.h"
#include "out.h"
#include "plan.h"
#include "settings.h"
#include "store.h"
#include "upload.h"

#define FW_VERSION "0.1.0"

/* real-time characters caught by fw_rx_byte in console mode */
#define RT_CHAR_STATUS '?'
#define RT_CHAR_HOLD '!'
#define RT_CHAR_RESUME '~'
#define RT_CHAR_STOP 0x18u /* Ctrl-X */

struct rx_ring {
    volatile uint8_t buf[FW_RX_SIZE];
    volatile uint8_t head, tail;
    volatile uint8_t lost;     /* bytes dropped because the ring was full (counted by fw_rx_byte) */
    uint8_t lost_seen;         /* ... of which fw_poll has reported */
    volatile uint8_t rt_status, rt_hold, rt_resume, rt_stop; /* real-time requests, one byte each
                                                                 so the interrupt never races a clear */
    volatile uint8_t binary;   /* upload mode: no real-time characters */
};

struct fw {  /* members in the order that gives the smallest AVR code (the settings last: 94 bytes less than first) */
    struct store st;
    struct exec ex;
    struct rx_ring rx;
    struct console con;
    struct upload up;
    struct out out;
    struct plan_hdr plan;  /* the active plan (valid when st.active != ST_NONE) */
    struct settings set;
};

/* Load settings and plan, put the palms at the home pose, start the tick. */
void fw_init(struct fw *fw);
/* One received byte; safe to call from the receive interrupt. */
void fw_rx_byte(struct fw *fw, uint8_t byte);
/* Handle received bytes, real-time requests and events; call often. */
void fw_poll(struct fw *fw);
/* The periodic tick (hal_tick_set_rate). */
void fw_tick(struct fw *fw);
/* Is something moving (the host board runs ticks back to back then)? */
uint8_t fw_busy(const struct fw *fw);
/* Free bytes in the receive ring, for boards with flow control (USB, a
 * pseudo-terminal): they may hold bytes back instead of overrunning it. */
uint8_t fw_rx_room(const struct fw *fw);
/* Decode the active storage slot's plan header into fw->plan; a slot that
 * fails the format check is dropped in favour of the other. fw_init and
 * fw_poll (after an upload committed a plan) call it; so do tests that
 * write the storage directly. */
void fw_reload_plan(struct fw *fw);

#endif
