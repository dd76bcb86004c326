#!/usr/bin/env bash
# Firmware figures for docs/firmware.md ("Measured figures"); a benchmark,
# not a test. Prints:
#   1. instructions per executor tick on the host build (valgrind callgrind,
#      x86-64, -O2), running the house vector plan at 50 Hz;
#   2. CPU cycles per executor tick on the ATmega328P at 16 MHz, in simavr
#      (a bench firmware and a libsimavr harness, both written below), the
#      same plan;
#   3. code and data size of the core: x86-64 (-O2) and ATmega328P (avr-gcc
#      -Os, linked with an empty HAL so libgcc's routines count), with the
#      static RAM of `struct fw` and the largest stack frames.
# Needs valgrind, gcc-avr and simavr (installed with apt-get when run as root).
set -euo pipefail
cd "$(dirname "$0")/../.."
missing=()
command -v valgrind >/dev/null || missing+=(valgrind)
command -v avr-gcc >/dev/null || missing+=(gcc-avr avr-libc binutils-avr)
command -v cmake >/dev/null || missing+=(cmake)
pkg-config --exists simavr 2>/dev/null || missing+=(simavr libsimavr-dev libelf-dev pkg-config)
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    DEBIAN_FRONTEND=noninteractive apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    echo "firmware_bench: missing ${missing[*]}" >&2; exit 1
  fi
fi
PY=${PYTHON:-.venv/bin/python}
[ -x "$PY" ] || PY=python3
out=build/bench
mkdir -p "$out"
cmake -S . -B "$out" -DCMAKE_BUILD_TYPE=Release -DPALM_SANITIZE=OFF >/dev/null
cmake --build "$out" --target palmorient-host palm_core -j "$(nproc)" >/dev/null

plan=${PLAN:-tests/vectors/house-homing-a-left.bin}
# an EEPROM image with the plan in slot 0 (store.h layout)
"$PY" tools/bench/eeprom_image.py "$plan" "$out/eeprom.bin"

echo "== executor tick on the host build (callgrind, $plan, 50 Hz)"
printf 'run\n' | valgrind --tool=callgrind --callgrind-out-file="$out/callgrind.out" \
  "$out/palmorient-host" --stdio --fast --storage "$out/eeprom.bin" >/dev/null 2>"$out/valgrind.log"
callgrind_annotate --inclusive=yes "$out/callgrind.out" 2>/dev/null > "$out/callgrind.txt"
"$PY" - "$out/callgrind.out" <<'PYEOF'
import re, sys
# inclusive cost and call count of exec_tick from the callgrind profile
text = open(sys.argv[1]).read()
fn_names = dict(re.findall(r"^fn=\((\d+)\) (\S+)", text, re.M))
fn_names.update(dict(re.findall(r"^cfn=\((\d+)\) (\S+)", text, re.M)))
calls = incl = 0
lines = text.splitlines()
for i, ln in enumerate(lines):
    m = re.match(r"cfn=\((\d+)\)", ln)
    if m and fn_names.get(m.group(1)) in ("exec_tick", "fw_tick"):
        name = fn_names[m.group(1)]
        c = re.match(r"calls=(\d+)", lines[i + 1])
        cost = lines[i + 2].split()
        if name == "fw_tick" and c:
            calls += int(c.group(1)); incl += int(cost[1])
if calls:
    print(f"fw_tick: {calls} ticks, {incl} instructions inclusive, {incl / calls:.0f} instructions per tick")
PYEOF

echo "== executor tick on the ATmega328P (simavr, $plan)"
"$PY" - "$plan" "$out/bench_plan.h" <<'PYEOF'
import sys
d = open(sys.argv[1], "rb").read()
with open(sys.argv[2], "w") as f:
    f.write("#define BENCH_PLAN_LEN %d\nstatic const uint8_t bench_plan[] PROGMEM = {%s};\n"
            % (len(d), ",".join(str(b) for b in d)))
PYEOF
cat > "$out/avr_tick_bench.c" <<'CEOF'
/* ATmega328P firmware for the benchmark: the core with a
 * minimal HAL (real EEPROM, no UART, no PWM hardware), a plan copied into
 * EEPROM slot 0 from flash, then `run` (from the outputs off: the loading
 * pose at once, the 1 s settle) and fw_tick back to back. PB0 is high
 * during each fw_tick, PB1 goes high when the run is over; the simavr
 * harness (avr_cycles.c, below) times PB0 in CPU cycles. */
#include <avr/eeprom.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include "crc.h"
#include "fw.h"
#include "hal.h"
#include "store.h"

#include "bench_plan.h" /* const uint8_t bench_plan[] PROGMEM; #define BENCH_PLAN_LEN */

static struct fw fw;

void hal_pwm_write(uint8_t c, uint16_t v) { (void)c; OCR1A = v; }
void hal_serial_write(const uint8_t *d, uint8_t n) { (void)d; (void)n; }
uint16_t hal_storage_size(void) { return 1024; }
uint8_t hal_storage_read(uint16_t a) { return eeprom_read_byte((const uint8_t *)a); }
void hal_storage_write(uint16_t a, uint8_t v) { eeprom_write_byte((uint8_t *)a, v); }
void hal_tick_set_rate(uint16_t hz) { (void)hz; }
void hal_watchdog_kick(void) {}
uint8_t hal_reset_cause(void) { return FW_RESET_POWER_ON; }
uint8_t hal_line_start(void) { return 0; }
void hal_line_outputs(uint8_t r, uint8_t f) { (void)r; (void)f; }

int main(void)
{
    uint8_t buf[BENCH_PLAN_LEN], meta[12];
    uint16_t i;
    uint32_t id;
    char line[] = "run";
    DDRB = 0x07;
    for (i = 0; i < BENCH_PLAN_LEN; i++)
        buf[i] = pgm_read_byte(&bench_plan[i]);
    store_write(0, buf, BENCH_PLAN_LEN);
    id = crc32_buf(buf, BENCH_PLAN_LEN - 4);
    meta[0] = 0xA5; meta[1] = 0; meta[2] = 1; meta[3] = 0;
    meta[4] = (uint8_t)BENCH_PLAN_LEN; meta[5] = (uint8_t)(BENCH_PLAN_LEN >> 8);
    meta[6] = (uint8_t)id; meta[7] = (uint8_t)(id >> 8); meta[8] = (uint8_t)(id >> 16); meta[9] = (uint8_t)(id >> 24);
    {
        uint16_t c = crc16_buf(meta, 10);
        meta[10] = (uint8_t)c;
        meta[11] = (uint8_t)(c >> 8);
    }
    store_write(896, meta, 12);
    fw_init(&fw);
    PORTB |= 0x04; /* PB2: set-up done, console_line("run") next (plan check included) */
    console_line(&fw, line);
    PORTB &= (uint8_t)~0x04;
    while (fw_busy(&fw)) {
        PORTB |= 0x01;
        fw_tick(&fw);
        PORTB &= (uint8_t)~0x01;
        fw_poll(&fw);
    }
    PORTB |= 0x02;
    for (;;) {
    }
}
CEOF
cat > "$out/avr_cycles.c" <<'CEOF'
/* simavr harness for avr_tick_bench.c: CPU cycles of each fw_tick (PB0
 * high) and of `run` (PB2 high, includes the plan's limit check), until PB1
 * goes high. Prints count, mean, max. */
#include <simavr/avr_ioport.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <stdio.h>
#include <stdlib.h>

static avr_t *avr;
static uint64_t rise[3], sum, n, maxc, minc = (uint64_t)-1, run_cycles;
static int done;

static void pin(struct avr_irq_t *irq, uint32_t value, void *param)
{
    long which = (long)param;
    (void)irq;
    if (value) {
        rise[which] = avr->cycle;
        if (which == 1)
            done = 1;
        return;
    }
    if (which == 0 && rise[0]) {
        uint64_t d = avr->cycle - rise[0];
        sum += d;
        n++;
        if (d > maxc)
            maxc = d;
        if (d < minc)
            minc = d;
    } else if (which == 2 && rise[2]) {
        run_cycles = avr->cycle - rise[2];
    }
}

int main(int argc, char **argv)
{
    elf_firmware_t f = {{0}};
    long i;
    if (argc < 2 || elf_read_firmware(argv[1], &f)) {
        fprintf(stderr, "usage: avr_cycles FIRMWARE.elf\n");
        return 2;
    }
    avr = avr_make_mcu_by_name("atmega328p");
    if (!avr)
        return 2;
    avr_init(avr);
    avr->frequency = 16000000;
    avr_load_firmware(avr, &f);
    for (i = 0; i < 3; i++)
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), i), pin, (void *)i);
    while (!done) {
        int st = avr_run(avr);
        if (st == cpu_Done || st == cpu_Crashed) {
            fprintf(stderr, "avr_cycles: the firmware stopped (state %d)\n", st);
            return 1;
        }
        if (avr->cycle > 16000000ULL * 600) {
            fprintf(stderr, "avr_cycles: no end after 600 s of simulated time\n");
            return 1;
        }
    }
    printf("fw_tick on the ATmega328P (simavr, 16 MHz): %llu ticks, mean %.0f cycles (%.1f us), "
           "min %llu, max %llu cycles (%.1f us)\n", (unsigned long long)n, (double)sum / n,
           (double)sum / n / 16.0, (unsigned long long)minc, (unsigned long long)maxc, maxc / 16.0);
    printf("`run` (plan limit check, approach set-up): %llu cycles (%.2f ms)\n",
           (unsigned long long)run_cycles, run_cycles / 16000.0);
    return 0;
}
CEOF
avr-gcc -mmcu=atmega328p -std=gnu99 -Os -Ifirmware -I"$out" firmware/*.c "$out/avr_tick_bench.c" \
  -o "$out/avr_tick_bench.elf"
gcc -O2 "$out/avr_cycles.c" -o "$out/avr_cycles" $(pkg-config --cflags --libs simavr) -lelf
"$out/avr_cycles" "$out/avr_tick_bench.elf" 2>/dev/null | grep -v '^Loaded'

echo "== core size, x86-64 -O2 (size of libpalm_core.a, totals)"
size -t "$out/libpalm_core.a" | tail -1

echo "== core size, ATmega328P avr-gcc -Os, linked with an empty HAL"
cat > "$out/avr_main.c" <<'CEOF'
#include "fw.h"
#include "hal.h"
static struct fw fw;
void hal_pwm_write(uint8_t c, uint16_t v) { (void)c; (void)v; }
void hal_serial_write(const uint8_t *d, uint8_t n) { volatile uint8_t s = 0; while (n--) s ^= *d++; }
uint16_t hal_storage_size(void) { return 1024; }
uint8_t hal_storage_read(uint16_t a) { return (uint8_t)a; }
void hal_storage_write(uint16_t a, uint8_t v) { (void)a; (void)v; }
void hal_tick_set_rate(uint16_t hz) { (void)hz; }
void hal_watchdog_kick(void) {}
uint8_t hal_reset_cause(void) { return FW_RESET_POWER_ON; }
uint8_t hal_line_start(void) { return 0; }
void hal_line_outputs(uint8_t r, uint8_t f) { (void)r; (void)f; }
int main(void) { fw_init(&fw); for (;;) { fw_rx_byte(&fw, 'x'); fw_poll(&fw); fw_tick(&fw); fw_tick_late(&fw, 2); } }
CEOF
avr-gcc -mmcu=atmega328p -std=c99 -Os -ffunction-sections -fdata-sections -Wl,--gc-sections \
  -Ifirmware firmware/*.c "$out/avr_main.c" -o "$out/core_avr.elf"
avr-size -C --mcu=atmega328p "$out/core_avr.elf" | sed -n '/Program/,/Data/p'
printf 'static RAM of the core state (struct fw): %d bytes\n' \
  "$(avr-nm -S -t d "$out/core_avr.elf" | awk '$4 == "fw" {print $2 + 0}')"
echo "== largest stack frames on the AVR (avr-gcc -fstack-usage)"
mkdir -p "$out/su"
for f in firmware/*.c; do
  (cd "$out/su" && avr-gcc -mmcu=atmega328p -std=c99 -Os -fstack-usage -I../../../firmware -c "../../../$f")
done
cat "$out"/su/*.su | sort -t$'\t' -k2 -n -r | head -5
