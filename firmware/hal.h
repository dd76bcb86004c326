/* The hardware abstraction layer: everything the core needs from a board.
 * Each board in boards/<name>/ implements these functions; the core touches
 * no register. Calls from the board into the core are in fw.h
 * (fw_rx_byte from the receive interrupt, fw_tick at the tick rate, fw_poll
 * from the main loop). */
#ifndef FW_HAL_H
#define FW_HAL_H

#include <stdint.h>
#include "fw_config.h"

/* Servo channels. */
#define HAL_PWM_LEFT 0u
#define HAL_PWM_RIGHT 1u

/* Set the pulse width of a servo channel, in 0.5 us units (3000 = 1500 us),
 * from the next servo frame on. 0 switches the output off (no pulses). */
void hal_pwm_write(uint8_t channel, uint16_t half_us);

/* Queue bytes for the serial port. May block until there is room; never
 * drops bytes. */
void hal_serial_write(const uint8_t *data, uint8_t len);

/* Non-volatile storage (EEPROM): at least FW_STORAGE_NEEDED bytes
 * (store.h). hal_storage_write writes one byte and returns when it is
 * stored (an EEPROM byte takes ~3.4 ms on an ATmega328P). The core only
 * writes bytes that change (store.c), to spare EEPROM wear. */
uint16_t hal_storage_size(void);
uint8_t hal_storage_read(uint16_t addr);
void hal_storage_write(uint16_t addr, uint8_t value);

/* Run fw_tick() at `hz` ticks per second from now on (50 ... 500, a divisor
 * of 1 000 000). The board calls fw_tick from its main loop when a tick is
 * due, not from the interrupt. */
void hal_tick_set_rate(uint16_t hz);

/* Watchdog: the board starts it before fw_init; the core kicks it from
 * fw_poll and during long storage writes, nowhere else (not while waiting
 * for the serial port: a transmitter that never drains resets the board).
 * A core stuck for longer than the board's timeout (about 1 s) resets the
 * board. */
void hal_watchdog_kick(void);

/* Why the board (re)started, for fw_init: one of FW_RESET_* below, with
 * FW_RESET_MOVING set when the board's marker says a motion was under way
 * at the reset. The marker is the board's: a byte in RAM that survives a
 * reset (on the AVR a .noinit variable; not trusted after a power-on),
 * which the board sets to fw_busy() after each fw_poll and fw_tick. The
 * AVR reads MCUSR first thing after the reset (.init3), before clearing it. */
#define FW_RESET_UNKNOWN 0u
#define FW_RESET_POWER_ON 1u
#define FW_RESET_EXTERNAL 2u  /* the reset pin: a button, or the USB bridge's DTR when a terminal opens the port */
#define FW_RESET_WATCHDOG 3u
#define FW_RESET_BROWN_OUT 4u
#define FW_RESET_CTRL_X 5u    /* not a board reset: the console's Ctrl-X (the banner says so) */
#define FW_RESET_MOVING 0x80u /* flag */
uint8_t hal_reset_cause(void);

#if FW_LINE_IO
/* Line integration (docs/firmware.md, "Line I/O"): the start input's
 * level (1 high, 0 low) as the pin reads it (the core debounces it), and
 * the two outputs, 1 = active: ready (idle, a plan stored, no alarm:
 * the feeder takes a part) and fault (an alarm is in effect). */
uint8_t hal_line_start(void);
void hal_line_outputs(uint8_t ready, uint8_t fault);
#endif

#endif
