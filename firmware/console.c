/* The line console (docs/console.md): one command per line, replies `ok`
 * or `error:<code> <text>`, Grbl habits. Lines are split into tokens in
 * place; numbers are parsed as fixed point (no floating point, no libc). */
#include "errors.h"
#include "fw.h"
#include "fw_port.h"
#include "hal.h"
#include "kin.h"

#define MAX_TOKENS 6u

/* ---- parsing ---------------------------------------------------------- */

static char lower(char c) { return (c >= 'A' && c <= 'Z') ? (char)(c - 'A' + 'a') : c; }

/* Does the (lower-case) token equal a ROM string? */
static uint8_t tok_is(const char *tok, const char *rom)
{
    uint8_t c;
    if (!tok)
        return 0;
    while ((c = fw_rom_byte(rom)) != 0u) {
        if ((uint8_t)*tok != c)
            return 0;
        tok++;
        rom++;
    }
    return *tok == '\0';
}

/* Parse "[+-]digits[.digits]" as an integer scaled by 10^decimals, rounded
 * half away from zero at the first digit beyond. |value| <= 10^8. */
static uint8_t parse_fixed(const char *s, uint8_t decimals, int32_t *out)
{
    int32_t v = 0;
    uint8_t neg = 0, digits = 0, frac = 0, seen_point = 0, round_up = 0;
    if (!s)
        return 0;
    if (*s == '+' || *s == '-') {
        neg = *s == '-';
        s++;
    }
    for (; *s; s++) {
        if (*s == '.') {
            if (seen_point)
                return 0;
            seen_point = 1;
            continue;
        }
        if (*s < '0' || *s > '9')
            return 0;
        digits++;
        if (seen_point && frac >= decimals) {
            if (frac == decimals && *s >= '5')
                round_up = 1;
            if (frac <= decimals)
                frac++;
            continue;
        }
        if (v > INT32_C(10000000))
            return 0;
        v = v * 10 + (*s - '0');
        if (seen_point)
            frac++;
    }
    if (digits == 0u)
        return 0;
    if (frac > decimals)
        frac = decimals;
    while (frac < decimals) {
        if (v > INT32_C(10000000))
            return 0;
        v *= 10;
        frac++;
    }
    v += round_up;
    if (v > INT32_C(100000000))
        return 0;
    *out = neg ? -v : v;
    return 1;
}

static uint8_t parse_channel(const char *tok, uint8_t *ch)
{
    if (tok_is(tok, FW_STR("left"))) {
        *ch = HAL_PWM_LEFT;
        return 1;
    }
    if (tok_is(tok, FW_STR("right"))) {
        *ch = HAL_PWM_RIGHT;
        return 1;
    }
    return 0;
}

/* ---- output helpers ----------------------------------------------------- */

static void out_deg_e4(struct out *o, int32_t e4) { out_fixed(o, kin_e4_to_cdeg(e4), 2); }
/* twice an angle in 1e-4 rad, as degrees */
static void out_deg_e4x2(struct out *o, int32_t e4x2)
{
    int32_t cd2 = kin_e4_to_cdeg(e4x2);
    out_fixed(o, cd2 >= 0 ? (cd2 + 1) / 2 : -((-cd2 + 1) / 2), 2);
}
static void out_us(struct out *o, uint16_t half) { out_fixed(o, (int32_t)half * 5, 1); }
static void out_milli(struct out *o, uint32_t v) { out_fixed(o, (int32_t)v, 3); }

static void ok(struct fw *fw) { out_ok(&fw->out); }
static void fail(struct fw *fw, uint8_t code) { out_error(&fw->out, code); }

/* ---- status and reports ------------------------------------------------- */

void console_banner(struct fw *fw)
{
    out_rom(&fw->out, FW_STR("palmorient " FW_VERSION " ['help' for help]"));
    out_nl(&fw->out);
}

static const char *state_name(const struct fw *fw)
{
    const struct exec *ex = &fw->ex;
    if (ex->held && ex->state != EX_IDLE)
        return FW_STR("Hold");
    switch (ex->state) {
    case EX_MOVE:
        return FW_STR("Jog");
    case EX_APPROACH:
        return FW_STR("Approach");
    case EX_RUN:
        return FW_STR("Run");
    default:
        return ex->raw ? FW_STR("Raw") : FW_STR("Idle");
    }
}

void console_status(struct fw *fw)
{
    struct out *o = &fw->out;
    struct exec *ex = &fw->ex;
    uint8_t ch;
    out_char(o, '<');
    out_rom(o, state_name(fw));
    out_rom(o, FW_STR("|phi:"));
    if (ex->pose_known) {
        out_deg_e4(o, ex->phi);
        out_rom(o, FW_STR("|beta:"));
        out_deg_e4(o, ex->beta);
    } else {
        out_rom(o, FW_STR("?|beta:?"));
    }
    for (ch = 0; ch < 2u; ch++) {
        int32_t psi2 = ch == HAL_PWM_LEFT ? kin_psi2_left(ex->phi, ex->beta) : kin_psi2_right(ex->phi, ex->beta);
        out_rom(o, ch == HAL_PWM_LEFT ? FW_STR("|left:") : FW_STR("|right:"));
        if (ex->pose_known)
            out_deg_e4x2(o, psi2);
        else
            out_char(o, '?');
        out_char(o, ',');
        out_us(o, ex->pulse[ch]);
    }
    out_rom(o, FW_STR("|plan:"));
    if (fw->st.active != ST_NONE)
        out_hex(o, fw->plan.id, 8);
    else
        out_rom(o, FW_STR("none"));
    out_rom(o, FW_STR("|step:"));
    out_u32(o, (ex->state == EX_RUN) ? (uint32_t)ex->step + 1u : 0u);
    out_char(o, '/');
    out_u32(o, fw->st.active != ST_NONE ? fw->plan.step_count : 0u);
    out_rom(o, FW_STR("|run:"));
    out_u32(o, (ex->state == EX_RUN || ex->state == EX_APPROACH) ? ex->run_no : 0u);
    out_char(o, '/');
    out_u32(o, ex->runs_total);
    out_rom(o, FW_STR("|speed:"));
    out_u32(o, ex->override_pct);
    out_char(o, '>');
    out_nl(o);
}

static void cal_line(struct fw *fw, uint8_t ch)
{
    struct out *o = &fw->out;
    const struct servo_cal *c = &fw->set.cal[ch];
    out_rom(o, ch == HAL_PWM_LEFT ? FW_STR("cal left: ") : FW_STR("cal right: "));
    out_deg_e4(o, c->a0);
    out_rom(o, FW_STR(" deg = "));
    out_us(o, c->p0);
    out_rom(o, FW_STR(" us, "));
    out_deg_e4(o, c->a1);
    out_rom(o, FW_STR(" deg = "));
    out_us(o, c->p1);
    out_rom(o, FW_STR(" us, travel "));
    out_deg_e4(o, c->lo);
    out_rom(o, FW_STR(".."));
    out_deg_e4(o, c->hi);
    out_rom(o, FW_STR(" deg ("));
    out_us(o, kin_pulse(c, INT32_C(2) * c->lo));
    out_rom(o, FW_STR(".."));
    out_us(o, kin_pulse(c, INT32_C(2) * c->hi));
    out_rom(o, FW_STR(" us)"));
    out_nl(o);
}

/* ---- settings by name (`set`) ------------------------------------------ */

enum { U_DEG, U_MILLI, U_INT };
struct opt {
    const char *name;
    uint8_t unit;
};
static const char n_phi_min[] FW_ROM = "phi_min";
static const char n_left_min[] FW_ROM = "left_min";
static const char n_left_max[] FW_ROM = "left_max";
static const char n_right_min[] FW_ROM = "right_min";
static const char n_right_max[] FW_ROM = "right_max";
static const char n_omega_max[] FW_ROM = "omega_max";
static const char n_accel_max[] FW_ROM = "accel_max";
static const char n_jog_omega[] FW_ROM = "jog_omega";
static const char n_jog_accel[] FW_ROM = "jog_accel";
static const char n_tick_hz[] FW_ROM = "tick_hz";
#define N_OPTS 10u
static const char *const opt_names[N_OPTS] FW_ROM = {n_phi_min,   n_left_min,  n_left_max,  n_right_min,
                                                     n_right_max, n_omega_max, n_accel_max, n_jog_omega,
                                                     n_jog_accel, n_tick_hz};

static const char *opt_name(uint8_t i)
{
#ifdef __AVR__
    return (const char *)pgm_read_ptr(&opt_names[i]);
#else
    return opt_names[i];
#endif
}

static uint8_t opt_unit(uint8_t i) { return i <= 4u ? U_DEG : (i <= 8u ? U_MILLI : U_INT); }

/* the field of option i, as a signed value in its storage unit */
static int32_t opt_get(const struct settings *s, uint8_t i)
{
    switch (i) {
    case 0: return s->phi_min;
    case 1: return s->cal[HAL_PWM_LEFT].lo;
    case 2: return s->cal[HAL_PWM_LEFT].hi;
    case 3: return s->cal[HAL_PWM_RIGHT].lo;
    case 4: return s->cal[HAL_PWM_RIGHT].hi;
    case 5: return s->omega_max;
    case 6: return s->accel_max;
    case 7: return s->jog_omega;
    case 8: return s->jog_accel;
    default: return s->tick_hz;
    }
}

static void opt_set(struct settings *s, uint8_t i, int32_t v)
{
    switch (i) {
    case 0: s->phi_min = (uint16_t)v; break;
    case 1: s->cal[HAL_PWM_LEFT].lo = (int16_t)v; break;
    case 2: s->cal[HAL_PWM_LEFT].hi = (int16_t)v; break;
    case 3: s->cal[HAL_PWM_RIGHT].lo = (int16_t)v; break;
    case 4: s->cal[HAL_PWM_RIGHT].hi = (int16_t)v; break;
    case 5: s->omega_max = (uint16_t)v; break;
    case 6: s->accel_max = (uint16_t)v; break;
    case 7: s->jog_omega = (uint16_t)v; break;
    case 8: s->jog_accel = (uint16_t)v; break;
    default: s->tick_hz = (uint16_t)v; break;
    }
}

static void opt_print(struct fw *fw, uint8_t i)
{
    struct out *o = &fw->out;
    int32_t v = opt_get(&fw->set, i);
    out_rom(o, opt_name(i));
    out_char(o, ' ');
    if (opt_unit(i) == U_DEG) {
        out_deg_e4(o, v);
        out_rom(o, FW_STR(" deg"));
    } else if (opt_unit(i) == U_MILLI) {
        out_milli(o, (uint32_t)v);
        out_rom(o, i == 5u || i == 7u ? FW_STR(" rad/s") : FW_STR(" rad/s^2"));
    } else {
        out_u32(o, (uint32_t)v);
        out_rom(o, FW_STR(" Hz"));
    }
    out_nl(o);
}

static void cmd_set(struct fw *fw, char **tok, uint8_t n)
{
    uint8_t i;
    int32_t v;
    struct settings t;
    if (n == 1u) {
        for (i = 0; i < N_OPTS; i++)
            opt_print(fw, i);
        ok(fw);
        return;
    }
    for (i = 0; i < N_OPTS; i++)
        if (tok_is(tok[1], opt_name(i)))
            break;
    if (i == N_OPTS || n != 3u) {
        fail(fw, E_BAD_ARGUMENT);
        return;
    }
    if (opt_unit(i) == U_DEG) {
        if (!parse_fixed(tok[2], 2, &v) || v < -INT32_C(36000) || v > INT32_C(36000)) {
            fail(fw, E_BAD_ARGUMENT);
            return;
        }
        v = kin_cdeg_to_e4(v);
    } else if (!parse_fixed(tok[2], opt_unit(i) == U_MILLI ? 3u : 0u, &v) || v <= 0 || v > INT32_C(65535)) {
        fail(fw, E_BAD_ARGUMENT);
        return;
    }
    if (i == 9u && exec_busy(&fw->ex)) {
        fail(fw, E_BUSY);
        return;
    }
    t = fw->set;
    opt_set(&t, i, v);
    if (settings_check(&t) != E_OK) {
        fail(fw, settings_check(&t));
        return;
    }
    fw->set = t;
    if (i == 9u) {
        exec_set_tick_hz(&fw->ex, t.tick_hz);
        hal_tick_set_rate(t.tick_hz);
    }
    opt_print(fw, i);
    ok(fw);
}

static void cmd_limits(struct fw *fw)
{
    struct out *o = &fw->out;
    out_rom(o, FW_STR("limits: phi >= "));
    out_deg_e4(o, fw->set.phi_min);
    out_rom(o, FW_STR(" deg, left "));
    out_deg_e4(o, fw->set.cal[HAL_PWM_LEFT].lo);
    out_rom(o, FW_STR(".."));
    out_deg_e4(o, fw->set.cal[HAL_PWM_LEFT].hi);
    out_rom(o, FW_STR(" deg, right "));
    out_deg_e4(o, fw->set.cal[HAL_PWM_RIGHT].lo);
    out_rom(o, FW_STR(".."));
    out_deg_e4(o, fw->set.cal[HAL_PWM_RIGHT].hi);
    out_rom(o, FW_STR(" deg, omega <= "));
    out_milli(o, fw->set.omega_max);
    out_rom(o, FW_STR(" rad/s, accel <= "));
    out_milli(o, fw->set.accel_max);
    out_rom(o, FW_STR(" rad/s^2, jog "));
    out_milli(o, fw->set.jog_omega);
    out_rom(o, FW_STR(" rad/s "));
    out_milli(o, fw->set.jog_accel);
    out_rom(o, FW_STR(" rad/s^2, tick "));
    out_u32(o, fw->set.tick_hz);
    out_rom(o, FW_STR(" Hz, speed "));
    out_u32(o, fw->ex.override_pct);
    out_char(o, '%');
    out_nl(o);
    ok(fw);
}

/* ---- motion commands -------------------------------------------------- */

/* A jog target inside the soft limits: the cone, phi_min, both travels. */
static uint8_t pose_allowed(const struct fw *fw, int32_t phi, int32_t beta)
{
    return kin_in_cone(phi, beta) && phi >= (int32_t)fw->set.phi_min &&
           kin_palm_in_range(&fw->set.cal[HAL_PWM_LEFT], kin_psi2_left(phi, beta)) &&
           kin_palm_in_range(&fw->set.cal[HAL_PWM_RIGHT], kin_psi2_right(phi, beta));
}

static uint8_t parse_angle(const char *tok, int32_t *e4)
{
    int32_t cdeg;
    if (!parse_fixed(tok, 2, &cdeg) || cdeg < -INT32_C(36000) || cdeg > INT32_C(36000))
        return 0;
    *e4 = kin_cdeg_to_e4(cdeg);
    return 1;
}

static void cmd_jog(struct fw *fw, char **tok, uint8_t n)
{
    struct exec *ex = &fw->ex;
    uint8_t i = 1, rel = 0, ch;
    int32_t phi = ex->phi, beta = ex->beta, v;
    if (exec_busy(ex)) {
        fail(fw, E_BUSY);
        return;
    }
    if (!ex->pose_known) {
        fail(fw, E_POSE_UNKNOWN);
        return;
    }
    if (i < n && tok_is(tok[i], FW_STR("rel"))) {
        rel = 1;
        i++;
    } else if (i < n && tok_is(tok[i], FW_STR("abs"))) {
        i++;
    }
    if (i >= n) {
        fail(fw, E_BAD_ARGUMENT);
        return;
    }
    if (parse_channel(tok[i], &ch)) {
        int32_t l2 = kin_psi2_left(phi, beta), r2 = kin_psi2_right(phi, beta);
        int32_t *p2 = ch == HAL_PWM_LEFT ? &l2 : &r2;
        if (n != i + 2u || !parse_angle(tok[i + 1u], &v)) {
            fail(fw, E_BAD_ARGUMENT);
            return;
        }
        *p2 = rel ? *p2 + 2 * v : 2 * v;
        /* phi = psi_L - psi_R, beta = (psi_L + psi_R - pi) / 2 */
        phi = fw_div_round(l2 - r2, 2);
        beta = fw_div_round(l2 + r2 - INT32_C(2) * KIN_PI, 4);
    } else {
        uint8_t any = 0;
        while (i < n) {
            uint8_t is_phi = tok_is(tok[i], FW_STR("phi"));
            if ((!is_phi && !tok_is(tok[i], FW_STR("beta"))) || i + 1u >= n || !parse_angle(tok[i + 1u], &v)) {
                fail(fw, E_BAD_ARGUMENT);
                return;
            }
            if (is_phi)
                phi = rel ? phi + v : v;
            else
                beta = rel ? beta + v : v;
            any = 1;
            i = (uint8_t)(i + 2u);
        }
        if (!any) {
            fail(fw, E_BAD_ARGUMENT);
            return;
        }
    }
    if (!pose_allowed(fw, phi, beta)) {
        fail(fw, E_SOFT_LIMIT);
        return;
    }
    exec_move_to(ex, phi, beta, &fw->set);
    ok(fw);
}

static void cmd_pulse(struct fw *fw, char **tok, uint8_t n)
{
    uint8_t ch;
    int32_t tenths;
    if (n != 3u || !parse_channel(tok[1], &ch) || !parse_fixed(tok[2], 1, &tenths) || tenths < INT32_C(5000) ||
        tenths > INT32_C(25000)) {
        fail(fw, E_BAD_ARGUMENT);
        return;
    }
    if (exec_busy(&fw->ex)) {
        fail(fw, E_BUSY);
        return;
    }
    exec_raw_pulse(&fw->ex, ch, (uint16_t)((tenths + 2) / 5), &fw->set);
    ok(fw);
}

static void cmd_cal(struct fw *fw, char **tok, uint8_t n)
{
    uint8_t ch, err;
    if (n == 2u && tok_is(tok[1], FW_STR("show"))) {
        cal_line(fw, HAL_PWM_LEFT);
        cal_line(fw, HAL_PWM_RIGHT);
        ok(fw);
        return;
    }
    if (n == 2u && tok_is(tok[1], FW_STR("save"))) {
        err = store_save_settings(&fw->st, &fw->set);
        if (err != E_OK)
            fail(fw, err);
        else
            ok(fw);
        return;
    }
    if ((n == 2u || n == 3u) && tok_is(tok[1], FW_STR("reset"))) {
        if (exec_busy(&fw->ex)) {
            fail(fw, E_BUSY);
            return;
        }
        if (n == 3u) {
            if (!parse_channel(tok[2], &ch)) {
                fail(fw, E_BAD_ARGUMENT);
                return;
            }
            settings_default_cal(&fw->set, ch);
        } else {
            settings_default_cal(&fw->set, HAL_PWM_LEFT);
            settings_default_cal(&fw->set, HAL_PWM_RIGHT);
        }
        /* the servos stay where they are; the pose follows the new table */
        exec_raw_pulse(&fw->ex, HAL_PWM_LEFT, fw->ex.pulse[HAL_PWM_LEFT], &fw->set);
        cal_line(fw, HAL_PWM_LEFT);
        cal_line(fw, HAL_PWM_RIGHT);
        ok(fw);
        return;
    }
    if (n == 3u && parse_channel(tok[1], &ch)) {
        int32_t a;
        struct servo_cal c = fw->set.cal[ch];
        if (!parse_angle(tok[2], &a) || a < 0 || a > KIN_PI) {
            fail(fw, E_BAD_ARGUMENT);
            return;
        }
        if (exec_busy(&fw->ex)) {
            fail(fw, E_BUSY);
            return;
        }
        /* the two-point method: this pulse is the palm angle a; it replaces
         * the stored point nearer in angle */
        if (fw_abs32(a - c.a0) <= fw_abs32(a - c.a1)) {
            c.a0 = (int16_t)a;
            c.p0 = fw->ex.pulse[ch];
        } else {
            c.a1 = (int16_t)a;
            c.p1 = fw->ex.pulse[ch];
        }
        if (kin_cal_check(&c) != E_OK) {
            fail(fw, E_BAD_CALIBRATION);
            return;
        }
        fw->set.cal[ch] = c;
        exec_raw_pulse(&fw->ex, ch, fw->ex.pulse[ch], &fw->set);
        cal_line(fw, ch);
        ok(fw);
        return;
    }
    fail(fw, E_BAD_ARGUMENT);
}

static uint8_t plan_fit(struct fw *fw, struct plan_src *src)
{
    if (fw->st.active == ST_NONE)
        return E_NO_PLAN;
    src->ram = 0;
    src->base = store_slot_base(fw->st.active);
    src->len = fw->st.len[fw->st.active];
    return plan_check_limits(src, &fw->plan, &fw->set);
}

static void cmd_plan_info(struct fw *fw)
{
    struct out *o = &fw->out;
    struct plan_src src;
    uint8_t fit = plan_fit(fw, &src);
    const struct plan_hdr *h = &fw->plan;
    if (fw->st.active == ST_NONE) {
        out_rom(o, FW_STR("plan: none"));
        out_nl(o);
        ok(fw);
        return;
    }
    out_rom(o, FW_STR("plan: id "));
    out_hex(o, h->id, 8);
    out_rom(o, FW_STR(" slot "));
    out_u32(o, fw->st.active);
    out_rom(o, FW_STR(" gen "));
    out_u32(o, fw->st.gen[fw->st.active]);
    out_rom(o, FW_STR(" bytes "));
    out_u32(o, src.len);
    out_rom(o, FW_STR(" steps "));
    out_u32(o, h->step_count);
    out_rom(o, FW_STR(" flags "));
    out_hex(o, h->flags, 2);
    out_rom(o, FW_STR(" start "));
    out_hex(o, h->start, 2);
    out_rom(o, FW_STR(" goal "));
    out_hex(o, h->goal, 2);
    out_rom(o, FW_STR(" edges "));
    out_u32(o, h->edge_count);
    out_nl(o);
    out_rom(o, FW_STR("plan: load phi "));
    out_deg_e4(o, h->load_phi);
    out_rom(o, FW_STR(" beta "));
    out_deg_e4(o, h->load_beta);
    out_rom(o, FW_STR(" deg, accel "));
    out_milli(o, h->accel);
    out_rom(o, FW_STR(" rad/s^2, mu_max "));
    out_fixed(o, h->mu_max, 4);
    out_rom(o, FW_STR(", duration "));
    out_u32(o, plan_duration_ms(&src, h));
    out_rom(o, FW_STR(" ms, fits "));
    if (fit == E_OK) {
        out_rom(o, FW_STR("yes"));
    } else {
        out_rom(o, FW_STR("no (error:"));
        out_u32(o, fit);
        out_char(o, ' ');
        out_rom(o, fw_error_text(fit));
        out_char(o, ')');
    }
    out_nl(o);
    ok(fw);
}

static void cmd_run(struct fw *fw, char **tok, uint8_t n)
{
    struct plan_src src;
    int32_t count = 1;
    uint8_t err;
    if (n > 2u || (n == 2u && (!parse_fixed(tok[1], 0, &count) || count < 0 || count > INT32_C(65535)))) {
        fail(fw, E_BAD_ARGUMENT);
        return;
    }
    if (exec_busy(&fw->ex)) {
        fail(fw, E_BUSY);
        return;
    }
    if (!fw->ex.pose_known) {
        fail(fw, E_POSE_UNKNOWN);
        return;
    }
    err = plan_fit(fw, &src);
    if (err != E_OK) {
        fail(fw, err);
        return;
    }
    exec_run(&fw->ex, &src, &fw->plan, (uint16_t)count, &fw->set);
    ok(fw);
}

static void cmd_home(struct fw *fw)
{
    int32_t phi, beta;
    if (exec_busy(&fw->ex)) {
        fail(fw, E_BUSY);
        return;
    }
    fw_home_pose(fw, &phi, &beta);
    if (fw->ex.pose_known)
        exec_move_to(&fw->ex, phi, beta, &fw->set);
    else
        exec_jump(&fw->ex, phi, beta, &fw->set);
    ok(fw);
}

static void cmd_speed(struct fw *fw, char **tok, uint8_t n)
{
    int32_t pct;
    if (n == 2u) {
        if (!parse_fixed(tok[1], 0, &pct) || pct < 1 || pct > 100) {
            fail(fw, E_BAD_ARGUMENT);
            return;
        }
        exec_set_override(&fw->ex, (uint8_t)pct);
    } else if (n != 1u) {
        fail(fw, E_BAD_ARGUMENT);
        return;
    }
    out_rom(&fw->out, FW_STR("speed "));
    out_u32(&fw->out, fw->ex.override_pct);
    out_char(&fw->out, '%');
    out_nl(&fw->out);
    ok(fw);
}

static const char help_text[] FW_ROM =
    "commands (one per line; replies ok or error:<code> <text>):\r\n"
    "  status | ?                 state, phi, beta, palms (deg, us), plan, step\r\n"
    "  jog [rel] left|right <deg> move one palm (absolute, or relative with rel)\r\n"
    "  jog [rel] [phi <deg>] [beta <deg>]\r\n"
    "  pulse left|right <us>      raw pulse, for calibration\r\n"
    "  cal left|right <deg>       this pulse is that palm angle (left 90/180, right 0/90)\r\n"
    "  cal show | cal save | cal reset [left|right]\r\n"
    "  plan info | upload | run [count, 0 = until stop]\r\n"
    "  hold | resume | stop | home | speed [percent] | limits\r\n"
    "  set [name value] | save    options; save stores calibration and options\r\n"
    "real-time: ? status, ! hold, ~ resume, Ctrl-X stop\r\n";

void console_line(struct fw *fw, char *line)
{
    char *tok[MAX_TOKENS];
    uint8_t n = 0;
    char *p = line;
    struct exec *ex = &fw->ex;

    while (*p) {
        while (*p == ' ' || *p == '\t')
            *p++ = '\0';
        if (!*p)
            break;
        if (n == MAX_TOKENS) {
            fail(fw, E_BAD_ARGUMENT);
            return;
        }
        tok[n++] = p;
        while (*p && *p != ' ' && *p != '\t') {
            *p = lower(*p);
            p++;
        }
    }
    if (n == 0u) {
        ok(fw); /* an empty line: ok, as Grbl (hosts use it to sync) */
        return;
    }
    if (tok_is(tok[0], FW_STR("help"))) {
        out_rom(&fw->out, help_text);
        ok(fw);
    } else if (tok_is(tok[0], FW_STR("status"))) {
        console_status(fw);
        ok(fw);
    } else if (tok_is(tok[0], FW_STR("jog"))) {
        cmd_jog(fw, tok, n);
    } else if (tok_is(tok[0], FW_STR("pulse"))) {
        cmd_pulse(fw, tok, n);
    } else if (tok_is(tok[0], FW_STR("cal"))) {
        cmd_cal(fw, tok, n);
    } else if (tok_is(tok[0], FW_STR("save")) && n == 1u) {
        uint8_t err = store_save_settings(&fw->st, &fw->set);
        if (err != E_OK)
            fail(fw, err);
        else
            ok(fw);
    } else if (tok_is(tok[0], FW_STR("plan")) && n == 2u && tok_is(tok[1], FW_STR("info"))) {
        cmd_plan_info(fw);
    } else if (tok_is(tok[0], FW_STR("upload")) && n == 1u) {
        if (exec_busy(ex)) {
            fail(fw, E_BUSY);
            return;
        }
        ok(fw);
        upload_begin_mode(fw);
    } else if (tok_is(tok[0], FW_STR("run"))) {
        cmd_run(fw, tok, n);
    } else if (tok_is(tok[0], FW_STR("hold")) && n == 1u) {
        exec_hold(ex);
        ok(fw);
    } else if (tok_is(tok[0], FW_STR("resume")) && n == 1u) {
        exec_resume(ex);
        ok(fw);
    } else if (tok_is(tok[0], FW_STR("stop")) && n == 1u) {
        exec_stop(ex);
        ok(fw);
    } else if (tok_is(tok[0], FW_STR("home")) && n == 1u) {
        cmd_home(fw);
    } else if (tok_is(tok[0], FW_STR("speed"))) {
        cmd_speed(fw, tok, n);
    } else if (tok_is(tok[0], FW_STR("limits")) && n == 1u) {
        cmd_limits(fw);
    } else if (tok_is(tok[0], FW_STR("set"))) {
        cmd_set(fw, tok, n);
    } else {
        fail(fw, E_UNKNOWN_COMMAND);
    }
}
