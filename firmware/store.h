/* Non-volatile storage: two plan slots with a generation counter and two
 * copies of the settings record, so that a power loss during an upload or
 * a save never loses the last good plan or settings. Layout (1 KB EEPROM
 * of an ATmega328P; docs/firmware.md, "Storage"):
 *
 *   0    plan slot 0 (448 bytes)
 *   448  plan slot 1 (448 bytes)
 *   896  slot 0 meta (12 bytes)   908  slot 1 meta (12 bytes)
 *   920  settings copy A (48)     968  settings copy B (48)
 *
 * Meta: 0 magic 0xA5, 1 slot index, 2 generation u16, 4 plan length u16,
 * 6 plan id (its CRC-32) u32, 10 CRC-16 of bytes 0..9. A slot holds the
 * active plan when its meta is valid and its bytes have the meta's length
 * and id (the plan's own CRC-32 checks); of two such slots the one with
 * the newer generation (serial-number arithmetic) wins. Uploads go to the
 * other slot; its meta is written last, after the whole plan checked. */
#ifndef FW_STORE_H
#define FW_STORE_H

#include <stdint.h>
#include "fw_config.h"
#include "settings.h"

#define ST_SLOT_SIZE 448u
#define ST_META_BASE 896u
#define ST_META_SIZE 12u
#define ST_META_MAGIC 0xA5u
#define ST_SET_BASE 920u
#define FW_STORAGE_NEEDED (ST_SET_BASE + 2u * SETTINGS_RECORD_SIZE) /* 1016 */
#define ST_NONE 0xFFu

struct store {
    uint8_t active;     /* slot of the active plan, ST_NONE when there is none */
    uint8_t valid[2];   /* slot holds a complete plan matching its meta */
    uint16_t gen[2];
    uint16_t len[2];
    uint32_t id[2];
    uint8_t set_copy;   /* settings copy holding the current record, ST_NONE if none */
    uint16_t set_seq;
};

/* Write bytes, skipping those that already hold the value (EEPROM wear),
 * reading every written byte back. E_OK, or E_STORAGE at the first byte
 * that did not take. */
uint8_t store_write(uint16_t addr, const uint8_t *data, uint16_t len);
void store_read(uint16_t addr, uint8_t *buf, uint16_t len);
static inline uint16_t store_slot_base(uint8_t slot) { return (uint16_t)(slot ? ST_SLOT_SIZE : 0u); }

/* Scan both slots (meta, length, CRC-32) and choose the active one. */
void store_init(struct store *st);
/* Forget a slot (it failed a later check); chooses the other if valid. */
void store_drop_slot(struct store *st, uint8_t slot);
/* The slot an upload writes to: never the active one. */
uint8_t store_upload_slot(const struct store *st);
/* Make a slot whose bytes are complete and checked the active one: writes
 * its meta with the next generation. */
uint8_t store_commit(struct store *st, uint8_t slot, uint16_t len, uint32_t id);

/* Load the newest valid settings copy; defaults when none is valid.
 * Returns what was found (settings.h): SET_OK or SET_MIGRATED for the copy
 * loaded; with none loaded, SET_NONE when both copies are erased, else
 * why a record was not used (SET_BAD_CRC, SET_BAD_VERSION, SET_BAD_VALUES). */
uint8_t store_load_settings(struct store *st, struct settings *s);
/* Save into the other copy with the next sequence number. */
uint8_t store_save_settings(struct store *st, const struct settings *s);

#endif
