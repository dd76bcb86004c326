/* libFuzzer target: the console line parser and everything a line can
 * reach (jog, pulse, cal, set, run, upload mode, real-time characters,
 * unlock, version, the late-tick report), fed byte by byte with ticks in
 * between. The device starts homed (the outputs on), or, for one input
 * size in six, after a reset that raises an alarm (the reset cause comes
 * from the size, so that no input byte changes its meaning). Invariants:
 * the device never crashes or reads out of bounds (ASan/UBSan), the
 * outputs stay inside 500..2500 us (or off), and the console still
 * answers an empty line with ok. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "fake_hal.h"
#include "fw.h"
#include "hal.h"
#include "kin.h"

static struct fw fw;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    size_t i;
    int k;
    if (size > 4096)
        return 0;
    fake_reset();
    fake.reset_cause = (uint8_t)(size % 6u == 5u ? FW_RESET_WATCHDOG | FW_RESET_MOVING : FW_RESET_POWER_ON);
    fw_init(&fw);
    for (i = 0; i < 5u; i++)
        fw_rx_byte(&fw, (uint8_t)"home\n"[i]);
    for (k = 0; k < 100 && (k == 0 || fw_busy(&fw)); k++) {
        fw_poll(&fw);
        fw_tick(&fw);
    }
    fake_clear_output();
    for (i = 0; i < size; i++) {
        fw_rx_byte(&fw, data[i]);
        if ((i & 3u) == 0u)
            fw_poll(&fw);
        if ((i & 15u) == 0u) {
            if ((i & 255u) == 0u)
                fw_tick_late(&fw, 3); /* the board found three ticks due */
            fw_tick(&fw);
        }
        if (fake.out_len > FAKE_OUT_SIZE / 2)
            fake_clear_output();
    }
    fw_poll(&fw);
    for (k = 0; k < 3000 && fw_busy(&fw); k++) {
        fw_tick(&fw);
        fw_poll(&fw);
        if (fake.out_len > FAKE_OUT_SIZE / 2)
            fake_clear_output();
    }
    if (fake.pwm[0] && (fake.pwm[0] < KIN_PULSE_MIN || fake.pwm[0] > KIN_PULSE_MAX))
        abort();
    if (fake.pwm[1] && (fake.pwm[1] < KIN_PULSE_MIN || fake.pwm[1] > KIN_PULSE_MAX))
        abort();
    /* leave upload mode (its 3 s timeout, at up to 500 ticks per second)
     * and check the console answers */
    for (k = 0; k < 500 * 4 && fw.rx.binary; k++) {
        fw_tick(&fw);
        fw_poll(&fw);
    }
    fw_rx_byte(&fw, 0x18);
    fw_poll(&fw);
    fake_clear_output();
    fw_rx_byte(&fw, '\n');
    fw_poll(&fw);
    if (strcmp(fake.out, "ok\r\n") != 0)
        abort();
    return 0;
}
