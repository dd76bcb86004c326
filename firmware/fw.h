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

#define FW_VERSION "0.2.0"
#ifndef FW_BOARD
#ifdef __AVR__
#define FW_BOARD "uno" /* the name `version` reports; a board may set it (-DFW_BOARD=\"name\") */
#else
#define FW_BOARD "host"
#endif
#endif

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

/* The start input (debounced) and the outputs last written (FW_LINE_IO). */
struct line {
    uint8_t raw;          /* the input's level at the last look */
    uint8_t level;        /* its debounced level */
    uint32_t since_ms;    /* uptime when raw last changed */
    uint8_t outputs;      /* bit 0 ready, bit 1 fault, as last given to hal_line_outputs; 0xFF: never */
};

struct fw {  /* members in the order that gives the smallest AVR code (the settings last: 94 bytes less than first) */
    struct store st;
    struct exec ex;
    struct rx_ring rx;
    struct console con;
    struct upload up;
    struct out out;
    struct plan_hdr plan;  /* the active plan (valid when st.active != ST_NONE) */
    uint8_t alarm;         /* the alarm in effect (errors.h, FW_ALARM_LIST), A_NONE when none */
    uint8_t reset_cause;   /* FW_RESET_* (hal.h) of the last reset, for the banner */
    uint8_t late;          /* ticks that ran late during the motion under way (FW_LATE_TICKS_MAX) */
    uint8_t skip;          /* ticks of a backlog that only count the time (fw_tick_late) */
    uint8_t moved;         /* something moved at the last tick */
    uint8_t set_found;     /* what store_load_settings found at power-up (SET_*), for fw_banner */
#if FW_LINE_IO
    struct line line;
#endif
    struct settings set;
};

/* Load settings and plan, the outputs off (no pulses until `home` or
 * `run`), the banner with the reset cause (hal_reset_cause); an alarm
 * after a reset in motion, a watchdog or brown-out reset, or lost
 * settings. */
void fw_init(struct fw *fw);
/* One received byte; safe to call from the receive interrupt. */
void fw_rx_byte(struct fw *fw, uint8_t byte);
/* Handle received bytes, real-time requests and events; call often. */
void fw_poll(struct fw *fw);
/* The periodic tick (hal_tick_set_rate). */
void fw_tick(struct fw *fw);
/* From the main loop, before the ticks: `due` (> 1) ticks are due at once
 * (the main loop fell behind), and the board will now call fw_tick `due`
 * times. While something moves, the ticks a servo frame or more late
 * count towards the late-tick alarm (FW_LATE_TICKS_MAX); when nothing
 * moved at the last tick, all but the last of them only count the time
 * (a motion that started meanwhile starts at the last one). */
void fw_tick_late(struct fw *fw, uint8_t due);
/* The banner again, with the power-up's settings note and the alarm in
 * effect, for a board whose port a terminal opened after the power-up
 * messages went out (the host's pty; an Uno resets instead): not in
 * upload mode. */
void fw_banner(struct fw *fw);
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
