/* The core's entry points: init, receive, poll, tick (fw.h). fw_poll is the
 * only caller of the console (console.c) and the upload (upload.c), and
 * carries out the action each returns (fw_action.h). Here too: the alarm
 * state (raised at power-up, by late ticks), the late-tick count, the
 * line I/O. */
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
 * reaches it), else phi 90 deg, beta 0. A move at the jog speed; from the
 * outputs off the pulses jump there and settle (exec_settle). [home done]
 * when it ends. */
static void go_home(struct fw *fw)
{
    int32_t phi = DEFAULT_HOME_PHI, beta = 0;
    if (fw->st.active != ST_NONE) {
        int32_t p = fw->plan.load_phi, b = fw->plan.load_beta;
        if (kin_in_cone(p, b) && p >= (int32_t)fw->set.phi_min && kin_palms_in_range(fw->set.cal, p, b)) {
            phi = p;
            beta = b;
        }
    }
    /* with the outputs on a move starts at the very pulses the servos have
     * (the pulse line is the calibration of the pose they give), even when
     * that pose is outside the soft limits or the cone (a palm a little past
     * horizontal after a calibration pulse): never a jump */
    if (!exec_off(&fw->ex))
        exec_move_to(&fw->ex, phi, beta, &fw->set);
    else
        exec_settle(&fw->ex, phi, beta, &fw->set);
    fw->ex.homing = 1;
}

/* An alarm from now on (docs/console.md, "Alarms"): motion stops where it
 * is, and every command that moves a palm answers error:13 until `unlock`. */
static FW_NOINLINE void raise_alarm(struct fw *fw, uint8_t code)
{
    exec_stop(&fw->ex);
    fw->alarm = code;
    console_alarm(fw);
}

void fw_init(struct fw *fw)
{
    uint8_t *p = (uint8_t *)fw;
    uint16_t i;
    uint8_t cause, set;
    for (i = 0; i < sizeof *fw; i++)
        p[i] = 0;
    cause = hal_reset_cause();
    store_init(&fw->st);
    set = store_load_settings(&fw->st, &fw->set);
    exec_init(&fw->ex, fw->set.tick_hz); /* the outputs off, the pose unknown */
    hal_tick_set_rate(fw->set.tick_hz);
    fw_reload_plan(fw);
#if FW_LINE_IO
    fw->line.outputs = 0xFFu;
    fw->line.raw = fw->line.level = hal_line_start() ? 1u : 0u; /* an input held at power-up is no edge */
#endif
    fw->reset_cause = (uint8_t)(cause & (uint8_t)~FW_RESET_MOVING);
    fw->set_found = set;
    console_banner(fw);
    if (set != SET_OK)
        console_settings(fw, set);
    if (set > SET_NONE)
        raise_alarm(fw, A_SETTINGS_LOST);
    if (cause & FW_RESET_MOVING)
        raise_alarm(fw, A_RESET_MOVING);
    else if (fw->reset_cause == FW_RESET_WATCHDOG)
        raise_alarm(fw, A_WATCHDOG);
    else if (fw->reset_cause == FW_RESET_BROWN_OUT)
        raise_alarm(fw, A_BROWN_OUT);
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

#if FW_LINE_IO
/* The start input debounced on the uptime (steady for debounce_ms), its
 * edge starting one run as `run` would (when idle, with no alarm, and the
 * plan fitting: else [start refused: error:<code>]); the ready and fault
 * outputs from the state. */
static void line_poll(struct fw *fw)
{
    struct line *l = &fw->line;
    uint8_t v = hal_line_start() ? 1u : 0u, out;
    uint32_t now = fw->ex.uptime.ms;
    if (v != l->raw) {
        l->raw = v;
        l->since_ms = now;
    } else if (v != l->level && (uint32_t)(now - l->since_ms) >= fw->set.debounce_ms) {
        l->level = v;
        if (fw->set.start_edge == (v ? SETTINGS_START_RISING : SETTINGS_START_FALLING) && !fw->rx.binary)
            console_start(fw); /* not in upload mode: the line carries frames */
    }
    out = (uint8_t)((fw->alarm != A_NONE) << 1);
    if (!out && !exec_busy(&fw->ex) && fw->st.active != ST_NONE && !fw->rx.binary)
        out = 1u;
    if (out != l->outputs) {
        l->outputs = out;
        hal_line_outputs((uint8_t)(out & 1u), (uint8_t)(out >> 1));
    }
}
#endif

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
    if (ev & EXEC_EV_HOME_DONE) {
        out_rom(o, FW_STR("[home done]"));
        out_nl(o);
    }
    if (ev & EXEC_EV_MOVE_DONE) {
        if (ex->slip) {
            console_slip(fw, 1); /* the slip test's tilt ended with no key */
        } else {
            out_rom(o, FW_STR("[jog done]"));
            out_nl(o);
        }
    }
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
        fw->reset_cause = FW_RESET_CTRL_X;
        console_banner(fw);
        if (fw->alarm != A_NONE)
            console_alarm(fw); /* an alarm stays (Grbl's), and says so */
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
#if FW_LINE_IO
    line_poll(fw);
#endif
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

void fw_tick(struct fw *fw)
{
    if (fw->skip) {
        /* a backlog that built up while nothing moved: only the time */
        fw->skip--;
        fw->ex.ticks++;
        return;
    }
    exec_tick(&fw->ex, &fw->set);
    fw->moved = exec_busy(&fw->ex);
    if (!fw->moved)
        fw->late = 0; /* the count is per motion */
}

void fw_tick_late(struct fw *fw, uint8_t due)
{
    uint8_t n = fw->ex.frame_ticks;
    if (due < 2u)
        return;
    if (!fw->moved) {
        fw->skip = (uint8_t)(due - 1u);
        return;
    }
    if (due > n) {
        /* the oldest due - n of them ran a servo frame or more late */
        uint8_t late = (uint8_t)(due - n);
        fw->late = (uint8_t)((unsigned)fw->late + late > 255u ? 255u : (unsigned)fw->late + late);
        if (fw->late > FW_LATE_TICKS_MAX) {
            raise_alarm(fw, A_LATE_TICKS);
            fw->skip = (uint8_t)(due - 1u);
        }
    }
}

uint8_t fw_busy(const struct fw *fw) { return exec_busy(&fw->ex); }

void fw_banner(struct fw *fw)
{
    if (fw->rx.binary)
        return;
    console_banner(fw);
    if (fw->set_found != SET_OK)
        console_settings(fw, fw->set_found);
    if (fw->alarm != A_NONE)
        console_alarm(fw);
}

uint8_t fw_rx_room(const struct fw *fw)
{
    uint8_t t = fw->rx.tail, h = fw->rx.head;
    return (uint8_t)((uint8_t)(t - h - 1) & (uint8_t)(FW_RX_SIZE - 1u));
}
