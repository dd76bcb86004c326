#!/usr/bin/env python3
"""Regenerate the example pictures of docs/pictures.md in docs/img/.

    .venv/bin/python tools/pictures.py [--out docs/img]

Compiles two plans for the thesis' house with the thesis' model (a homing
plan from an unknown start and a known-start plan from b:left, both to
a:left) into a temporary directory, then runs `plancc draw` for the part, both
plan strips, the transition graph and the shadows with the homing plan's path,
and writes a short animated GIF of a real run of the simulated rig
(plancc.sim: the house tilted from b:left at 55 deg, landing on d). PNGs are
re-saved with a 64-colour palette to keep the docs small. The same inputs
give the same files.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


from plancc.cli.main import main as plancc  # noqa: E402
from plancc.draw.animation import write_gif  # noqa: E402
from plancc.formats.partfile import load_part  # noqa: E402
from plancc.model.rig import THESIS_RIG  # noqa: E402
from plancc.model.states import LEFT, State  # noqa: E402

HOUSE = ROOT / "parts" / "house.json"


def run(*argv) -> None:
    args = [str(a) for a in argv]
    print("plancc " + " ".join(args))
    code = plancc(args)
    if code != 0:
        raise SystemExit(f"pictures: plancc {' '.join(args)} exited {code}")


def shrink_png(path: Path, colors: int = 64) -> None:
    """Re-save a PNG with a 64-colour palette (a third of the size; for the docs only)."""
    from PIL import Image

    with Image.open(path) as im:
        q = im.convert("RGB").quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
    q.save(path, optimize=True)


def simulated_trace() -> tuple:
    """A real run of the simulated rig (plancc.sim): the house on edge b on the
    left palm, one clockwise tilt at phi = 55 deg (0.5 rad/s, mu 0.19, e 0.1),
    recorded every 0.12 s; it lands on d (docs/mechanics.md's table)."""
    from plancc.sim import Physics, simulate, tilt_samples

    part = load_part(HOUSE)
    rig = THESIS_RIG.in_units(part.units)
    rows = tilt_samples(rig, math.radians(55.0), "cw")
    out = simulate(part.geometry, rig, rows, State(1, LEFT), Physics(mu=0.19, restitution=0.1, start_pos=0.1),
                   record=True, record_every=0.12)
    return part, rig, out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "img"))
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        homing = Path(tmp) / "house-homing.bin"
        known = Path(tmp) / "house-b-left.bin"
        run(HOUSE, "--model", "thesis", "--goal", "a:left", "-o", homing)
        run(HOUSE, "--model", "thesis", "--start", "b:left", "--goal", "a:left", "-o", known)
        run("draw", "part", HOUSE, "-o", out / "house-part.svg")
        run("draw", "plan", HOUSE, known, "-o", out / "house-plan-known.png")
        run("draw", "plan", HOUSE, homing, "-o", out / "house-plan-homing.png")
        run("draw", "graph", HOUSE, "--model", "thesis", "-o", out / "house-graph.svg")
        run("draw", "shadows", HOUSE, homing, "-o", out / "house-shadows.png")
    part, rig, run_ = simulated_trace()
    trace = run_.trace
    print(f"write_gif(house, thesis rig, simulated tilt b:left at 55 deg -> {run_.kind} "
          f"{run_.state.label(part.geometry.edge_names) if run_.state else ''}, {len(trace)} rows) "
          f"-> {out / 'house-run.gif'}")
    write_gif(part.geometry, rig, trace, out / "house-run.gif", fps=1 / 0.12, outline=part.vertices,
              title="b:left, tilt at 55°", size_inches=3.2)
    for f in sorted(out.glob("house-*.png")):
        shrink_png(f)
    total = sum(f.stat().st_size for f in out.iterdir() if f.is_file())
    print(f"{out}: {total / 1024:.0f} KB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
