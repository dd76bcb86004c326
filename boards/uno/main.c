/* boards/uno: the firmware core on an Arduino Uno / Nano (ATmega328P, 16 MHz).
 *
 *   servos   Timer1 fast PWM, mode 14 (TOP = ICR1 = 39999): 50 Hz frames,
 *            0.5 us per count (prescaler 8), OC1A = PB1 = pin 9 (left),
 *            OC1B = PB2 = pin 10 (right). New widths are latched into
 *            OCR1A/B by the overflow interrupt (at the frame start), so a
 *            frame never carries a cut or doubled pulse.
 *   serial   USART0 at 115200 8N1, U2X = 1, UBRR = 16: 117 647 baud, +2.1 %
 *            (U2X = 0 would give UBRR 8, -3.5 %, out of spec). Receive
 *            interrupt -> fw_rx_byte (the core's ring); transmit ring of
 *            UNO_TX_SIZE bytes drained by the UDRE interrupt.
 *   tick     Timer2 CTC every 500 us (prescaler 32, OCR2A = 249); a
 *            microsecond accumulator marks a tick due every 1e6/hz us; the
 *            main loop runs fw_tick. At 50 Hz the tick falls ~250 us after
 *            each frame start, so each frame carries the previous tick.
 *   storage  the 1 KB EEPROM (the core's layout, store.h: 1016 bytes used).
 *   watchdog 1 s (WDTO_1S), kicked by the core only (fw_poll, EEPROM
 *            writes). MCUSR (the reset cause) is read and cleared, and the
 *            watchdog a reset left running switched off, first thing in
 *            main (the C start-up code before it takes ~0.1 ms, well
 *            inside the 15 ms a watchdog reset leaves).
 *   line I/O start input D2 (PD2, internal pull-up: a button to GND, or a
 *            sensor's open-collector output), ready output D4 (PD4),
 *            fault output D5 (PD5), both active high.
 *
 * See docs/boards/uno.md. Build: tools/simavr/CMakeLists.txt (Debian
 * avr-gcc) or `pio run -e uno`. With -DUNO_PROBE the firmware also drives
 * PB0 (pin 8) high during each fw_tick and PB3 (pin 11) high at the start
 * of the PWM-update interrupt, for tools/bench/uno_bench.sh. */
#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <avr/wdt.h>
#include <stdint.h>

#include "fw.h"
#include "hal.h"
#include "store.h"

#ifndef F_CPU
#define F_CPU 16000000UL
#endif

#define UNO_TX_SIZE 128u /* a power of two; holds a whole status line (~115 bytes) */
#define PWM_TOP 39999u  /* 20 000 us in 0.5 us counts */
#define TICK_BASE_US 500u

static struct fw g_fw;

static volatile uint16_t pwm_next[2];      /* OCR values for the next frame; 0: the output off */
static volatile uint8_t tx_buf[UNO_TX_SIZE];
static volatile uint8_t tx_head, tx_tail;
static volatile uint8_t ticks_due;
static uint8_t service_ticks(void);
static volatile uint16_t tick_acc_us;
static volatile uint16_t tick_period_us; /* set by hal_tick_set_rate (fw_init), before the timers start */
static uint8_t in_ticks;                 /* service_ticks is running (it may be entered from hal_serial_write) */

/* MCUSR as the reset left it (read first thing in main). The moving
 * marker (hal.h, hal_reset_cause) is kept over a reset (.noinit: neither
 * zeroed nor loaded by the start-up code): MARKER_MOVING while fw_busy(),
 * else 0. A power-on leaves RAM random, so the marker is only read after
 * other resets, and is two bytes wide. (A .init3 function would read
 * MCUSR earlier still, but must be naked, which -fstack-usage refuses.) */
#define MARKER_MOVING 0xA55Au
static uint8_t reset_flags;
static volatile uint16_t moving_marker __attribute__((section(".noinit")));

uint8_t hal_reset_cause(void)
{
    uint8_t f = reset_flags, c;
    /* PORF first (BORF comes with it at power-on), EXTRF before WDRF: an
     * Optiboot 8 bootloader leaves EXTRF after its own watchdog exit;
     * older Optiboot clears MCUSR (then: unknown) */
    if (f & _BV(PORF))
        return FW_RESET_POWER_ON;
    if (f & _BV(BORF))
        c = FW_RESET_BROWN_OUT;
    else if (f & _BV(EXTRF))
        c = FW_RESET_EXTERNAL;
    else if (f & _BV(WDRF))
        c = FW_RESET_WATCHDOG;
    else
        c = FW_RESET_UNKNOWN;
    if (moving_marker == MARKER_MOVING)
        c |= FW_RESET_MOVING;
    return c;
}

/* ---- servo PWM ------------------------------------------------------------ */

ISR(TIMER1_OVF_vect)
{
#ifdef UNO_PROBE
    PORTB |= _BV(PB3);
#endif
    uint16_t a = pwm_next[0], b = pwm_next[1];
    uint8_t t = _BV(WGM11);
    OCR1A = a;
    OCR1B = b;
    /* an output switched on or off here, at the frame start: never a cut or runt pulse */
    if (a)
        t |= _BV(COM1A1);
    if (b)
        t |= _BV(COM1B1);
    TCCR1A = t;
#ifdef UNO_PROBE
    PORTB &= (uint8_t)~_BV(PB3);
#endif
}

void hal_pwm_write(uint8_t channel, uint16_t half_us)
{
    /* 0 = off: OCR = 0 gives a 1-count glitch in fast PWM, so the output
     * is disconnected instead (pwm_next 0; no pulse is that short). Both
     * take effect in the overflow interrupt at the next frame start
     * (connecting here, mid-frame, gave a 0.5 us runt pulse in simavr when
     * the outputs came on). */
    uint8_t sreg;
    if (channel > 1)
        return;
    if (half_us > PWM_TOP)
        half_us = PWM_TOP;
    sreg = SREG;
    cli();
    /* non-inverting fast PWM is high for OCR + 1 counts */
    pwm_next[channel] = half_us ? (uint16_t)(half_us - 1u) : 0u;
    SREG = sreg;
}

static void pwm_init(void)
{
    PORTB &= (uint8_t)~(_BV(PB1) | _BV(PB2));
    DDRB |= _BV(DDB1) | _BV(DDB2);
    TCCR1B = 0;
    TCCR1A = _BV(WGM11);            /* outputs connected by hal_pwm_write */
    ICR1 = PWM_TOP;                 /* before TCCR1B (simavr) */
    OCR1A = 0;
    OCR1B = 0;
    TCNT1 = 0;
    TIMSK1 = _BV(TOIE1);
}

/* ---- serial --------------------------------------------------------------- */

ISR(USART_RX_vect)
{
    uint8_t status = UCSR0A;
    uint8_t b = UDR0;
    if (status & (_BV(FE0) | _BV(DOR0))) {
        /* framing error / overrun: the byte is still passed on; the core's
         * frame CRC or line parser deals with garbage */
    }
    fw_rx_byte(&g_fw, b);
}

ISR(USART_UDRE_vect)
{
    uint8_t t = tx_tail;
    if (t == tx_head) {
        UCSR0B &= (uint8_t)~_BV(UDRIE0);
        return;
    }
    UDR0 = tx_buf[t];
    tx_tail = (uint8_t)((t + 1u) & (UNO_TX_SIZE - 1u));
}

void hal_serial_write(const uint8_t *data, uint8_t len)
{
    while (len--) {
        uint8_t h = tx_head;
        uint8_t next = (uint8_t)((h + 1u) & (UNO_TX_SIZE - 1u));
        while (next == tx_tail) {
            /* full: wait for the UDRE interrupt (interrupts are on in the
             * main loop, where all output is produced), running the ticks
             * that come due meanwhile, so that a long reply (`help`, `set`)
             * never holds a servo frame. No watchdog kick here: a
             * transmitter that never drains resets the board. */
            service_ticks();
        }
        tx_buf[h] = *data++;
        tx_head = next;
        UCSR0B |= _BV(UDRIE0);
    }
}

static void uart_init(void)
{
    UBRR0 = 16;                     /* 16e6 / (8 * 17) = 117 647 baud, +2.1 % */
    UCSR0A = _BV(U2X0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00); /* 8N1 */
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

/* ---- storage -------------------------------------------------------------- */

uint16_t hal_storage_size(void) { return (uint16_t)(E2END + 1); }

uint8_t hal_storage_read(uint16_t addr)
{
    return addr <= E2END ? eeprom_read_byte((const uint8_t *)addr) : 0xFFu;
}

void hal_storage_write(uint16_t addr, uint8_t value)
{
    if (addr > E2END)
        return;
    eeprom_write_byte((uint8_t *)addr, value); /* waits for the previous write (3.4 ms); the core kicks the watchdog */
    eeprom_busy_wait();
}

/* ---- tick ----------------------------------------------------------------- */

ISR(TIMER2_COMPA_vect)
{
    uint16_t acc = (uint16_t)(tick_acc_us + TICK_BASE_US);
    if (acc >= tick_period_us) {
        acc = (uint16_t)(acc - tick_period_us);
        if (ticks_due < 255u)
            ticks_due++;
    }
    tick_acc_us = acc;
}

void hal_tick_set_rate(uint16_t hz)
{
    uint8_t sreg;
    if (hz < 50u)
        hz = 50u;
    sreg = SREG;
    cli();
    tick_period_us = (uint16_t)(UINT32_C(1000000) / hz);
    if (tick_acc_us >= tick_period_us)
        tick_acc_us = 0;
    SREG = sreg;
}

static void timers_start(void)
{
    TCCR2A = _BV(WGM21);            /* CTC, TOP = OCR2A */
    OCR2A = 249;                    /* 250 counts of 2 us = 500 us */
    TIMSK2 = _BV(OCIE2A);
    /* start both timers together: the first tick comes 250 us after the
     * first frame starts (TCNT2 = 124 -> compare after 125 counts) and stays
     * locked to the frames (one clock) */
    GTCCR = _BV(TSM) | _BV(PSRASY) | _BV(PSRSYNC);
    OCR1A = pwm_next[0];            /* the first frame too (the outputs are off at power-up) */
    OCR1B = pwm_next[1];
    TCNT1 = 0;
    TCNT2 = 124;
    tick_acc_us = (uint16_t)(tick_period_us - TICK_BASE_US);
    TCCR1B = _BV(WGM13) | _BV(WGM12) | _BV(CS11); /* mode 14, clk/8 */
    TCCR2B = _BV(CS21) | _BV(CS20);               /* clk/32 */
    GTCCR = 0;
}

/* ---- watchdog ------------------------------------------------------------- */

void hal_watchdog_kick(void) { wdt_reset(); }

/* ---- line I/O -------------------------------------------------------------- */

static void line_init(void)
{
    DDRD &= (uint8_t)~_BV(DDD2);
    PORTD |= _BV(PD2);                /* pull-up: idle high, a button to GND pulls it low */
    PORTD &= (uint8_t)~(_BV(PD4) | _BV(PD5));
    DDRD |= _BV(DDD4) | _BV(DDD5);
}

uint8_t hal_line_start(void) { return (PIND & _BV(PIND2)) ? 1u : 0u; }

void hal_line_outputs(uint8_t ready, uint8_t fault)
{
    uint8_t v = PORTD & (uint8_t)~(_BV(PD4) | _BV(PD5));
    if (ready)
        v |= _BV(PD4);
    if (fault)
        v |= _BV(PD5);
    PORTD = v;
}

/* ---- the ticks ------------------------------------------------------------- */

/* Run the ticks that are due (from the main loop, and from hal_serial_write
 * while it waits: not nested). More than one due at once: the core hears
 * of it first (fw_tick_late). 1 when a tick ran. */
static uint8_t service_ticks(void)
{
    uint8_t due;
    if (in_ticks)
        return 0;
    cli();
    due = ticks_due;
    ticks_due = 0;
    sei();
    if (!due)
        return 0;
    in_ticks = 1;
    if (due > 1u)
        fw_tick_late(&g_fw, due);
    while (due--) {
#ifdef UNO_PROBE
        PORTB |= _BV(PB0);
#endif
        fw_tick(&g_fw);
#ifdef UNO_PROBE
        PORTB &= (uint8_t)~_BV(PB0);
#endif
    }
    moving_marker = fw_busy(&g_fw) ? MARKER_MOVING : 0u;
    in_ticks = 0;
    return 1;
}

/* ---- main ----------------------------------------------------------------- */

int main(void)
{
    /* a watchdog reset leaves the watchdog running at its shortest timeout
     * (15 ms), and WDE cannot be cleared while WDRF is set: MCUSR first */
    reset_flags = MCUSR;
    MCUSR = 0;
    wdt_disable();
#ifdef UNO_PROBE
    DDRB |= _BV(DDB0) | _BV(DDB3);
#endif
    wdt_enable(WDTO_1S);
    pwm_init();
    uart_init();
    line_init();
    fw_init(&g_fw);                  /* sets the tick rate; the outputs off until home or run */
    moving_marker = 0;
    timers_start();
    sei();
    for (;;) {
        fw_poll(&g_fw);
        moving_marker = fw_busy(&g_fw) ? MARKER_MOVING : 0u;
        if (service_ticks())
            continue; /* fw_poll next: the replies and the next move's set-up right after the tick */
        /* nothing to do: sleep until the next interrupt (the RX interrupt
         * or the 500 us timer wakes the core) */
        SMCR = 0; /* idle mode (set_sleep_mode trips -Wconversion in avr-libc 2.0) */
        cli();
        if (!ticks_due && g_fw.rx.head == g_fw.rx.tail) {
            sleep_enable();
            sei();
            sleep_cpu();
            sleep_disable();
        } else {
            sei();
        }
        __asm__ __volatile__("nop"); /* simavr takes an interrupt two instructions after sei */
    }
}
