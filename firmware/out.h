/* Text output of the console: a small buffer in front of hal_serial_write
 * and number formatting without printf (no floating point, small code). */
#ifndef FW_OUT_H
#define FW_OUT_H

#include <stdint.h>
#include "fw_config.h"

struct out {
    uint8_t buf[OUT_BUF_SIZE];
    uint8_t n;
};

void out_flush(struct out *o);
void out_char(struct out *o, char c);
void out_rom(struct out *o, const char *rom); /* a FW_ROM / FW_STR string */
void out_u32(struct out *o, uint32_t v);
/* m in decimal, with a point before the last `decimals` digits (at least one
 * digit before the point). */
void out_ufixed(struct out *o, uint32_t m, uint8_t decimals);
void out_hex(struct out *o, uint32_t v, uint8_t digits);
void out_nl(struct out *o); /* "\r\n" and flush */
/* "error:<code> <text>\r\n" ("error:<code>\r\n" without FW_ERROR_TEXTS) */
void out_error(struct out *o, uint8_t code);
void out_ok(struct out *o);

#endif
