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

const char *fw_error_text(uint8_t code)
{
    const char *t = texts;
    uint8_t i;
    for (i = 0; i < sizeof codes && fw_rom_byte(&codes[i]) != code; i++)
        while (fw_rom_byte(t++) != 0u)
            ;
    return t;
}
#endif
