/* A fake board for the firmware unit tests and fuzzers: storage in RAM
 * with a power cut that can stop writes at any byte, captured serial
 * output, the last pulses written. Shared by every test suite (PlatformIO
 * compiles the C files at the root of test_dir into each suite). */
#ifndef FAKE_HAL_H
#define FAKE_HAL_H

#include <stdint.h>
#include <stddef.h>

#define FAKE_STORAGE_SIZE 1024u
#define FAKE_OUT_SIZE 65536u

enum fake_cut_mode {
    FAKE_CUT_NONE = 0,    /* the write at the cut does not happen */
    FAKE_CUT_ERASED = 1,  /* ... leaves 0xFF (an interrupted erase-write) */
    FAKE_CUT_FLIPPED = 2  /* ... leaves the old value with its bits inverted */
};

struct fake_hal {
    uint8_t storage[FAKE_STORAGE_SIZE];
    long writes;            /* byte writes done */
    long cut_after;         /* writes allowed before the power fails; -1: never */
    int cut_mode;
    int power_lost;         /* set once the cut happened: later writes are lost too */
    char out[FAKE_OUT_SIZE + 1];
    size_t out_len;
    uint16_t pwm[2];
    uint16_t tick_hz;
    long kicks;
    uint8_t reset_cause;    /* what hal_reset_cause returns (FW_RESET_*; fake_reset/fake_power_cycle: power-on) */
    uint8_t line_start;     /* the start input's level */
    uint8_t line_ready, line_fault; /* the outputs as last written */
    long line_writes;
};

extern struct fake_hal fake;

/* Storage erased (0xFF), no cut, output empty. */
void fake_reset(void);
/* Only the volatile side (output, pwm, the reset cause back to power-on):
 * a "power cycle" keeps storage. */
void fake_power_cycle(void);
void fake_cut_after(long writes, int mode);
/* Take the output captured so far (NUL-terminated) and clear it. */
const char *fake_take_output(void);
extern size_t fake_taken_len; /* length of what fake_take_output returned (it may hold NUL bytes) */
void fake_clear_output(void);

#endif
