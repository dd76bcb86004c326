#include "settings.h"
#include "crc.h"
#include "errors.h"
#include "fw_port.h"
#include "hal.h"

void settings_default_cal(struct settings *s, uint8_t channel)
{
    struct servo_cal *c = &s->cal[channel];
    if (channel == HAL_PWM_LEFT) {
        /* left palm: 90 deg -> 1450 us, 180 deg -> 2250 us; travel 30..180 deg */
        c->a0 = 15708;
        c->p0 = 2900;
        c->a1 = 31416;
        c->p1 = 4500;
        c->lo = 5236;
        c->hi = 31416;
    } else {
        /* right palm: 0 deg -> 1025 us, 90 deg -> 1825 us; travel 0..150 deg */
        c->a0 = 0;
        c->p0 = 2050;
        c->a1 = 15708;
        c->p1 = 3650;
        c->lo = 0;
        c->hi = 26180;
    }
}

void settings_defaults(struct settings *s)
{
    settings_default_cal(s, HAL_PWM_LEFT);
    settings_default_cal(s, HAL_PWM_RIGHT);
    s->phi_min = 5000;    /* 0.5 rad, the thesis' limit */
    s->omega_max = 3000;  /* 3 rad/s: a hobby servo (0.17 s/60 deg = 6 rad/s unloaded) with margin */
    s->accel_max = 50000; /* 50 rad/s^2 */
    s->jog_omega = 1000;  /* 1 rad/s */
    s->jog_accel = 4000;  /* 4 rad/s^2 */
    s->tick_hz = 50;      /* the servo frame rate */
}

uint8_t settings_tick_hz_ok(uint16_t hz)
{
    return hz >= 50u && hz <= 500u && (UINT32_C(1000000) % hz) == 0u;
}

uint8_t settings_check(const struct settings *s)
{
    uint8_t ch;
    for (ch = 0; ch < 2u; ch++)
        if (kin_cal_check(&s->cal[ch]) != E_OK)
            return E_BAD_CALIBRATION;
    if (s->phi_min == 0u || s->phi_min >= (uint16_t)KIN_PI)
        return E_BAD_ARGUMENT;
    if (s->omega_max == 0u || s->accel_max == 0u || s->jog_omega == 0u || s->jog_accel == 0u)
        return E_BAD_ARGUMENT;
    if (!settings_tick_hz_ok(s->tick_hz))
        return E_BAD_ARGUMENT;
    return E_OK;
}

static void put_cal(uint8_t *p, const struct servo_cal *c)
{
    fw_put_u16(p + 0, (uint16_t)c->a0);
    fw_put_u16(p + 2, c->p0);
    fw_put_u16(p + 4, (uint16_t)c->a1);
    fw_put_u16(p + 6, c->p1);
    fw_put_u16(p + 8, (uint16_t)c->lo);
    fw_put_u16(p + 10, (uint16_t)c->hi);
}

static void get_cal(const uint8_t *p, struct servo_cal *c)
{
    c->a0 = fw_get_i16(p + 0);
    c->p0 = fw_get_u16(p + 2);
    c->a1 = fw_get_i16(p + 4);
    c->p1 = fw_get_u16(p + 6);
    c->lo = fw_get_i16(p + 8);
    c->hi = fw_get_i16(p + 10);
}

void settings_encode(const struct settings *s, uint16_t seq, uint8_t *rec)
{
    uint8_t i;
    for (i = 0; i < SETTINGS_RECORD_SIZE; i++)
        rec[i] = 0;
    rec[0] = SETTINGS_MAGIC;
    rec[1] = SETTINGS_VERSION;
    fw_put_u16(rec + 2, seq);
    put_cal(rec + 4, &s->cal[0]);
    put_cal(rec + 16, &s->cal[1]);
    fw_put_u16(rec + 28, s->phi_min);
    fw_put_u16(rec + 30, s->omega_max);
    fw_put_u16(rec + 32, s->accel_max);
    fw_put_u16(rec + 34, s->jog_omega);
    fw_put_u16(rec + 36, s->jog_accel);
    fw_put_u16(rec + 38, s->tick_hz);
    fw_put_u32(rec + 44, crc32_buf(rec, 44));
}

uint8_t settings_decode(const uint8_t *rec, struct settings *s, uint16_t *seq)
{
    struct settings t;
    if (rec[0] != SETTINGS_MAGIC || rec[1] != SETTINGS_VERSION)
        return E_BAD_ARGUMENT;
    if (crc32_buf(rec, 44) != fw_get_u32(rec + 44))
        return E_BAD_ARGUMENT;
    get_cal(rec + 4, &t.cal[0]);
    get_cal(rec + 16, &t.cal[1]);
    t.phi_min = fw_get_u16(rec + 28);
    t.omega_max = fw_get_u16(rec + 30);
    t.accel_max = fw_get_u16(rec + 32);
    t.jog_omega = fw_get_u16(rec + 34);
    t.jog_accel = fw_get_u16(rec + 36);
    t.tick_hz = fw_get_u16(rec + 38);
    if (settings_check(&t) != E_OK)
        return E_BAD_ARGUMENT;
    *s = t;
    *seq = fw_get_u16(rec + 2);
    return E_OK;
}
