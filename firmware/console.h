/* The line console (docs/console.md): line assembly, the commands, the
 * status line and the banner. Called by fw_poll only; a command that needs
 * fw.c or the upload returns an action (fw_action.h) instead of calling
 * them. */
#ifndef FW_CONSOLE_H
#define FW_CONSOLE_H

#include <stdint.h>
#include "errors.h"
#include "fw_action.h"
#include "fw_config.h"

struct fw;

struct console {
    char line[FW_LINE_MAX];
    uint8_t len;
    uint8_t line_err; /* E_LINE_TOO_LONG / E_RX_OVERFLOW for the line being received */
    uint8_t last_cr;  /* the previous byte ended a line with CR */
    uint8_t act;      /* the FW_ACT_* the command being answered leaves for fw_poll */
};

/* One received byte in console mode: assembles the line, answers it when
 * it ends (CR, LF or CR LF). Returns an FW_ACT_* (fw_action.h). */
uint8_t console_byte(struct fw *fw, uint8_t c);
/* Answer one whole line (split in place): the command's reply, then `ok`
 * or `error:<code>`. Returns the FW_ACT_* the command left in con.act. */
uint8_t console_line(struct fw *fw, char *line);
/* The status line (`status`, `?`). */
void console_status(struct fw *fw);
/* The banner (power-up, Ctrl-X), with the reset cause. */
void console_banner(struct fw *fw);
/* `[alarm:<code> <text>; 'unlock' to go on]` for the alarm in effect. */
void console_alarm(struct fw *fw);
/* `[settings: ...]`: what store_load_settings found (SET_*), in words. */
void console_settings(struct fw *fw, uint8_t found);
/* `[slip <palm> theta:<deg>]`, or with end `[slip <palm> end theta:<deg>]`
 * (the tilt reached its end with no key): the slip test's result, from the
 * pose where it stopped; the test is over (ex.slip 0). */
void console_slip(struct fw *fw, uint8_t end);
#if FW_LINE_IO
/* The start input's edge: one run, as `run` (a refusal is printed). */
void console_start(struct fw *fw);
#endif

/* Forget the line being received (Ctrl-X). */
static inline void console_discard(struct console *con)
{
    con->len = 0;
    con->line_err = E_OK;
    con->last_cr = 0;
}
/* Received bytes were lost: the line they belonged to is answered with the
 * overflow error instead of being run. */
static inline void console_bytes_lost(struct console *con) { con->line_err = E_RX_OVERFLOW; }

#endif
