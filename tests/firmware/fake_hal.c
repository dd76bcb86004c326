#include "fake_hal.h"
#include <string.h>
#include "hal.h"

struct fake_hal fake;

void fake_reset(void)
{
    memset(&fake, 0, sizeof fake);
    memset(fake.storage, 0xFF, sizeof fake.storage);
    fake.cut_after = -1;
    fake.reset_cause = FW_RESET_POWER_ON;
}

void fake_power_cycle(void)
{
    fake.out_len = 0;
    fake.out[0] = '\0';
    fake.pwm[0] = fake.pwm[1] = 0;
    fake.cut_after = -1;
    fake.power_lost = 0;
    fake.reset_cause = FW_RESET_POWER_ON;
    fake.line_ready = fake.line_fault = 0;
}

void fake_cut_after(long writes, int mode)
{
    fake.cut_after = fake.writes + writes;
    fake.cut_mode = mode;
    fake.power_lost = 0;
}

static char taken[FAKE_OUT_SIZE + 1];
size_t fake_taken_len;

const char *fake_take_output(void)
{
    memcpy(taken, fake.out, fake.out_len + 1);
    fake_taken_len = fake.out_len;
    fake_clear_output();
    return taken;
}

void fake_clear_output(void)
{
    fake.out_len = 0;
    fake.out[0] = '\0';
}

void hal_pwm_write(uint8_t channel, uint16_t half_us)
{
    if (channel < 2u)
        fake.pwm[channel] = half_us;
}

void hal_serial_write(const uint8_t *data, uint8_t len)
{
    uint8_t i;
    for (i = 0; i < len; i++) {
        if (fake.out_len < FAKE_OUT_SIZE)
            fake.out[fake.out_len++] = (char)data[i];
    }
    fake.out[fake.out_len] = '\0';
}

uint16_t hal_storage_size(void) { return FAKE_STORAGE_SIZE; }

uint8_t hal_storage_read(uint16_t addr) { return addr < FAKE_STORAGE_SIZE ? fake.storage[addr] : 0xFFu; }

void hal_storage_write(uint16_t addr, uint8_t value)
{
    if (addr >= FAKE_STORAGE_SIZE)
        return;
    if (fake.power_lost)
        return;
    if (fake.cut_after >= 0 && fake.writes >= fake.cut_after) {
        fake.power_lost = 1;
        if (fake.cut_mode == FAKE_CUT_ERASED)
            fake.storage[addr] = 0xFF;
        else if (fake.cut_mode == FAKE_CUT_FLIPPED)
            fake.storage[addr] = (uint8_t)~fake.storage[addr];
        return;
    }
    fake.storage[addr] = value;
    fake.writes++;
}

void hal_tick_set_rate(uint16_t hz) { fake.tick_hz = hz; }

void hal_watchdog_kick(void) { fake.kicks++; }

uint8_t hal_reset_cause(void) { return fake.reset_cause; }

uint8_t hal_line_start(void) { return fake.line_start; }

void hal_line_outputs(uint8_t ready, uint8_t fault)
{
    fake.line_ready = ready;
    fake.line_fault = fault;
    fake.line_writes++;
}
