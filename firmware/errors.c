#include "errors.h"
#include "fw_port.h"

#define FW_ERR_STR(name, code, text) static const char s_##name[] FW_ROM = text;
FW_ERROR_LIST(FW_ERR_STR)
#undef FW_ERR_STR
static const char s_unknown[] FW_ROM = "unknown error";

const char *fw_error_text(uint8_t code)
{
    switch (code) {
#define FW_ERR_CASE(name, c, text) case c: return s_##name;
        FW_ERROR_LIST(FW_ERR_CASE)
#undef FW_ERR_CASE
    default:
        return s_unknown;
    }
}
