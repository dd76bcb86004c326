/* Portability helpers of the firmware core (C99, no heap, no floating point
 * in the tick path). The core must build with avr-gcc, where int is 16 bits
 * and string literals would land in the 2 KB of RAM: every constant string
 * goes through FW_ROM / FW_STR and is read back with fw_rom_byte(). */
#ifndef FW_PORT_H
#define FW_PORT_H

#include <stdint.h>
#include <stddef.h>
#include "fw_config.h"

#ifdef __AVR__
#include <avr/pgmspace.h>
#define FW_ROM PROGMEM
#define FW_STR(s) PSTR(s)
#define fw_rom_byte(p) ((uint8_t)pgm_read_byte(p))
#define fw_rom_u32(p) ((uint32_t)pgm_read_dword(p))
#else
#define FW_ROM
#define FW_STR(s) (s)
#define fw_rom_byte(p) (*(const uint8_t *)(p))
#define fw_rom_u32(p) (*(const uint32_t *)(p))
#endif

/* Little-endian field access (the plan and the settings record are
 * little-endian byte by byte, independent of the CPU). */
static inline uint16_t fw_get_u16(const uint8_t *p)
{
    return (uint16_t)((uint16_t)p[0] | ((uint16_t)p[1] << 8));
}
static inline int16_t fw_get_i16(const uint8_t *p) { return (int16_t)fw_get_u16(p); }
static inline uint32_t fw_get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static inline void fw_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
}
static inline void fw_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
    p[3] = (uint8_t)(v >> 24);
}

/* Not inlined: where inlining makes the AVR image larger (chosen function
 * by function, outside the tick path). */
#if defined(__GNUC__)
#define FW_NOINLINE __attribute__((noinline))
#else
#define FW_NOINLINE
#endif

/* A pointer the compiler may not take for a constant address: on the AVR
 * the fields are then read relative to it (2 bytes an access within 63
 * bytes of it) instead of at an absolute address (4 bytes). */
#if defined(__GNUC__)
#define FW_OPAQUE(p) __asm__("" : "+r"(p))
#else
#define FW_OPAQUE(p) ((void)0)
#endif

static inline int32_t fw_abs32(int32_t x) { return x < 0 ? -x : x; }

/* Round-to-nearest signed division, half away from zero; d > 0 (kin.c:
 * one copy, not inlined, is smaller on the AVR). */
int32_t fw_div_round(int32_t n, int32_t d);

#endif
