#!/usr/bin/env bash
# Figures of the Arduino Uno board (docs/boards/uno.md, "Measured figures");
# a benchmark, not a test. It builds the board firmware with probe pins
# (-DUNO_PROBE: PB0 high around each fw_tick, PB3 high in the PWM-update
# interrupt) and the simavr harness (tools/simavr), puts a plan and the
# default settings in the EEPROM image, runs the plan through the console in
# simavr with status requests ('?') arriving over the UART meanwhile, and
# prints from the harness's cycle-stamped edge log:
#   1. CPU cycles per fw_tick (mean, median, min, max; budget: a mean of 400);
#   2. latency of the PWM-update interrupt: frame start (OC1A rising at
#      BOTTOM) to the first instruction of the ISR body, and to the OCR
#      writes done (budget 10 us);
#   3. flash and static RAM (avr-size; budgets 28 KB / 1.2 KB), the largest
#      functions (avr-nm) and stack frames (-fstack-usage), and the stack
#      high-water mark measured in simavr (RAM painted at start).
# Needs gcc-avr, avr-libc, simavr, libsimavr-dev, libelf-dev, cmake.
# PLAN=... picks another plan (default tests/vectors/rectangle-homing-a-left.bin).
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=${PYTHON:-.venv/bin/python}
[ -x "$PY" ] || PY=python3
out=build/uno-bench
mkdir -p "$out"
cmake -S tools/simavr -B "$out" -DCMAKE_BUILD_TYPE=Release >"$out/configure.log"
cmake --build "$out" >"$out/build.log" 2>&1 || { cat "$out/build.log"; exit 1; }
elf=$out/palmorient-uno-probe.elf
plan=${PLAN:-tests/vectors/rectangle-homing-a-left.bin}

"$PY" tools/bench/eeprom_image.py "$plan" "$out/eeprom.bin"

echo "== fw_tick and the PWM-update interrupt on the ATmega328P in simavr ($plan, 50 Hz)"
rm -f "$out/sim.log"
"$out/uno_sim" "$elf" --eeprom "$out/eeprom.bin" --log "$out/sim.log" --speed 8 --stack-report --profile "$out/profile.txt" \
  >"$out/sim.out" 2>"$out/sim.err" &
sim=$!
trap 'kill $sim 2>/dev/null || true' EXIT
for _ in $(seq 300); do grep -q "^pty: " "$out/sim.out" 2>/dev/null && break; sleep 0.1; done  # up to 30 s on a busy machine
port=$(sed -n 's/^pty: //p' "$out/sim.out")
"$PY" - "$port" <<'PYEOF'
import sys, time
from plancc.device.host import Console
c = Console(sys.argv[1])
c.sync()
assert c.cmd("run")[-1] == "ok", "run refused"
c.wait_message("[run start", timeout=30)
deadline = time.monotonic() + 120
while time.monotonic() < deadline:   # '?' over the UART during the run: RX interrupts
    c.send("?")
    line = c.read_line(2.0)
    if line and line.startswith("[run done"):
        break
    if any(m.startswith("[run done") for m in c.messages):
        break
    time.sleep(0.02)
else:
    raise SystemExit("no [run done]")
c.close()
PYEOF
sleep 0.5
kill -TERM $sim; wait $sim || true
trap - EXIT
"$PY" - "$out/sim.log" <<'PYEOF'
import statistics, sys
F = 16_000_000
edges = {0: [], 1: [], 3: []}
tx = []
for ln in open(sys.argv[1]):
    p = ln.split()
    if p and p[0] == "e" and int(p[2]) in edges:
        edges[int(p[2])].append((int(p[1]), int(p[3])))
    elif p and p[0] == "u":
        tx.append((int(p[1]), int(p[2])))
text = bytes(b for _, b in tx)
t_start = tx[text.find(b"[run start")][0]
t_done = tx[text.find(b"[run done")][0]
def pulses(pin):
    out, hi = [], None
    for c, v in edges[pin]:
        if v and hi is None: hi = c
        elif not v and hi is not None: out.append((hi, c)); hi = None
    return out
idle = [b - a for a, b in pulses(0) if b < t_start - 320000]
tick = [b - a for a, b in pulses(0) if t_start - 320000 < a < t_done]
print(f"fw_tick before the run (idle, then the 1 s settle after the outputs came on): {len(idle)} ticks, mean {statistics.mean(idle):.0f}, max {max(idle)} cycles")
mean = statistics.mean(tick)
print(f"fw_tick during the run: {len(tick)} ticks, mean {mean:.0f} cycles ({mean/16:.1f} us), "
      f"median {statistics.median(tick):.0f}, min {min(tick)}, max {max(tick)} cycles ({max(tick)/16:.1f} us); "
      f"budget 400 cycles (25 us) on the mean: {'ok' if mean <= 400 else 'OVER'}; "
      f"{sum(t > 400 for t in tick)} ticks above 400 (phase and step changes)")
frames = [c for c, v in edges[1] if v]
import bisect
phase = [a - frames[bisect.bisect_right(frames, a) - 1] for a, _ in pulses(0)
         if frames and a > frames[0] and t_start - 320000 < a < t_done]
if phase:
    print(f"tick start after the frame start (during the run): min {min(phase)/16:.0f} us, max {max(phase)/16:.0f} us "
          f"(must end, + fw_tick, before the next frame at 20 000 us)")
isr = pulses(3)
lat, done = [], []
j = 0
for a, b in isr:
    while j + 1 < len(frames) and frames[j + 1] <= a:
        j += 1
    if frames and frames[j] <= a and a - frames[j] < 16000:
        lat.append(a - frames[j]); done.append(b - frames[j])
if lat:
    print(f"PWM-update interrupt: {len(lat)} frames; frame start to ISR body: mean {statistics.mean(lat):.1f}, "
          f"max {max(lat)} cycles ({max(lat)/16:.2f} us); to OCR1A/B written: max {max(done)} cycles "
          f"({max(done)/16:.2f} us); budget 10 us: {'ok' if max(done) <= 160 else 'OVER'}")
PYEOF
sed -n 's/^uno_sim: //p' "$out/sim.err"

echo "== where the tick's cycles go (simavr, per function, all ticks; interrupts taken inside count too)"
avr-nm -n -S "$out/palmorient-uno-probe.elf" > "$out/syms.txt"
"$PY" - "$out/profile.txt" "$out/syms.txt" <<'PYEOF'
import bisect, sys
syms = []
for ln in open(sys.argv[2]):
    p = ln.split()
    if len(p) >= 4 and p[2] in "tTwW" and int(p[0], 16) < 0x800000:
        syms.append((int(p[0], 16), p[3]))
syms.sort()
addrs = [a for a, _ in syms]
cost = {}
for ln in open(sys.argv[1]):
    pc, c = map(int, ln.split())
    i = bisect.bisect_right(addrs, pc) - 1
    name = syms[i][1] if i >= 0 else "?"
    cost[name] = cost.get(name, 0) + c
total = sum(cost.values())
for name, c in sorted(cost.items(), key=lambda x: -x[1])[:15]:
    print(f"  {100 * c / total:5.1f} %  {c:>10}  {name}")
print(f"  total {total} cycles")
PYEOF

echo "== size (palmorient-uno.elf, avr-gcc -Os, -ffunction-sections --gc-sections)"
bash tools/simavr/uno_budget.sh "$out/palmorient-uno.elf" "$out/palmorient-uno.obj" || true
echo "largest functions in flash (avr-nm):"
avr-nm -S --size-sort -t d "$out/palmorient-uno.elf" | awk '$3 ~ /[tT]/' | tail -12 | awk '{printf "  %6d  %s\n", $2, $4}'
echo "no floating point in the image (no __addsf3/__mulsf3/__divsf3/__fixsf*):"
if avr-nm "$out/palmorient-uno.elf" | grep -E '__(add|sub|mul|div)sf3|__fix.*sf|__float' ; then echo "  FLOAT FOUND"; else echo "  none"; fi
echo "libgcc division and 64-bit helpers linked (the core's 64-bit set-up arithmetic has its own, motion.c):"
avr-nm -S -t d "$out/palmorient-uno.elf" | awk '$4 ~ /di3|^__udivmod|^__divmod/ {printf "  %6d  %s\n", $2, $4}' 
