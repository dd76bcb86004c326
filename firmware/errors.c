#include "errors.h"
#include "fw_port.h"

#if FW_ERROR_TEXTS

/* The texts back to back in list order, each with its terminator, and the
 * codes in the same order: a walk instead of a switch, whose jump table
 * avr-gcc would put in RAM. */
#define FW_ERR_TEXT(name, code, text) text "\0"
static const char texts[] FW_ROM = FW_ERROR_LIST(FW_ERR_TEXT) "unknown error";
#undef FW_ERR_TEXT
#define FW_ERR_CODE(name, code, text) code,
static const uint8_t codes[] FW_ROM = {FW_ERROR_LIST(FW_ERR_CODE)};
#undef FW_ERR_CODE

#define FW_ALARM_TEXT(name, code, text) text "\0"
static const char alarm_texts[] FW_ROM = FW_ALARM_LIST(FW_ALARM_TEXT) "unknown alarm";
#undef FW_ALARM_TEXT
#define FW_ALARM_CODE(name, code, text) code,
static const uint8_t alarm_codes[] FW_ROM = {FW_ALARM_LIST(FW_ALARM_CODE)};
#undef FW_ALARM_CODE

/* the text of `code` in a packed list whose codes are in `codes` (n of them) */
static const char *walk(const char *t, const uint8_t *list, uint8_t n, uint8_t code)
{
    uint8_t i;
    for (i = 0; i < n && fw_rom_byte(&list[i]) != code; i++)
        while (fw_rom_byte(t++) != 0u)
            ;
    return t;
}

const char *fw_error_text(uint8_t code) { return walk(texts, codes, (uint8_t)sizeof codes, code); }

const char *fw_alarm_text(uint8_t code) { return walk(alarm_texts, alarm_codes, (uint8_t)sizeof alarm_codes, code); }
#endif
