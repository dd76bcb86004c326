/* The core's entry points: init, receive, poll, tick (fw.h). fw_poll is the
 * only caller of the console (console.c) and the upload (upload.c), and
 * carries out the action each returns (fw_action.h). */
#include "fw.h"
#include "console.h"
#include "errors.h"
#include "fw_port.h"
#include "hal.h"
#include "kin.h"
#include "upload.h"

#define DEFAULT_HOME_PHI 15708 /* 90 deg, beta 0: palms at 135 and 45 deg */

void fw_reload_plan(struct fw *fw)
{
    FW_OPAQUE(fw); /* smaller: fields relative to fw */
    while (fw->st.active != ST_NONE) {
        struct plan_src src;
        src.ram = 0;
        src.base = store_slot_base(fw->st.active);
        src.len = fw->st.len[fw->st.active];
        if (plan_decode(&src, &fw->plan) == E_OK)
            return;
        store_drop_slot(&fw->st, fw->st.active);
    }
}

/* To the home pose: the stored plan's loading pose (when the calibration
 * reaches it), else phi 90 deg, beta 0. A move at the jog speed, or from
 * an unknown pose (power-up, raw pulses outside the travel) a jump. */
static void go_home(struct fw *fw)
{
    int32_t phi = DEFAULT_HOME_PHI, beta = 0;
    if (fw->st.active != ST_NONE) {
        int32_t p = fw->plan.load_phi, b = fw->plan.load_beta;
        if (kin_in_cone(p, b) && kin_palms_in_range(fw->set.cal, p, b)) {
            phi = p;
            beta = b;
        }
    }
    if (fw->ex.pose_known)
        exec_move_to(&fw->ex, phi, beta, &fw->set);
    else
        exec_jump(&fw->ex, phi, beta, &fw->set);
}

void fw_init(struct fw *fw)
{
    uint8_t *p = (uint8_t *)fw;
    uint16_t i;
    for (i = 0; i < sizeof *fw; i++)
        p[i] = 0;
    store_init(&fw->st);
    store_load_settings(&fw->st, &fw->set);
    exec_init(&fw->ex, fw->set.tick_hz); /* the pose unknown: go_home jumps */
    hal_tick_set_rate(fw->set.tick_hz);
    fw_reload_plan(fw);
    go_home(fw);
    console_banner(fw);
}

void fw_rx_byte(struct fw *fw, uint8_t byte)
{
    struct rx_ring *r = &fw->rx;
    uint8_t next;
    if (!r->binary) {
        switch (byte) {
        case RT_CHAR_STATUS:
            r->rt_status = 1;
            return;
        case RT_CHAR_HOLD:
            r->rt_hold = 1;
            return;
        case RT_CHAR_RESUME:
            r->rt_resume = 1;
            return;
        case RT_CHAR_STOP:
            r->rt_stop = 1;
            return;
        default:
            break;
        }
    }
    next = (uint8_t)((r->head + 1u) & (FW_RX_SIZE - 1u));
    if (next == r->tail) {
        if (r->lost != 255u)
            r->lost++;
        return;
    }
    r->buf[r->head] = byte;
    r->head = next;
}

/* What the console or the upload returned, carried out before the next
 * byte is read (the upload's frames may follow `upload` in the ring). */
static void act(struct fw *fw, uint8_t a)
{
    if (a == FW_ACT_UPLOAD_BEGIN) {
        upload_begin(fw);
        fw->rx.binary = 1;
    } else if (a == FW_ACT_UPLOAD_END) {
        fw->rx.binary = 0;
    } else if (a == FW_ACT_PLAN_COMMITTED) {
        fw_reload_plan(fw);
    } else if (a == FW_ACT_HOME) {
        go_home(fw);
    }
}

/* ms.uuu */
static void out_time(struct out *o, const struct exec_time *t)
{
    uint8_t i;
    uint16_t us = t->us;
    out_u32(o, t->ms);
    out_char(o, '.');
    for (i = 0; i < 3u; i++) {
        out_char(o, (char)('0' + us / 100u));
        us = (uint16_t)((us % 100u) * 10u);
    }
}

static void report_events(struct fw *fw)
{
    struct exec *ex = &fw->ex;
    struct out *o = &fw->out;
    uint8_t ev = ex->events;
    uint8_t i;
    ex->events = 0;
    /* in time order: a run that ended (ev_t[0]) before the next one
     * started (ev_t[1]) */
    for (i = 0; i < 2u; i++) {
        if (!(ev & (i == 0u ? EXEC_EV_RUN_DONE : EXEC_EV_RUN_START)))
            continue;
        out_rom(o, i == 0u ? FW_STR("[run done plan:") : FW_STR("[run start plan:"));
        out_hex(o, ex->plan_id, 8);
        out_rom(o, FW_STR(" run:"));
        out_u32(o, i == 0u && (ev & EXEC_EV_RUN_START) ? (uint32_t)ex->ev_run - 1u : ex->ev_run);
        out_rom(o, FW_STR(" t_ms:"));
        out_time(o, &ex->ev_t[i]);
        out_char(o, ']');
        out_nl(o);
    }
}

void fw_poll(struct fw *fw)
{
    struct rx_ring *r = &fw->rx;
    uint8_t a;
    hal_watchdog_kick();
    exec_sync(&fw->ex); /* the uptime and the pose from the ticks, for what follows */
    if (r->rt_stop) {
        r->rt_stop = 0;
        r->rt_hold = 0;
        exec_stop(&fw->ex);
        r->tail = r->head; /* a reset discards pending input */
        console_discard(&fw->con);
        console_banner(fw);
    }
    if (r->rt_hold) {
        r->rt_hold = 0;
        exec_hold(&fw->ex);
    }
    if (r->rt_resume) {
        r->rt_resume = 0;
        exec_resume(&fw->ex);
    }
    if (r->rt_status) {
        r->rt_status = 0;
        console_status(fw);
    }
    if (fw->ex.events)
        report_events(fw);
    a = r->binary ? upload_poll(fw) : FW_ACT_NONE;
    for (;;) {
        uint8_t c;
        act(fw, a); /* what the timeout or the last byte asked for, before the next byte */
        if (r->lost != r->lost_seen) {
            /* bytes were lost ahead of the ones still in the ring */
            r->lost_seen = r->lost;
            if (!r->binary)
                console_bytes_lost(&fw->con);
        }
        if (r->tail == r->head)
            break;
        c = r->buf[r->tail];
        r->tail = (uint8_t)((r->tail + 1u) & (FW_RX_SIZE - 1u));
        a = r->binary ? upload_byte(fw, c) : console_byte(fw, c);
    }
    exec_poll(&fw->ex, &fw->set); /* the next move, off the tick (after the replies) */
}

void fw_tick(struct fw *fw) { exec_tick(&fw->ex, &fw->set); }

uint8_t fw_busy(const struct fw *fw) { return exec_busy(&fw->ex); }

uint8_t fw_rx_room(const struct fw *fw)
{
    uint8_t t = fw->rx.tail, h = fw->rx.head;
    return (uint8_t)((uint8_t)(t - h - 1) & (uint8_t)(FW_RX_SIZE - 1u));
}
