#include "out.h"
#include "errors.h"
#include "fw_port.h"
#include "hal.h"

void out_flush(struct out *o)
{
    if (o->n) {
        hal_serial_write(o->buf, o->n);
        o->n = 0;
    }
}

void out_char(struct out *o, char c)
{
    if (o->n >= OUT_BUF_SIZE)
        out_flush(o);
    o->buf[o->n++] = (uint8_t)c;
}

void out_rom(struct out *o, const char *rom)
{
    uint8_t c;
    while ((c = fw_rom_byte(rom)) != 0u) {
        out_char(o, (char)c);
        rom++;
    }
}

void out_ufixed(struct out *o, uint32_t m, uint8_t decimals)
{
    char d[10];
    uint8_t n = 0;
    do {
        d[n++] = (char)('0' + (m % 10u));
        m /= 10u;
    } while (m || n <= decimals);
    while (n) {
        if (n == decimals)
            out_char(o, '.');
        out_char(o, d[--n]);
    }
}

void out_u32(struct out *o, uint32_t v) { out_ufixed(o, v, 0); }

void out_hex(struct out *o, uint32_t v, uint8_t digits)
{
    while (digits) {
        uint8_t nib = (uint8_t)((v >> (4u * (digits - 1u))) & 0x0Fu);
        out_char(o, (char)(nib < 10u ? (uint8_t)('0' + nib) : (uint8_t)('A' - 10 + nib)));
        digits--;
    }
}

void out_nl(struct out *o)
{
    out_char(o, '\r');
    out_char(o, '\n');
    out_flush(o);
}

void out_error(struct out *o, uint8_t code)
{
    out_rom(o, FW_STR("error:"));
    out_u32(o, code);
#if FW_ERROR_TEXTS
    out_char(o, ' ');
    out_rom(o, fw_error_text(code));
#endif
    out_nl(o);
}

FW_NOINLINE void out_ok(struct out *o)
{
    out_rom(o, FW_STR("ok"));
    out_nl(o);
}
