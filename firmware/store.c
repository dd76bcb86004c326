#include "store.h"
#include "crc.h"
#include "errors.h"
#include "fw_port.h"
#include "hal.h"

uint8_t store_write(uint16_t addr, const uint8_t *data, uint16_t len)
{
    uint16_t i;
    for (i = 0; i < len; i++) {
        uint16_t a = (uint16_t)(addr + i);
        if (hal_storage_read(a) == data[i])
            continue;
        hal_storage_write(a, data[i]);
        hal_watchdog_kick();
        if (hal_storage_read(a) != data[i])
            return E_STORAGE;
    }
    return E_OK;
}

void store_read(uint16_t addr, uint8_t *buf, uint16_t len)
{
    uint16_t i;
    for (i = 0; i < len; i++)
        buf[i] = hal_storage_read((uint16_t)(addr + i));
}

static uint8_t newer(uint16_t a, uint16_t b) { return (int16_t)(uint16_t)(a - b) > 0; }

static uint16_t meta_addr(uint8_t slot) { return (uint16_t)(ST_META_BASE + slot * ST_META_SIZE); }

static void check_slot(struct store *st, uint8_t slot)
{
    uint8_t m[ST_META_SIZE];
    uint16_t base = store_slot_base(slot), len, i;
    uint32_t crc = CRC32_INIT, id;
    st->valid[slot] = 0;
    store_read(meta_addr(slot), m, ST_META_SIZE);
    if (m[0] != ST_META_MAGIC || m[1] != slot || crc16_buf(m, 10) != fw_get_u16(m + 10))
        return;
    len = fw_get_u16(m + 4);
    id = fw_get_u32(m + 6);
    if (len < 36u || len > ST_SLOT_SIZE)
        return;
    for (i = 0; i < (uint16_t)(len - 4u); i++)
        crc = crc32_update(crc, hal_storage_read((uint16_t)(base + i)));
    crc = ~crc;
    {
        uint8_t c[4];
        store_read((uint16_t)(base + len - 4u), c, 4);
        if (crc != id || fw_get_u32(c) != id)
            return;
    }
    st->valid[slot] = 1;
    st->gen[slot] = fw_get_u16(m + 2);
    st->len[slot] = len;
    st->id[slot] = id;
}

static void choose_active(struct store *st)
{
    if (st->valid[0] && st->valid[1])
        st->active = newer(st->gen[1], st->gen[0]) ? 1u : 0u;
    else if (st->valid[0])
        st->active = 0;
    else if (st->valid[1])
        st->active = 1;
    else
        st->active = ST_NONE;
}

void store_init(struct store *st)
{
    check_slot(st, 0);
    check_slot(st, 1);
    choose_active(st);
    st->set_copy = ST_NONE;
    st->set_seq = 0;
}

void store_drop_slot(struct store *st, uint8_t slot)
{
    FW_OPAQUE(st); /* smaller: fields relative to st */
    st->valid[slot] = 0;
    choose_active(st);
}

uint8_t store_upload_slot(const struct store *st)
{
    return st->active == ST_NONE ? 0u : (uint8_t)(st->active ^ 1u);
}

uint8_t store_commit(struct store *st, uint8_t slot, uint16_t len, uint32_t id)
{
    FW_OPAQUE(st); /* smaller: fields relative to st */
    uint8_t m[ST_META_SIZE];
    uint16_t gen = st->active == ST_NONE ? 1u : (uint16_t)(st->gen[st->active] + 1u);
    uint8_t err;
    m[0] = ST_META_MAGIC;
    m[1] = slot;
    fw_put_u16(m + 2, gen);
    fw_put_u16(m + 4, len);
    fw_put_u32(m + 6, id);
    fw_put_u16(m + 10, crc16_buf(m, 10));
    err = store_write(meta_addr(slot), m, ST_META_SIZE);
    if (err != E_OK)
        return err;
    check_slot(st, slot);
    if (!st->valid[slot])
        return E_STORAGE;
    choose_active(st);
    return st->active == slot ? E_OK : E_STORAGE;
}

static FW_NOINLINE uint16_t set_addr(uint8_t copy) { return (uint16_t)(ST_SET_BASE + copy * SETTINGS_RECORD_SIZE); }

uint8_t store_load_settings(struct store *st, struct settings *s)
{
    uint8_t rec[SETTINGS_RECORD_SIZE];
    struct settings t;
    uint16_t seq;
    uint8_t c, r, got = SET_NONE, lost = SET_NONE;
    settings_defaults(s);
    st->set_copy = ST_NONE;
    st->set_seq = 0;
    /* copy 1 wins over copy 0 only when it is newer */
    for (c = 0; c < 2u; c++) {
        store_read(set_addr(c), rec, SETTINGS_RECORD_SIZE);
        r = settings_decode(rec, &t, &seq);
        if (r <= SET_MIGRATED) {
            if (st->set_copy == ST_NONE || newer(seq, st->set_seq)) {
                *s = t;
                st->set_copy = c;
                st->set_seq = seq;
                got = r;
            }
        } else if (r > lost) {
            lost = r;
        }
    }
    return st->set_copy != ST_NONE ? got : lost;
}

uint8_t store_save_settings(struct store *st, const struct settings *s)
{
    uint8_t rec[SETTINGS_RECORD_SIZE];
    uint8_t target = st->set_copy == ST_NONE ? 0u : (uint8_t)(st->set_copy ^ 1u);
    uint16_t seq = (uint16_t)(st->set_seq + 1u);
    uint8_t err;
    if (settings_check(s) != E_OK)
        return E_BAD_ARGUMENT;
    settings_encode(s, seq, rec);
    err = store_write(set_addr(target), rec, SETTINGS_RECORD_SIZE);
    if (err != E_OK)
        return err;
    st->set_copy = target;
    st->set_seq = seq;
    return E_OK;
}
