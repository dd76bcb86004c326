#!/usr/bin/env python3
"""The built-in example (README): compile a plan for the thesis' house, run
it on the host build of the firmware, and check the servo outputs against
the compiler's reference trajectory.

    .venv/bin/python tools/demo.py [--part parts/house.json] [--model thesis|robust|calibrated] [--out out/]

1. `plancc PART -o OUT/plan.bin` (a homing plan, unknown start);
2. builds build/palmorient-host if needed (CMake), starts it on a pty in
   fast mode (a 3-minute plan runs in about a second) with its servo log;
3. `plancc flash OUT/plan.bin --port <pty>` (the real upload framing);
4. on the console: `plan info`, `run`, waits for `[run done ...]`;
5. compares every logged pulse with `plancc trajectory` through the
   firmware's calibration and prints the worst difference.
Exit 0 when every pulse is within 1 us of the reference.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
from plancc.device.host import HOST, Console, HostDevice, build_host  # noqa: E402

from plancc.device.servo import pulse_us as pulse  # noqa: E402  (the firmware's default calibration)
from plancc.formats.planfile import read_plan  # noqa: E402
from plancc.plan.trajectory import sample  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default=str(ROOT / "parts/house.json"))
    ap.add_argument("--model", default="thesis", choices=("thesis", "robust", "calibrated"),
                    help="planning model (default thesis: no calibration needed; calibrated: minutes the first time)")
    ap.add_argument("--out", default=str(ROOT / "out"))
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plancc = str(Path(sys.executable).with_name("plancc"))
    plan_file = out / "plan.bin"

    print(f"== 1. compile: plancc {args.part} --model {args.model} -o {plan_file}")
    r = subprocess.run([plancc, args.part, "--model", args.model, "-o", str(plan_file)])
    if r.returncode != 0:
        return r.returncode
    subprocess.run([plancc, "show", str(plan_file), "--part", args.part], check=True)

    print("== 2. the host build of the firmware")
    if not HOST.exists():
        why = build_host()
        if why:
            print(f"demo: cannot build {HOST}: {why}", file=sys.stderr)
            return 1
    (out / "eeprom.bin").unlink(missing_ok=True)
    dev = HostDevice(HOST, out, fast=True)
    print(f"   {HOST.name} runs on {dev.port}, servo log {dev.log}")
    try:
        print(f"== 3. upload: plancc flash {plan_file} --port {dev.port}")
        subprocess.run([plancc, "flash", str(plan_file), "--port", dev.port], check=True)
        con = Console(dev.port)
        con.sync()
        print("== 4. run it")
        for line in con.cmd("plan info"):
            print("   " + line)
        assert con.cmd("run")[-1] == "ok"
        start = con.wait_message("[run start")
        done = con.wait_message("[run done", timeout=120)
        print(f"   {start}\n   {done}")
        con.close()
    finally:
        dev.stop()

    print("== 5. compare the servo log with plancc trajectory")
    t0 = float(re.search(r"t_ms:([0-9.]+)", start).group(1))
    rows = [tuple(map(float, ln.split(","))) for ln in dev.log.read_text().splitlines()[1:] if ln]
    rows = [r for r in rows if r[0] >= t0 - 1e-6]
    ref = sample(read_plan(plan_file), 50.0)
    n = min(len(rows), len(ref))
    worst = max(max(abs(rows[k][1] - pulse(ref[k][3], "left")), abs(rows[k][2] - pulse(ref[k][4], "right")))
                for k in range(n))
    print(f"   {n} ticks at 50 Hz ({ref[-1][0]:.1f} s of plan), reference rows {len(ref)}; "
          f"worst pulse difference {worst:.2f} us")
    ok = n == len(ref) and worst <= 1.0
    print("demo: OK, the firmware followed the compiled trajectory" if ok else "demo: MISMATCH")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
