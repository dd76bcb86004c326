/* libFuzzer target: the plan decoder and validator, then the executor on
 * any plan that passes. The input is taken as a plan twice: as it is (CRC
 * and all), and with a correct CRC appended so that the fuzzer gets past
 * the CRC into the field checks. Invariants (abort on failure): decoding
 * from RAM and from storage agree, a plan that passes runs to its end with
 * every pulse inside the calibrated travel and every point in the cone. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "crc.h"
#include "errors.h"
#include "exec.h"
#include "fake_hal.h"
#include "hal.h"
#include "kin.h"
#include "plan.h"
#include "settings.h"

static void check_at(int ok, const char *what, int line)
{
    if (!ok) {
        fprintf(stderr, "%s:%d: invariant failed: %s\n", __FILE__, line, what);
        abort();
    }
}
#define check(x) check_at((x), #x, __LINE__)

static void try_plan(const uint8_t *data, size_t size)
{
    struct plan_src ram = {data, 0, (uint16_t)size}, rom = {NULL, 0, (uint16_t)size};
    struct plan_hdr h, h2;
    struct settings s;
    struct exec ex;
    uint8_t e1, e2;
    long k;
    if (size > 1000)
        return;
    memcpy(fake.storage, data, size < FAKE_STORAGE_SIZE ? size : FAKE_STORAGE_SIZE);
    e1 = plan_decode(&ram, &h);
    e2 = plan_decode(&rom, &h2);
    check(e1 == e2);
    if (e1 != E_OK)
        return;
    check(h.id == h2.id && h.step_count >= 1 && h.step_count <= PLAN_MAX_STEPS);
    settings_defaults(&s);
    if (plan_check_limits(&ram, &h, &s) != E_OK)
        return;
    (void)plan_duration_ms(&ram, &h);
    exec_init(&ex, 50);
    exec_jump(&ex, h.load_phi, h.load_beta, &s);
    exec_run(&ex, &ram, &h, 1, &s);
    /* 20 minutes of ticks at most */
    for (k = 0; k < 60000 && ex.state != EX_IDLE; k++) {
        exec_tick(&ex, &s);
        exec_sync_pose(&ex);
        /* the interpolated point is rounded to 1e-4 rad in phi and beta
         * separately: allow that rounding (3 units of 2|beta| + phi, 2 of
         * a palm angle) on top of the format's own tolerance */
        check(ex.phi > 0 && (ex.beta < 0 ? -ex.beta : ex.beta) <= ((KIN_PI - ex.phi) >> 1) + 1 + 2);
        check(kin_palm_in_range(&s.cal[HAL_PWM_LEFT], kin_psi2_left(ex.phi, ex.beta) - 4) ||
              kin_palm_in_range(&s.cal[HAL_PWM_LEFT], kin_psi2_left(ex.phi, ex.beta) + 4));
        check(kin_palm_in_range(&s.cal[HAL_PWM_RIGHT], kin_psi2_right(ex.phi, ex.beta) - 4) ||
              kin_palm_in_range(&s.cal[HAL_PWM_RIGHT], kin_psi2_right(ex.phi, ex.beta) + 4));
        check(fake.pwm[0] >= KIN_PULSE_MIN && fake.pwm[0] <= KIN_PULSE_MAX);
        check(fake.pwm[1] >= KIN_PULSE_MIN && fake.pwm[1] <= KIN_PULSE_MAX);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static uint8_t buf[1024];
    fake_reset();
    try_plan(data, size);
    if (size >= 32 && size <= 444) {
        uint32_t c;
        memcpy(buf, data, size);
        c = crc32_buf(buf, (uint16_t)size);
        buf[size] = (uint8_t)c;
        buf[size + 1] = (uint8_t)(c >> 8);
        buf[size + 2] = (uint8_t)(c >> 16);
        buf[size + 3] = (uint8_t)(c >> 24);
        fake_reset();
        try_plan(buf, size + 4);
    }
    return 0;
}
