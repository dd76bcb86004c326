/* Every size and feature switch of the firmware core, in one place (as
 * Grbl's config.h). Each can be set on the compiler's command line
 * (-DNAME=value); the defaults below are the same on every board unless a
 * line says otherwise ("Uno" is any avr-gcc build, __AVR__). A board's own
 * sizes (the Uno's transmit ring) are in its boards/<name>/main.c. Every
 * other header of the core includes this one first, so that no file reads
 * an option (`#if FW_ERROR_TEXTS`) before it is defined. */
#ifndef FW_CONFIG_H
#define FW_CONFIG_H

/* ---- sizes ---------------------------------------------------------------- */

#ifndef FW_RX_SIZE
#define FW_RX_SIZE 64u /* receive ring (fw_rx_byte), bytes; a power of two, at most 256 (8-bit indices) */
#endif
#ifndef FW_LINE_MAX
#define FW_LINE_MAX 64u /* longest console line with its terminator: 63 characters (docs/console.md) */
#endif
#ifndef FW_LINE_WORDS
#define FW_LINE_WORDS 6u /* most words in a console line; a line with more is answered error:2 */
#endif
#ifndef OUT_BUF_SIZE
#define OUT_BUF_SIZE 32u /* console output buffered in front of hal_serial_write, bytes */
#endif
#ifndef UP_TIMEOUT_MS
#define UP_TIMEOUT_MS 3000u /* upload mode ends after this long without a valid frame (docs/protocol.md) */
#endif
#ifndef UP_DATA_MAX
#define UP_DATA_MAX 48u /* plan bytes per DATA frame a host sends (plancc flash, the tests); the device takes any that fit a frame */
#endif

/* ---- features ------------------------------------------------------------- */

#ifndef FW_ERROR_TEXTS
#ifdef __AVR__
#define FW_ERROR_TEXTS 0 /* Uno: errors as `error:<code>` alone; plancc and docs/console.md give the text */
#else
#define FW_ERROR_TEXTS 1 /* host: errors as `error:<code> <text>` (errors.h) */
#endif
#endif
#ifndef FW_HELP_TEXT
#ifdef __AVR__
#define FW_HELP_TEXT 0 /* Uno: `help` prints the command words on one line */
#else
#define FW_HELP_TEXT 1 /* host: `help` prints the usage text (console.c) */
#endif
#endif
#ifndef FW_CONSOLE_EXTRAS
#ifdef __AVR__
#define FW_CONSOLE_EXTRAS 0 /* Uno: no `limits`, and `plan info` stops after id, slot, generation and size */
#else
#define FW_CONSOLE_EXTRAS 1 /* host: `limits`, and `plan info` with the header, duration and fit */
#endif
#endif

/* ---- what the sizes must fit -------------------------------------------- */

#if FW_RX_SIZE < 2u || FW_RX_SIZE > 256u || (FW_RX_SIZE & (FW_RX_SIZE - 1u)) != 0u
#error "FW_RX_SIZE: a power of two, 2 ... 256"
#endif
#if FW_LINE_MAX < 2u || FW_LINE_MAX > 255u
#error "FW_LINE_MAX: 2 ... 255 (an 8-bit length)"
#endif
#if FW_LINE_WORDS < 1u || FW_LINE_WORDS > 254u
#error "FW_LINE_WORDS: 1 ... 254"
#endif
#if OUT_BUF_SIZE < 1u || OUT_BUF_SIZE > 255u
#error "OUT_BUF_SIZE: 1 ... 255 (hal_serial_write takes 8-bit lengths)"
#endif

#endif
