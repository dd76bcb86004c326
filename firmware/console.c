/* The line console (docs/console.md): one command per line, replies `ok`
 * or `error:<code> <text>`, Grbl habits. Lines are split into tokens in
 * place; numbers are parsed as fixed point (no floating point, no libc).
 *
 * Small code for the Uno's flash: the words are looked up in packed ROM
 * lists ("a\0b\0...\0"), every command returns an error code that one place
 * answers (`ok` or `error:...`), and the replies are printed from ROM
 * format strings (pr) whose control bytes format one argument each.
 *
 * Each table is one X-macro list (as errors.h's FW_ERROR_LIST), from which
 * the preprocessor makes the word list, the indices, the per-entry data
 * and the texts: CONSOLE_COMMANDS (names, word counts, handlers, help),
 * CONSOLE_OPTIONS (the `set` options: names, fields, units, the `limits`
 * line), the sub-command words of `cal` and `jog`, and the struct fields a
 * report prints (CAL_FIELDS, PLAN_INFO_FIELDS).
 *
 * fw_poll calls console_byte with each received byte in console mode; a
 * command that needs fw.c (`home`: the active plan's pose) or the upload
 * (`upload`) leaves an action in con.act, which console_line returns after
 * the reply (fw_action.h). */
#include <stdarg.h>
#include "console.h"
#include "errors.h"
#include "fw.h"
#include "fw_port.h"
#include "hal.h"
#include "kin.h"

#define NONE 0xFFu /* lookup: not in the list */

/* A word of an X-macro list of words in its packed ROM list (each list
 * also makes the enum of the words' indices in it). */
#define W_STR(name) #name "\0"

/* ---- parsing ---------------------------------------------------------- */

/* The index of tok in a packed ROM list of words, NONE if it is not there
 * (or tok is NULL). */
static uint8_t lookup(const char *tok, const char *list)
{
    uint8_t i = 0, c;
    if (!tok)
        return NONE;
    while (fw_rom_byte(list) != 0u) {
        const char *t = tok;
        while ((c = fw_rom_byte(list)) != 0u && c == (uint8_t)*t) {
            list++;
            t++;
        }
        if (c == 0u && *t == '\0')
            return i;
        while (fw_rom_byte(list++) != 0u)
            ;
        i++;
    }
    return NONE;
}

/* word i of a packed ROM list */
static const char *word_at(const char *list, uint8_t i)
{
    for (; i; i--)
        while (fw_rom_byte(list++) != 0u)
            ;
    return list;
}

/* the palms' names by HAL channel */
static const char w_channels[] FW_ROM = "left\0right\0";
typedef char channels_left_then_right[(HAL_PWM_LEFT == 0u && HAL_PWM_RIGHT == 1u) ? 1 : -1];

/* HAL_PWM_LEFT (0) / HAL_PWM_RIGHT (1), or NONE */
static FW_NOINLINE uint8_t channel_of(const char *tok) { return lookup(tok, w_channels); }
static const char *chan_name(uint8_t ch) { return word_at(w_channels, ch); }

/* Parse "[+-]digits[.digits]" as an integer scaled by 10^decimals, rounded
 * half away from zero at the first digit beyond, and check lo <= v <= hi
 * (|lo|, |hi| <= 10^8). 1 when it is such a number. */
static uint8_t parse_num(const char *s, uint8_t decimals, int32_t lo, int32_t hi, int32_t *out)
{
    int32_t v = 0;
    uint8_t neg = 0, digits = 0, point = 0, beyond = 0, round_up = 0, d;
    if (*s == '+' || *s == '-')
        neg = *s++ == '-';
    for (; *s; s++) {
        if (*s == '.' && !point) {
            point = 1;
            continue;
        }
        d = (uint8_t)(*s - '0');
        if (d > 9u)
            return 0;
        digits++;
        if (point) {
            if (decimals == 0u) { /* beyond the kept digits: the first one rounds */
                if (!beyond)
                    round_up = d >= 5u;
                beyond = 1;
                continue;
            }
            decimals--;
        }
        if (v > INT32_C(10000000))
            return 0;
        v = v * 10 + d;
    }
    if (digits == 0u)
        return 0;
    for (; decimals; decimals--) {
        if (v > INT32_C(10000000))
            return 0;
        v *= 10;
    }
    v += round_up;
    if (neg)
        v = -v;
    if (v < lo || v > hi)
        return 0;
    *out = v;
    return 1;
}

/* An angle in degrees (-360 ... 360, hundredths) as 1e-4 rad. */
static uint8_t parse_angle(const char *tok, int32_t *e4)
{
    int32_t cdeg;
    if (!parse_num(tok, 2, -INT32_C(36000), INT32_C(36000), &cdeg))
        return 0;
    *e4 = fw_div_round(cdeg * INT32_C(31416), INT32_C(18000)); /* kin_cdeg_to_e4, unsigned division */
    return 1;
}

/* ---- output ------------------------------------------------------------- */

/* Control bytes of a pr() format: each prints the next argument, an int32_t
 * (A(); cast every argument: varargs are not converted), except F_ROM, a
 * ROM string, and F_US and F_U, an unsigned int (U(): 16 bits on the AVR,
 * cheaper to pass), unless marked wide (F_UL: an int32_t). '\n' ends the
 * line (out_nl). Octal escapes, always three digits, so that a digit after
 * one is not taken into it. */
#define F_DEG "\001"   /* 1e-4 rad as degrees, 2 decimals */
#define F_DEG2 "\002"  /* twice an angle in 1e-4 rad, as degrees */
#define F_US "\003"    /* 0.5 us units as us, 1 decimal */
#define F_MILLI "\004" /* thousandths, 3 decimals */
#define F_FIX4 "\005"  /* 4 decimals */
#define F_U "\006"     /* unsigned decimal */
#define F_HEX8 "\007"  /* 8 hex digits */
#define F_HEX2 "\010"  /* 2 hex digits */
#define F_ROM "\011"   /* a ROM string (const char *) */
#define F_WIDE 0x80u   /* with F_US, F_U: the argument is an int32_t */
#define F_UL "\206"    /* F_U | F_WIDE */
#define A(x) ((int32_t)(x))
#define U(x) ((unsigned)(x))
#define UNKNOWN INT32_MIN /* an angle argument (F_DEG, F_DEG2) printed as "?" */

/* digits after the point of F_DEG ... F_FIX4 */
static const uint8_t code_decimals[] FW_ROM = {2, 2, 1, 3, 4};

/* The printer of pr() and pr_fields(): the arguments come from *ap, or,
 * when base is not NULL, from fields of the struct at base, at the byte
 * offsets (< 64) listed in ROM at offs: 16-bit fields (F_DEG signed, the
 * others unsigned), or with FLD_8 unsigned 8-bit, with FLD_32 32-bit. */
#define FLD_8 0x40u
#define FLD_32 0x80u
static void emit(struct fw *fw, const char *fmt, va_list *ap, const void *base, const uint8_t *offs)
{
    FW_OPAQUE(ap); /* smaller: relative to ap */
    struct out *o = &fw->out;
    uint8_t c;
    while ((c = fw_rom_byte(fmt)) != 0u) {
        int32_t v;
        uint8_t wide = c & F_WIDE;
        c &= (uint8_t)~F_WIDE;
        fmt++;
        if (c == '\n') {
            out_nl(o);
        } else if (c > 9u) {
            out_char(o, (char)c);
        } else if (c == 9u) {
            out_rom(o, va_arg(*ap, const char *));
        } else {
            if (base) {
                uint8_t off = fw_rom_byte(offs++);
                const void *f = (const uint8_t *)base + (off & 0x3Fu);
                if (off & FLD_8)
                    v = *(const uint8_t *)f;
                else if (off & FLD_32)
                    v = *(const int32_t *)f;
                else if (c == 1u)
                    v = *(const int16_t *)f;
                else
                    v = *(const uint16_t *)f;
            } else if ((c == 3u || c == 6u) && !wide) {
                v = (int32_t)va_arg(*ap, unsigned);
            } else {
                v = va_arg(*ap, int32_t);
            }
            if (c <= 2u && v == UNKNOWN) {
                out_char(o, '?');
            } else if (c >= 7u) {
                out_hex(o, (uint32_t)v, c == 7u ? 8u : 2u);
            } else if (c == 6u) {
                out_u32(o, (uint32_t)v);
            } else {
                /* sign and magnitude; angles as kin_e4_to_cdeg, rounded half
                 * away from zero (never to -0: a negative angle is >= 1 cdeg) */
                uint32_t m = (uint32_t)v;
                if (v < 0) {
                    out_char(o, '-');
                    m = (uint32_t)0 - m;
                }
                if (c <= 2u) {
                    m = (m * UINT32_C(18000) + UINT32_C(15708)) / UINT32_C(31416);
                    if (c == 2u)
                        m = (m + 1u) / 2u;
                } else if (c == 3u) {
                    m *= 5u;
                }
                out_ufixed(o, m, fw_rom_byte(&code_decimals[c - 1u]));
            }
        }
    }
}

static void pr(struct fw *fw, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    emit(fw, fmt, &ap, 0, 0);
    va_end(ap);
}

/* A format without F_ROM whose arguments are struct fields (emit). */
static void pr_fields(struct fw *fw, const char *fmt, const void *base, const uint8_t *offs)
{
    emit(fw, fmt, 0, base, offs);
}

/* ---- the commands --------------------------------------------------------- */

/* The commands: X(name, words, help). `name` is the word that starts the
 * line, and its handler is cmd_<name>(fw, tok, n), which returns an error
 * code (E_OK: answered `ok`); `words` is the word count the line must have
 * (0: the handler checks its arguments), and a line of another count is an
 * unknown command; `help` is the part of the usage text (`help` with
 * FW_HELP_TEXT) printed at this place in the list, "" where another
 * command's line covers this one. The order of the list is the order of
 * the one-line `help` without FW_HELP_TEXT (the Uno's). */
#if FW_CONSOLE_EXTRAS
#define CONSOLE_EXTRA_COMMANDS(X) X(limits, 1, "")
#else
#define CONSOLE_EXTRA_COMMANDS(X) /* without `limits`: an unknown command */
#endif
#define CONSOLE_COMMANDS(X)                                                                            \
    X(help, 0, "commands (one per line; replies ok or error:<code> <text>):\n")                        \
    X(status, 0, "  status | ?                 state, phi, beta, palms (deg, us), plan, step\n")       \
    X(jog, 0,                                                                                          \
      "  jog [rel] left|right <deg> move one palm (absolute, or relative with rel)\n"                  \
      "  jog [rel] [phi <deg>] [beta <deg>]\n")                                                        \
    X(pulse, 0, "  pulse left|right <us> [force] raw pulse, at the jog speed (force: at once)\n")      \
    X(cal, 0,                                                                                          \
      "  cal left|right <deg>       this pulse is that palm angle (left 90/180, right 0/90)\n"         \
      "  cal show | cal save | cal reset [left|right]\n")                                              \
    X(slip, 0, "  slip left|right [rad/s]    tilt that palm from level until a key: the slip angle\n")  \
    X(save, 1, "")                                                                                     \
    X(plan, 2, "  plan info | upload | run [count, 0 = until stop]\n")                                 \
    X(upload, 1, "")                                                                                   \
    X(run, 0, "")                                                                                      \
    X(hold, 1, "  hold | resume | stop | home | speed [percent] | limits\n")                           \
    X(resume, 1, "")                                                                                   \
    X(stop, 1, "")                                                                                     \
    X(home, 1, "")                                                                                     \
    X(speed, 0, "")                                                                                    \
    X(set, 0, "  set [name value] | save    options; save stores calibration and options\n")           \
    X(unlock, 1, "  unlock | version           leave an alarm; firmware, board, plan format, limits\n")  \
    X(version, 1, "")                                                                                  \
    CONSOLE_EXTRA_COMMANDS(X)

#define CMD_DECL(name, words, help) static uint8_t cmd_##name(struct fw *fw, char **tok, uint8_t n);
CONSOLE_COMMANDS(CMD_DECL)
#undef CMD_DECL
#define CMD_INDEX(name, words, help) C_##name,
enum { CONSOLE_COMMANDS(CMD_INDEX) N_COMMANDS };
#undef CMD_INDEX
#define CMD_WORD(name, words, help) #name "\0"
static const char w_commands[] FW_ROM = CONSOLE_COMMANDS(CMD_WORD);
#undef CMD_WORD
#define CMD_WORDS(name, words, help) words,
static const uint8_t command_words[N_COMMANDS] FW_ROM = {CONSOLE_COMMANDS(CMD_WORDS)};
#undef CMD_WORDS
#if FW_HELP_TEXT
/* printed with pr(): "\n" ends a line (CR LF); it holds no control byte */
#define CMD_HELP(name, words, help) help
static const char help_text[] FW_ROM = CONSOLE_COMMANDS(CMD_HELP) "real-time: ? status, ! hold, ~ resume, Ctrl-X stop\n";
#undef CMD_HELP
#endif

/* ---- status and reports ------------------------------------------------- */

/* the reset causes (hal.h, FW_RESET_*) in the banner */
static const char w_causes[] FW_ROM = "unknown\0power-on\0external\0watchdog\0brown-out\0ctrl-x\0";
typedef char causes_in_order[(FW_RESET_POWER_ON == 1u && FW_RESET_EXTERNAL == 2u && FW_RESET_WATCHDOG == 3u &&
                              FW_RESET_BROWN_OUT == 4u && FW_RESET_CTRL_X == 5u) ? 1 : -1];

FW_NOINLINE void console_banner(struct fw *fw)
{
    uint8_t c = fw->reset_cause;
    pr(fw, FW_STR("palmorient " FW_VERSION " ['help' for help] reset:" F_ROM "\n"),
       word_at(w_causes, c <= FW_RESET_CTRL_X ? c : FW_RESET_UNKNOWN));
}

void console_alarm(struct fw *fw)
{
#if FW_ERROR_TEXTS
    pr(fw, FW_STR("[alarm:" F_U " " F_ROM "; 'unlock' to go on]\n"), U(fw->alarm), fw_alarm_text(fw->alarm));
#else
    pr(fw, FW_STR("[alarm:" F_U "; 'unlock' to go on]\n"), U(fw->alarm));
#endif
}

/* what store_load_settings found (settings.h, SET_*), in words: always,
 * whatever FW_ERROR_TEXTS says (lost settings are never silent) */
static const char w_settings[] FW_ROM =
    "ok\0v1 record migrated ('save' stores it as v2)\0none stored: the nominal table\0"
    "lost (bad CRC): the nominal table\0lost (unknown version): the nominal table\0"
    "lost (unusable values): the nominal table\0";
typedef char settings_words_in_order[(SET_OK == 0u && SET_MIGRATED == 1u && SET_NONE == 2u && SET_BAD_CRC == 3u &&
                                      SET_BAD_VERSION == 4u && SET_BAD_VALUES == 5u) ? 1 : -1];

void console_settings(struct fw *fw, uint8_t found)
{
    pr(fw, FW_STR("[settings: " F_ROM "]\n"), word_at(w_settings, found <= SET_BAD_VALUES ? found : SET_BAD_VALUES));
}

/* the names of the exec states (exec.h), then Raw, Hold, Off and Alarm */
#define STATE_NAME(name, shown) shown "\0"
static const char w_states[] FW_ROM = EXEC_STATE_LIST(STATE_NAME) "Raw\0Hold\0Off\0Alarm\0";
#undef STATE_NAME
#define STATE_RAW EX__COUNT
#define STATE_HOLD (EX__COUNT + 1u)
#define STATE_OFF (EX__COUNT + 2u)
#define STATE_ALARM (EX__COUNT + 3u)

static const char *state_name(const struct fw *fw)
{
    const struct exec *ex = &fw->ex;
    uint8_t i = ex->state;
    if (fw->alarm != A_NONE)
        i = STATE_ALARM;
    else if (i == EX_IDLE && exec_off(ex))
        i = STATE_OFF;
    else if (i == EX_IDLE && ex->raw)
        i = STATE_RAW;
    else if (ex->held && i != EX_IDLE)
        i = STATE_HOLD;
    return word_at(w_states, i);
}

void console_status(struct fw *fw)
{
    struct exec *ex = &fw->ex;
    int32_t phi = ex->phi, beta = ex->beta, l2 = kin_psi2_left(phi, beta), r2 = kin_psi2_right(phi, beta);
    uint8_t have = fw->st.active != ST_NONE;
    if (!ex->pose_known)
        phi = beta = l2 = r2 = UNKNOWN;
    pr(fw, FW_STR("<" F_ROM "|phi:" F_DEG "|beta:" F_DEG "|left:" F_DEG2 "," F_US "|right:" F_DEG2 "," F_US),
       state_name(fw), phi, beta, l2, U(ex->pulse[HAL_PWM_LEFT]), r2, U(ex->pulse[HAL_PWM_RIGHT]));
    if (have)
        pr(fw, FW_STR("|plan:" F_HEX8), A(fw->plan.id));
    else
        pr(fw, FW_STR("|plan:none"));
    pr(fw, FW_STR("|step:" F_U "/" F_U "|run:" F_U "/" F_U "|speed:" F_U ">\n"),
       U(ex->state == EX_RUN ? ex->step + 1u : 0u), U(have ? fw->plan.step_count : 0u),
       U(ex->state == EX_RUN || ex->state == EX_APPROACH ? ex->run_no : 0u), U(ex->runs_total),
       U(ex->override_pct));
}

/* A report of struct fields (pr_fields) from one X-macro list of
 * X(text, code, field, size): the format is each text followed by its
 * control byte, the offsets table each field's offset with its size flag
 * (0: 16-bit, FLD_8, FLD_32). */
#define FIELD_FMT(text, code, field, size) text code

/* `cal show`: a servo's two points and its travel */
#define CAL_FIELDS(X)                                                          \
    X("", F_DEG, a0, 0)                                                        \
    X(" deg = ", F_US, p0, 0)                                                  \
    X(" us, ", F_DEG, a1, 0)                                                   \
    X(" deg = ", F_US, p1, 0)                                                  \
    X(" us, travel ", F_DEG, lo, 0)                                            \
    X("..", F_DEG, hi, 0)
#define CAL_OFF(text, code, field, size) (uint8_t)(offsetof(struct servo_cal, field) | (size)),
static const uint8_t cal_off[] FW_ROM = {CAL_FIELDS(CAL_OFF)};
#undef CAL_OFF

static void cal_line(struct fw *fw, uint8_t ch)
{
    const struct servo_cal *c = &fw->set.cal[ch];
    FW_OPAQUE(c); /* smaller: computed once */
    pr(fw, FW_STR("cal " F_ROM ": "), chan_name(ch));
    pr_fields(fw, FW_STR(CAL_FIELDS(FIELD_FMT) " deg ("), c, cal_off);
    pr(fw, FW_STR(F_US ".." F_US " us)\n"), U(kin_pulse(c, INT32_C(2) * c->lo)), U(kin_pulse(c, INT32_C(2) * c->hi)));
}

static FW_NOINLINE void cal_lines(struct fw *fw)
{
    cal_line(fw, HAL_PWM_LEFT);
    cal_line(fw, HAL_PWM_RIGHT);
}

/* ---- settings by name (`set`) ------------------------------------------ */

/* The options of `set`, in the order `set` lists them:
 * X(name, field of struct settings, unit, text before and after its value
 * in the `limits` line). Every field is 16 bits: the angles signed, the
 * others unsigned. The unit says how a value is parsed and printed:
 *   DEG    an angle: `set` takes and prints degrees (hundredths), kept in 1e-4 rad
 *   SPEED  rad/s, thousandths      ACCEL  rad/s^2, thousandths
 *   HZ     an integer, Hz */
#define CONSOLE_OPTIONS(X)                                                     \
    X(phi_min, phi_min, DEG, "limits: phi >= ", " deg")                        \
    X(left_min, cal[0].lo, DEG, ", left ", "")                                 \
    X(left_max, cal[0].hi, DEG, "..", " deg")                                  \
    X(right_min, cal[1].lo, DEG, ", right ", "")                               \
    X(right_max, cal[1].hi, DEG, "..", " deg")                                 \
    X(omega_max, omega_max, SPEED, ", omega <= ", " rad/s")                    \
    X(accel_max, accel_max, ACCEL, ", accel <= ", " rad/s^2")                  \
    X(jog_omega, jog_omega, SPEED, ", jog ", " rad/s")                         \
    X(jog_accel, jog_accel, ACCEL, " ", " rad/s^2")                            \
    X(tick_hz, tick_hz, HZ, ", tick ", " Hz")                                  \
    CONSOLE_LINE_OPTIONS(X)
#if FW_LINE_IO
#define CONSOLE_LINE_OPTIONS(X)                                                \
    X(start_edge, start_edge, INT, ", start edge ", "")                        \
    X(debounce_ms, debounce_ms, MS, ", debounce ", " ms")
#else
#define CONSOLE_LINE_OPTIONS(X) /* no line I/O: no options for it */
#endif

/* INT: an integer from 0 (start_edge: 0 none, 1 rising, 2 falling); MS: ms */
enum { UNIT_DEG, UNIT_SPEED, UNIT_ACCEL, UNIT_HZ, UNIT_INT, UNIT_MS };
#define UNIT_CODE_DEG F_DEG /* the control byte (pr) of each unit */
#define UNIT_CODE_SPEED F_MILLI
#define UNIT_CODE_ACCEL F_MILLI
#define UNIT_CODE_HZ F_U
#define UNIT_CODE_INT F_U
#define UNIT_CODE_MS F_U

#define OPT_INDEX(name, field, unit, before, after) O_##name,
enum { CONSOLE_OPTIONS(OPT_INDEX) N_OPTS };
#undef OPT_INDEX
#define OPT_WORD(name, field, unit, before, after) #name "\0"
static const char w_opts[] FW_ROM = CONSOLE_OPTIONS(OPT_WORD);
#undef OPT_WORD
#define OPT_OFF(name, field, unit, before, after) (uint8_t)offsetof(struct settings, field),
static const uint8_t opt_off[N_OPTS] FW_ROM = {CONSOLE_OPTIONS(OPT_OFF)};
#undef OPT_OFF
#define OPT_UNIT(name, field, unit, before, after) UNIT_##unit,
static const uint8_t opt_unit[N_OPTS] FW_ROM = {CONSOLE_OPTIONS(OPT_UNIT)};
#undef OPT_UNIT

static uint16_t *opt_field(struct settings *s, uint8_t i)
{
    return (uint16_t *)(void *)((uint8_t *)s + fw_rom_byte(&opt_off[i]));
}

static void opt_print(struct fw *fw, uint8_t i)
{
    const char *fmt;
    uint8_t u = fw_rom_byte(&opt_unit[i]);
    pr(fw, FW_STR(F_ROM " "), word_at(w_opts, i));
    if (u == UNIT_DEG)
        fmt = FW_STR(UNIT_CODE_DEG " deg\n");
    else if (u == UNIT_HZ)
        fmt = FW_STR(UNIT_CODE_HZ " Hz\n");
    else if (u == UNIT_SPEED)
        fmt = FW_STR(UNIT_CODE_SPEED " rad/s\n");
    else if (u == UNIT_ACCEL)
        fmt = FW_STR(UNIT_CODE_ACCEL " rad/s^2\n");
    else if (u == UNIT_MS)
        fmt = FW_STR(UNIT_CODE_MS " ms\n");
    else
        fmt = FW_STR(UNIT_CODE_INT "\n");
    pr_fields(fw, fmt, &fw->set, &opt_off[i]);
}

static uint8_t cmd_set(struct fw *fw, char **tok, uint8_t n)
{
    uint8_t i = lookup(tok[1], w_opts), err, u;
    int32_t v;
    uint16_t *f, old;
    if (n == 1u) {
        for (i = 0; i < N_OPTS; i++)
            opt_print(fw, i);
        return E_OK;
    }
    if (i == NONE || n != 3u)
        return E_BAD_ARGUMENT;
    u = fw_rom_byte(&opt_unit[i]);
    if (u == UNIT_DEG) {
        if (!parse_angle(tok[2], &v) || v > INT32_C(32767))
            return E_BAD_ARGUMENT; /* above 187 deg: not an angle of the record (int16) */
    } else if (!parse_num(tok[2], u >= UNIT_HZ ? 0u : 3u, u == UNIT_INT ? 0 : 1, INT32_C(65535), &v)) {
        return E_BAD_ARGUMENT;
    }
    if (exec_busy(&fw->ex))
        return E_BUSY; /* as Grbl: no settings change while anything moves */
    /* set it in place; the old value back when the settings are unusable */
    f = opt_field(&fw->set, i);
    old = *f;
    *f = (uint16_t)v;
    err = settings_check(&fw->set);
    if (err != E_OK) {
        *f = old;
        return err;
    }
    if (i == O_tick_hz) {
        exec_set_tick_hz(&fw->ex, fw->set.tick_hz);
        hal_tick_set_rate(fw->set.tick_hz);
    }
    opt_print(fw, i);
    return E_OK;
}

#if FW_CONSOLE_EXTRAS
static uint8_t cmd_limits(struct fw *fw, char **tok, uint8_t n)
{
#define OPT_LIMITS(name, field, unit, before, after) before UNIT_CODE_##unit after
    (void)tok;
    (void)n;
    pr_fields(fw, FW_STR(CONSOLE_OPTIONS(OPT_LIMITS)), &fw->set, opt_off);
#undef OPT_LIMITS
    pr(fw, FW_STR(", speed " F_U "%\n"), U(fw->ex.override_pct));
    return E_OK;
}
#endif

/* ---- motion commands -------------------------------------------------- */

/* A jog target inside the soft limits: the cone, phi_min, both travels. */
static uint8_t pose_allowed(const struct fw *fw, int32_t phi, int32_t beta)
{
    return kin_in_cone(phi, beta) && phi >= (int32_t)fw->set.phi_min && kin_palms_in_range(fw->set.cal, phi, beta);
}

/* jog [rel|abs] (phi|beta <deg>)... or jog [rel|abs] left|right <deg>:
 * a word's index selects q[]: the pose (phi, beta), or twice the palm
 * angles (left, right); a line moves one pair, and one palm at a time. */
#define JOG_MODES(X) X(abs) X(rel)
#define JOG_WORDS(X) X(phi) X(beta) X(left) X(right)
#define J_ENUM(name) J_##name,
enum { JOG_MODES(J_ENUM) };
enum { JOG_WORDS(J_ENUM) };
#undef J_ENUM
static const char w_jog_modes[] FW_ROM = JOG_MODES(W_STR);
static const char w_jog[] FW_ROM = JOG_WORDS(W_STR);
typedef char jog_words_in_pairs[(J_phi == 0 && J_beta == 1 && J_left == 2 && J_right == 3) ? 1 : -1];

/* What every command that moves the palms refuses first: an alarm
 * (error 13), then a motion in progress (error 5). */
static uint8_t refusal(const struct fw *fw)
{
    if (fw->alarm != A_NONE)
        return E_ALARM;
    if (exec_busy(&fw->ex))
        return E_BUSY;
    return E_OK;
}

static uint8_t cmd_jog(struct fw *fw, char **tok, uint8_t n)
{
    uint8_t err;
    struct exec *ex = &fw->ex;
    uint8_t i = 1, rel, first, w;
    int32_t q[4], v;
    if ((err = refusal(fw)) != E_OK)
        return err;
    if (!ex->pose_known || exec_off(ex))
        return E_POSE_UNKNOWN;
    rel = lookup(tok[1], w_jog_modes);
    if (rel != NONE)
        i++;
    rel = rel == J_rel;
    q[J_phi] = ex->phi;
    q[J_beta] = ex->beta;
    q[J_left] = kin_psi2_left(q[J_phi], q[J_beta]);
    q[J_right] = kin_psi2_right(q[J_phi], q[J_beta]);
    first = lookup(tok[i], w_jog); /* NONE when there is no word */
    if (first == NONE || (first >= J_left && n != i + 2u))
        return E_BAD_ARGUMENT; /* one palm at a time */
    do {
        w = lookup(tok[i], w_jog);
        if (w == NONE || (w >> 1) != (first >> 1) || i + 1u >= n || !parse_angle(tok[i + 1u], &v))
            return E_BAD_ARGUMENT;
        if (w >= J_left)
            v *= 2;
        q[w] = rel ? q[w] + v : v;
        i = (uint8_t)(i + 2u);
    } while (i < n);
    if (first >= J_left) {
        /* phi = psi_L - psi_R, beta = (psi_L + psi_R - pi) / 2 */
        q[J_phi] = fw_div_round(q[J_left] - q[J_right], 2);
        q[J_beta] = fw_div_round(q[J_left] + q[J_right] - INT32_C(2) * KIN_PI, 4);
    }
    if (!pose_allowed(fw, q[J_phi], q[J_beta]))
        return E_SOFT_LIMIT;
    exec_move_to(ex, q[J_phi], q[J_beta], &fw->set);
    return E_OK;
}

/* pulse left|right <us> [force]: inside the pulse range of the servo's
 * travel (widened by FW_CAL_MARGIN) and never phi < phi_min against the
 * other palm's pulse; a ramp at the jog speed, or with `force` at once. */
static uint8_t cmd_pulse(struct fw *fw, char **tok, uint8_t n)
{
    uint8_t err;
    struct exec *ex = &fw->ex;
    uint8_t ch = channel_of(tok[1]);
    int32_t tenths, psi, other;
    uint16_t p;
    FW_OPAQUE(fw); /* smaller: fields relative to fw */
    if ((n != 3u && (n != 4u || lookup(tok[3], FW_STR("force\0")) == NONE)) || ch == NONE ||
        !parse_num(tok[2], 1, INT32_C(5000), INT32_C(25000), &tenths))
        return E_BAD_ARGUMENT;
    if ((err = refusal(fw)) != E_OK)
        return err;
    if (exec_off(ex))
        return E_POSE_UNKNOWN; /* no pulses yet: `home` first */
    p = (uint16_t)((uint16_t)(tenths + 2) / 5u);
    if (!kin_raw_ok(&fw->set.cal[ch], p, &psi))
        return E_SOFT_LIMIT;
    other = kin_angle_of_pulse(&fw->set.cal[ch ^ 1u], ex->pulse[ch ^ 1u]);
    if ((ch == HAL_PWM_LEFT ? psi - other : other - psi) < (int32_t)fw->set.phi_min)
        return E_SOFT_LIMIT; /* the palms would close below phi_min (or cross) */
    if (n == 4u)
        exec_raw_pulse(ex, ch, p, &fw->set);
    else
        exec_raw_move(ex, ch, p, &fw->set);
    return E_OK;
}

typedef char cal_words[(offsetof(struct servo_cal, a1) == 2u && offsetof(struct servo_cal, p0) == 4u &&
                        offsetof(struct servo_cal, p1) == 6u) ? 1 : -1];

/* cal show | save | reset [left|right] | left|right <deg>; left and right
 * last, in the order of the HAL channels */
#define CAL_WORDS(X) X(show) X(save) X(reset) X(left) X(right)
#define CAL_ENUM(name) CAL_##name,
enum { CAL_WORDS(CAL_ENUM) };
#undef CAL_ENUM
static const char w_cal[] FW_ROM = CAL_WORDS(W_STR);
typedef char cal_palms_by_channel[(CAL_right == CAL_left + HAL_PWM_RIGHT && HAL_PWM_LEFT == 0u) ? 1 : -1];

static uint8_t cmd_cal(struct fw *fw, char **tok, uint8_t n)
{
    uint8_t sub = lookup(tok[1], w_cal), ch, c;
    if (n == 2u && sub == CAL_show) {
        cal_lines(fw);
        return E_OK;
    }
    if (n == 2u && sub == CAL_save)
        return cmd_save(fw, tok, n);
    if ((n == 2u || n == 3u) && sub == CAL_reset) {
        if (exec_busy(&fw->ex))
            return E_BUSY;
        ch = channel_of(tok[2]);
        if (n == 3u && ch == NONE)
            return E_BAD_ARGUMENT;
        for (c = 0; c < 2u; c++)
            if (n == 2u || c == ch)
                settings_default_cal(&fw->set, c);
        /* the servos stay where they are; the pose follows the new table */
        if (!exec_off(&fw->ex))
            exec_raw_pulse(&fw->ex, HAL_PWM_LEFT, fw->ex.pulse[HAL_PWM_LEFT], &fw->set);
        cal_lines(fw);
        return E_OK;
    }
    if (n == 3u && (sub == CAL_left || sub == CAL_right)) {
        int32_t a;
        struct servo_cal cal;
        uint16_t *w = (uint16_t *)(void *)&cal; /* a0, a1, p0, p1: words 0 ... 3 (cal_words) */
        struct servo_cal *sc;
        ch = (uint8_t)(sub - CAL_left);
        sc = &fw->set.cal[ch];
        FW_OPAQUE(sc); /* smaller */
        cal = *sc;
        if (!parse_angle(tok[2], &a) || a < 0 || a > KIN_PI)
            return E_BAD_ARGUMENT;
        if (exec_busy(&fw->ex))
            return E_BUSY;
        if (exec_off(&fw->ex))
            return E_POSE_UNKNOWN; /* no pulse to record */
        /* the two-point method: this pulse is the palm angle a; it replaces
         * the stored point nearer in angle */
        c = fw_abs32(a - cal.a0) > fw_abs32(a - cal.a1);
        w[c] = (uint16_t)a;
        w[2u + c] = fw->ex.pulse[ch];
        if (kin_cal_check(&cal) != E_OK)
            return E_BAD_CALIBRATION;
        *sc = cal;
        exec_raw_pulse(&fw->ex, ch, fw->ex.pulse[ch], &fw->set);
        cal_line(fw, ch);
        return E_OK;
    }
    return E_BAD_ARGUMENT;
}

/* Twice a palm's tilt from level (1e-4 rad), from the pose: the left palm
 * pi - psi_L, 2 theta = pi - phi - 2 beta; the right palm psi_R,
 * 2 theta = pi - phi + 2 beta (kin_psi2_left/right). */
static FW_NOINLINE int32_t tilt2(const struct exec *ex, uint8_t ch)
{
    int32_t b2 = INT32_C(2) * ex->beta;
    return KIN_PI - ex->phi + (ch == HAL_PWM_LEFT ? -b2 : b2);
}

/* slip left|right [rad/s]: the slip test (docs/console.md, docs/rig-setup.md).
 * From that palm horizontal, tilt it up (the other palm held) at
 * FW_SLIP_OMEGA or the speed given, by at most FW_SLIP_MAX_TILT, within its
 * travel and never closing the cone below phi_min against the other palm;
 * the next byte received stops it (console_byte) and console_slip reports
 * the tilt theta from horizontal (mu = tan theta). The tilt d is even, so
 * that the end pose is exact: the left palm down by d is (phi - d,
 * beta - d/2), the right palm up by d (phi - d, beta + d/2). */
static uint8_t cmd_slip(struct fw *fw, char **tok, uint8_t n)
{
    uint8_t err;
    struct exec *ex = &fw->ex;
    uint8_t ch = channel_of(tok[1]);
    int32_t omega = FW_SLIP_OMEGA, d, half;
    if ((n != 2u && n != 3u) || ch == NONE ||
        (n == 3u && !parse_num(tok[2], 3, 1, (int32_t)FW_SLIP_OMEGA_MAX, &omega)))
        return E_BAD_ARGUMENT;
    if ((err = refusal(fw)) != E_OK)
        return err;
    if (!ex->pose_known || exec_off(ex))
        return E_POSE_UNKNOWN;
    if (fw_abs32(tilt2(ex, ch)) > INT32_C(2) * FW_SLIP_LEVEL_TOL)
        return E_NOT_LEVEL;
    /* the palm's travel from level (less the level tolerance), the cap, the
     * other palm's clearance */
    d = (ch == HAL_PWM_LEFT ? KIN_PI - fw->set.cal[0].lo : fw->set.cal[1].hi) - FW_SLIP_LEVEL_TOL;
    if (d > FW_SLIP_MAX_TILT)
        d = FW_SLIP_MAX_TILT;
    if (d > ex->phi - (int32_t)fw->set.phi_min)
        d = ex->phi - (int32_t)fw->set.phi_min;
    if (d < 2)
        return E_SOFT_LIMIT;
    half = d >> 1;
    d = half << 1;
    if (ch == HAL_PWM_LEFT)
        half = -half;
    if (!pose_allowed(fw, ex->phi - d, ex->beta + half))
        return E_SOFT_LIMIT;
    exec_move_at(ex, ex->phi - d, ex->beta + half, (uint16_t)omega, &fw->set);
    ex->slip = (uint8_t)(ch + 1u);
    return E_OK;
}

void console_slip(struct fw *fw, uint8_t end)
{
    struct exec *ex = &fw->ex;
    const struct seg *g = &ex->mv[ex->cur].seg;
    uint8_t ch = (uint8_t)(ex->slip - 1u);
    int32_t d = (g->phi0 - ex->phi) & ~INT32_C(1), half = d >> 1;
    /* back onto the tilt's line, the other palm exactly where it was (phi
     * and beta of a stop are rounded each on its own: 1e-4 rad off, which
     * put a level palm a little past its travel) */
    ex->phi = g->phi0 - d;
    ex->beta = g->beta0 + (ch == HAL_PWM_LEFT ? -half : half);
    ex->slip = 0;
    pr(fw, FW_STR("[slip " F_ROM F_ROM " theta:" F_DEG2 "]\n"), chan_name(ch), end ? FW_STR(" end") : FW_STR(""),
       tilt2(ex, ch));
}

static uint8_t plan_fit(struct fw *fw, struct plan_src *src)
{
    FW_OPAQUE(fw); /* smaller: fields relative to fw */
    if (fw->st.active == ST_NONE)
        return E_NO_PLAN;
    src->ram = 0;
    src->base = store_slot_base(fw->st.active);
    src->len = fw->st.len[fw->st.active];
    return plan_check_limits(src, &fw->plan, &fw->set);
}

#if FW_CONSOLE_EXTRAS
/* `plan info` after the id, slot, generation and size: the header */
#define PLAN_INFO_FIELDS(X)                                                    \
    X(" steps ", F_U, step_count, FLD_8)                                       \
    X(" flags ", F_HEX2, flags, FLD_8)                                         \
    X(" start ", F_HEX2, start, FLD_8)                                         \
    X(" goal ", F_HEX2, goal, FLD_8)                                           \
    X(" edges ", F_U, edge_count, FLD_8)                                       \
    X("\nplan: load phi ", F_DEG, load_phi, 0)                                \
    X(" beta ", F_DEG, load_beta, 0)                                           \
    X(" deg, accel ", F_MILLI, accel, 0)                                       \
    X(" rad/s^2, mu_max ", F_FIX4, mu_max, 0)
#define HDR_OFF(text, code, field, size) (uint8_t)(offsetof(struct plan_hdr, field) | (size)),
static const uint8_t hdr_off[] FW_ROM = {PLAN_INFO_FIELDS(HDR_OFF)};
#undef HDR_OFF
typedef char plan_hdr_fields_below_64[(offsetof(struct plan_hdr, mu_max) < 64u) ? 1 : -1];

/* `plan info`'s last lines: what the plan says it is (docs/console.md) */
static const char w_models[] FW_ROM = "not recorded\0thesis\0robust\0calibrated\0";

static void plan_info_meta(struct fw *fw, const struct plan_src *src, const struct plan_hdr *h)
{
    struct plan_meta m;
    plan_read_meta(src, h, &m);
    pr(fw, FW_STR("plan: v" F_U " model " F_ROM), U(h->version), word_at(w_models, m.model));
    if (h->version == 1u) {
        pr(fw, FW_STR(", no uncertainty or certificate (v1)\n"));
        return;
    }
    /* the servo error in 1e-2 deg, printed as thousandths of ten */
    pr(fw, FW_STR(" mu " F_FIX4 ".." F_FIX4 " e " F_FIX4 ".." F_FIX4 " servo " F_MILLI " " F_MILLI " deg\n"),
       A(m.r[0]), A(m.r[1]), A(m.r[2]), A(m.r[3]), A(m.r[4] * 10), A(m.r[5] * 10));
    if (m.trials == 0u)
        pr(fw, FW_STR("plan: not certified\n"));
    else
        pr(fw, FW_STR("plan: certified " F_UL "/" F_UL " wilson " F_FIX4 " engine " F_U " seed " F_UL "\n"),
           A(m.successes), A(m.trials), A(m.wilson), U(m.engine), A(m.seed));
}
#endif

static uint8_t cmd_plan(struct fw *fw, char **tok, uint8_t n)
{
    struct plan_src src;
    uint8_t fit;
    const struct plan_hdr *h = &fw->plan;
    (void)n;
    if (lookup(tok[1], FW_STR("info\0")) == NONE)
        return E_UNKNOWN_COMMAND;
    if (exec_busy(&fw->ex))
        return E_BUSY; /* its checks take up to ~0.2 s on the Uno: not while the ticks must run */
    fit = plan_fit(fw, &src);
    if (fit == E_NO_PLAN) {
        pr(fw, FW_STR("plan: none\n"));
        return E_OK;
    }
    pr(fw, FW_STR("plan: id " F_HEX8 " slot " F_U " gen " F_U " bytes " F_U), A(h->id), U(fw->st.active),
       U(fw->st.gen[fw->st.active]), U(src.len));
#if FW_CONSOLE_EXTRAS
    pr_fields(fw, FW_STR(PLAN_INFO_FIELDS(FIELD_FMT)), h, hdr_off);
    pr(fw, FW_STR(", duration " F_UL " ms, fits "), A(plan_duration_ms(&src, h)));
    if (fit == E_OK)
        pr(fw, FW_STR("yes\n"));
    else
#if FW_ERROR_TEXTS
        pr(fw, FW_STR("no (error:" F_U " " F_ROM ")\n"), U(fit), fw_error_text(fit));
#else
        pr(fw, FW_STR("no (error:" F_U ")\n"), U(fit));
#endif
    plan_info_meta(fw, &src, h);
#else
    out_nl(&fw->out);
#endif
    return E_OK;
}

static uint8_t cmd_run(struct fw *fw, char **tok, uint8_t n)
{
    struct plan_src src;
    int32_t count = 1;
    uint8_t err;
    if (n > 2u || (n == 2u && !parse_num(tok[1], 0, 0, INT32_C(65535), &count)))
        return E_BAD_ARGUMENT;
    if ((err = refusal(fw)) != E_OK)
        return err;
    if (!fw->ex.pose_known && !exec_off(&fw->ex))
        return E_POSE_UNKNOWN; /* from the outputs off it jumps to the loading pose (exec_run) */
    err = plan_fit(fw, &src);
    if (err != E_OK)
        return err;
    exec_run(&fw->ex, &src, &fw->plan, (uint16_t)count, &fw->set);
    return E_OK;
}

#if FW_LINE_IO
void console_start(struct fw *fw)
{
    uint8_t err = cmd_run(fw, 0, 1);
    if (err != E_OK)
        pr(fw, FW_STR("[start refused: error:" F_U "]\n"), U(err));
}
#endif

static uint8_t cmd_home(struct fw *fw, char **tok, uint8_t n)
{
    uint8_t err;
    (void)tok;
    (void)n;
    if ((err = refusal(fw)) != E_OK)
        return err;
    fw->con.act = FW_ACT_HOME; /* the home pose is fw.c's (the active plan) */
    return E_OK;
}

static uint8_t cmd_speed(struct fw *fw, char **tok, uint8_t n)
{
    int32_t pct;
    if (n == 2u) {
        if (!parse_num(tok[1], 0, 1, 100, &pct))
            return E_BAD_ARGUMENT;
        exec_set_override(&fw->ex, (uint8_t)pct);
    } else if (n != 1u) {
        return E_BAD_ARGUMENT;
    }
    pr(fw, FW_STR("speed " F_U "%\n"), U(fw->ex.override_pct));
    return E_OK;
}

static uint8_t cmd_upload(struct fw *fw, char **tok, uint8_t n)
{
    (void)tok;
    (void)n;
    if (exec_busy(&fw->ex))
        return E_BUSY;
    fw->con.act = FW_ACT_UPLOAD_BEGIN; /* after the `ok` */
    return E_OK;
}

static uint8_t cmd_save(struct fw *fw, char **tok, uint8_t n)
{
    (void)tok;
    (void)n;
    if (exec_busy(&fw->ex))
        return E_BUSY; /* the EEPROM writes block (~0.16 s on the Uno): never while anything moves */
    return store_save_settings(&fw->st, &fw->set);
}

static uint8_t cmd_unlock(struct fw *fw, char **tok, uint8_t n)
{
    (void)tok;
    (void)n;
    fw->alarm = A_NONE;
    return E_OK;
}

/* One line for a host (plancc flash): the firmware, the board, the plan
 * format it reads and its limits, in plan.bin's units as decimals (rad,
 * rad/s, rad/s^2: exact, 4 and 3 decimals). */
static uint8_t cmd_version(struct fw *fw, char **tok, uint8_t n)
{
    const struct settings *s = &fw->set;
    (void)tok;
    (void)n;
    pr(fw, FW_STR("version " FW_VERSION " board:" FW_BOARD " plan:" F_U " steps:" F_U " bytes:" F_U " settings:" F_U
                  " phi_min:" F_FIX4 " left:" F_FIX4 ".." F_FIX4 " right:" F_FIX4 ".." F_FIX4 " omega_max:" F_MILLI
                  " accel_max:" F_MILLI " tick_hz:" F_U " rig_phi_min:" F_FIX4 "\n"),
       U(PLAN_VERSION), U(PLAN_MAX_STEPS), U(PLAN_MAX_SIZE), U(SETTINGS_VERSION), A(s->phi_min), A(s->cal[0].lo),
       A(s->cal[0].hi), A(s->cal[1].lo), A(s->cal[1].hi), A(s->omega_max), A(s->accel_max), U(s->tick_hz),
       A(FW_RIG_PHI_MIN));
    return E_OK;
}

static uint8_t cmd_status(struct fw *fw, char **tok, uint8_t n)
{
    (void)tok;
    (void)n;
    console_status(fw);
    return E_OK;
}

static uint8_t cmd_hold(struct fw *fw, char **tok, uint8_t n)
{
    (void)tok;
    (void)n;
    exec_hold(&fw->ex);
    return E_OK;
}

static uint8_t cmd_resume(struct fw *fw, char **tok, uint8_t n)
{
    (void)tok;
    (void)n;
    exec_resume(&fw->ex);
    return E_OK;
}

static uint8_t cmd_stop(struct fw *fw, char **tok, uint8_t n)
{
    (void)tok;
    (void)n;
    exec_stop(&fw->ex);
    return E_OK;
}

static uint8_t cmd_help(struct fw *fw, char **tok, uint8_t n)
{
    (void)tok;
    (void)n;
#if FW_HELP_TEXT
    pr(fw, help_text);
#else
    /* "commands: help status ... set; real-time: ? ! ~ ^X": the words of w_commands */
    {
        const char *w = w_commands;
        uint8_t c;
        out_rom(&fw->out, FW_STR("commands:"));
        for (;;) {
            out_char(&fw->out, ' ');
            while ((c = fw_rom_byte(w++)) != 0u)
                out_char(&fw->out, (char)c);
            if (fw_rom_byte(w) == 0u)
                break;
        }
        pr(fw, FW_STR("; real-time: ? ! ~ ^X\n"));
    }
#endif
    return E_OK;
}

static uint8_t command(struct fw *fw, char **tok, uint8_t n)
{
    uint8_t c = lookup(tok[0], w_commands), words;
    if (c == NONE)
        return E_UNKNOWN_COMMAND;
    words = fw_rom_byte(&command_words[c]);
    if (words != 0u && words != n)
        return E_UNKNOWN_COMMAND;
    switch (c) {
#define CMD_CASE(name, words, help)                                            \
    case C_##name:                                                             \
        return cmd_##name(fw, tok, n);
        CONSOLE_COMMANDS(CMD_CASE)
#undef CMD_CASE
    default:
        return E_UNKNOWN_COMMAND; /* not reached: c is an index of the list */
    }
}

uint8_t console_line(struct fw *fw, char *line)
{
    char *tok[FW_LINE_WORDS + 1u];
    uint8_t n = 0, err = E_OK;
    char *p = line;

    while (*p) {
        while (*p == ' ' || *p == '\t')
            *p++ = '\0';
        if (!*p)
            break;
        if (n == FW_LINE_WORDS) {
            err = E_BAD_ARGUMENT;
            break;
        }
        tok[n++] = p;
        for (; *p && *p != ' ' && *p != '\t'; p++)
            if (*p >= 'A' && *p <= 'Z')
                *p = (char)(*p - 'A' + 'a');
    }
    tok[n] = 0; /* lookup(NULL): a missing word is in no list */
    fw->con.act = FW_ACT_NONE;
    /* an empty line: ok, as Grbl (hosts use it to sync) */
    if (err == E_OK && n != 0u)
        err = command(fw, tok, n);
    if (err == E_OK)
        out_ok(&fw->out);
    else
        out_error(&fw->out, err);
    return fw->con.act;
}

FW_NOINLINE uint8_t console_byte(struct fw *fw, uint8_t c)
{
    struct console *con = &fw->con;
    uint8_t a = FW_ACT_NONE;
    if (fw->ex.slip && exec_busy(&fw->ex)) {
        /* the key of the slip test: stop where the palm is, report; the
         * byte is not part of a line */
        exec_stop(&fw->ex);
        console_slip(fw, 0);
        return FW_ACT_NONE;
    }
    if (c == '\r' || c == '\n') {
        if (c == '\n' && con->last_cr) {
            con->last_cr = 0;
            return FW_ACT_NONE; /* CR LF is one line end */
        }
        con->last_cr = c == '\r';
        if (con->line_err != E_OK) {
            out_error(&fw->out, con->line_err);
        } else {
            con->line[con->len] = '\0';
            a = console_line(fw, con->line);
        }
        con->len = 0;
        con->line_err = E_OK;
        return a;
    }
    con->last_cr = 0;
    if (con->line_err != E_OK)
        return FW_ACT_NONE; /* the rest of a bad line, up to its end */
    if (con->len >= FW_LINE_MAX - 1u) {
        con->line_err = E_LINE_TOO_LONG;
        return FW_ACT_NONE;
    }
    con->line[con->len++] = (char)c;
    return FW_ACT_NONE;
}
