#include "settings.h"
#include "crc.h"
#include "errors.h"
#include "fw_port.h"
#include "hal.h"

/* The defaults, in ROM, copied byte by byte. */
static const struct settings defaults FW_ROM = {
    {/* left palm: 90 deg -> 1450 us, 180 deg -> 2250 us; travel 30..180 deg */
     {15708, 31416, 2900, 4500, 5236, 31416},
     /* right palm: 0 deg -> 1025 us, 90 deg -> 1825 us; travel 0..150 deg */
     {0, 15708, 2050, 3650, 0, 26180}},
    5000,  /* phi_min: 0.5 rad, the thesis' limit */
    3000,  /* omega_max: 3 rad/s: a hobby servo (0.17 s/60 deg = 6 rad/s unloaded) with margin */
    50000, /* accel_max: 50 rad/s^2 */
    1000,  /* jog_omega: 1 rad/s */
    4000,  /* jog_accel: 4 rad/s^2 */
    50,    /* tick_hz: the servo frame rate */
    SETTINGS_START_OFF, /* start_edge: the start input does nothing until set */
    20     /* debounce_ms */
};

static void copy_rom(void *to, const void *rom, uint8_t n)
{
    uint8_t *d = (uint8_t *)to;
    const uint8_t *p = (const uint8_t *)rom;
    while (n--)
        *d++ = fw_rom_byte(p++);
}

void settings_default_cal(struct settings *s, uint8_t channel)
{
    copy_rom(&s->cal[channel], &defaults.cal[channel], (uint8_t)sizeof s->cal[0]);
}

void settings_defaults(struct settings *s) { copy_rom(s, &defaults, (uint8_t)sizeof *s); }

uint8_t settings_tick_hz_ok(uint16_t hz)
{
    return hz >= 50u && hz <= 500u && (UINT32_C(1000000) % hz) == 0u;
}

uint8_t settings_check(const struct settings *s)
{
    uint8_t ch;
    FW_OPAQUE(s); /* smaller: fields relative to s */
    /* the rig first: a travel past it is error:12 even where the calibration would also fail */
    if (s->phi_min < (uint16_t)FW_RIG_PHI_MIN || s->cal[0].lo < FW_RIG_LEFT_MIN || s->cal[0].hi > KIN_PI ||
        s->cal[1].lo < 0 || s->cal[1].hi > FW_RIG_RIGHT_MAX)
        return E_RIG_LIMIT;
    for (ch = 0; ch < 2u; ch++)
        if (kin_cal_check(&s->cal[ch]) != E_OK)
            return E_BAD_CALIBRATION;
    if (s->phi_min >= (uint16_t)KIN_PI)
        return E_BAD_ARGUMENT;
    if (s->start_edge > SETTINGS_START_FALLING || s->debounce_ms == 0u || s->debounce_ms > 1000u)
        return E_BAD_ARGUMENT;
    if (s->omega_max == 0u || s->accel_max == 0u || s->jog_omega == 0u || s->jog_accel == 0u)
        return E_BAD_ARGUMENT;
    if (!settings_tick_hz_ok(s->tick_hz))
        return E_BAD_ARGUMENT;
    return E_OK;
}

/* The record holds the 20 16-bit fields of struct settings in struct order,
 * except that each calibration is stored a0, p0, a1, p1, lo, hi while the
 * struct has a0, a1, p0, p1, lo, hi: word k of the record is a word
 * of the struct: copy_words() maps them. */
#define SETTINGS_WORDS 20u
#define SETTINGS_V1_WORDS 18u /* a v1 record: the words before start_edge */
typedef char settings_are_20_words[(sizeof(struct settings) == 2u * SETTINGS_WORDS) ? 1 : -1];

/* Record words <-> struct words, in either direction (w is only read when
 * encoding). */
static void copy_words(uint8_t *rec, uint16_t *w, uint8_t encode, uint8_t words)
{
    uint8_t i, j = 0, k;
    for (i = 0; i < words; i++) {
        k = i;
        if (i < 12u && (j == 1u || j == 2u))
            k = (uint8_t)(i + 3u - 2u * j); /* 1 <-> 2 */
        if (++j == 6u)
            j = 0;
        if (encode)
            fw_put_u16(rec + 4u + 2u * i, w[k]);
        else
            w[k] = fw_get_u16(rec + 4u + 2u * i);
    }
}

void settings_encode(const struct settings *s, uint16_t seq, uint8_t *rec)
{
    uint8_t i;
    for (i = 0; i < SETTINGS_RECORD_SIZE; i++)
        rec[i] = 0;
    rec[0] = SETTINGS_MAGIC;
    rec[1] = SETTINGS_VERSION;
    fw_put_u16(rec + 2, seq);
    copy_words(rec, (uint16_t *)(uintptr_t)(const void *)s, 1, SETTINGS_WORDS);
    fw_put_u32(rec + 44, crc32_buf(rec, 44));
}

/* A v1 record's limits into the rig's hard limits (this firmware's;
 * v1 firmware had none): phi_min raised to the floor, the travel's inner
 * ends moved inside; the calibration itself is kept. */
static void migrate_v1(struct settings *t)
{
    if (t->phi_min < (uint16_t)FW_RIG_PHI_MIN)
        t->phi_min = FW_RIG_PHI_MIN;
    if (t->cal[0].lo < FW_RIG_LEFT_MIN)
        t->cal[0].lo = FW_RIG_LEFT_MIN;
    if (t->cal[1].hi > FW_RIG_RIGHT_MAX)
        t->cal[1].hi = FW_RIG_RIGHT_MAX;
    if (t->cal[0].hi > KIN_PI) /* v1 allowed the kinematics' tolerance past the horizontal */
        t->cal[0].hi = KIN_PI;
    if (t->cal[1].lo < 0)
        t->cal[1].lo = 0;
}

uint8_t settings_decode(const uint8_t *rec, struct settings *s, uint16_t *seq)
{
    struct settings t;
    uint8_t v = rec[1];
    if (rec[0] != SETTINGS_MAGIC)
        return SET_NONE;
    if (crc32_buf(rec, 44) != fw_get_u32(rec + 44))
        return SET_BAD_CRC;
    if (v != 1u && v != SETTINGS_VERSION)
        return SET_BAD_VERSION;
    settings_defaults(&t); /* the fields a v1 record does not have */
    copy_words((uint8_t *)(uintptr_t)rec, (uint16_t *)(void *)&t, 0, v == 1u ? SETTINGS_V1_WORDS : SETTINGS_WORDS);
    if (v == 1u)
        migrate_v1(&t);
    if (settings_check(&t) != E_OK)
        return SET_BAD_VALUES;
    *s = t;
    *seq = fw_get_u16(rec + 2);
    return v == 1u ? SET_MIGRATED : SET_OK;
}
