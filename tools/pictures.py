#!/usr/bin/env python3
"""Regenerate the example pictures of docs/pictures.md in docs/img/.

    .venv/bin/python tools/pictures.py [--out docs/img]

Compiles two plans for the thesis' house with the thesis' model (a homing
plan from an unknown start and a known-start plan from b:left, both to
a:left) into a temporary directory, then runs `plancc draw` for the part, both
plan strips, the transition graph and the shadows with the homing plan's path,
and writes a short animated GIF (PNGs re-saved with a 64-colour palette to keep
the docs small) of a synthetic run (the house resting on the
level left palm while the cone turns clockwise; a stand-in until plancc.sim
records real runs). The same inputs give the same files.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "compiler"))

import numpy as np  # noqa: E402

from plancc.cli import main as plancc  # noqa: E402
from plancc.draw.animation import write_gif  # noqa: E402
from plancc.draw.common import rest_pose  # noqa: E402
from plancc.partfile import load_part  # noqa: E402
from plancc.rig import THESIS_RIG  # noqa: E402
from plancc.states import LEFT, State  # noqa: E402
from plancc.trajectory import palm_angles  # noqa: E402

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


def synthetic_trace(rows: int = 30) -> tuple:
    """Rows (t, psi_left, psi_right, x, y, theta): the house on edge a on the
    left palm, the cone (phi 100 deg) level for 0.24 s, then turning clockwise
    by 35 deg; the part kept in its rest pose against the right palm."""
    part = load_part(HOUSE)
    rig = THESIS_RIG.in_units(part.units)
    phi = math.radians(100.0)
    out = []
    for i in range(rows):
        frac = min(1.0, max(0, i - 6) / (rows - 10))
        beta = (math.pi - phi) / 2 - math.radians(35.0) * frac
        psi_l, psi_r = palm_angles(phi, beta)
        out.append((0.04 * i, psi_l, psi_r, *rest_pose(part.geometry, State(0, LEFT), psi_l, psi_r,
                                                      rig.hinge_gap)))
    return part, rig, np.array(out)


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
    part, rig, trace = synthetic_trace()
    print(f"write_gif(house, thesis rig, synthetic trace of {len(trace)} rows) -> {out / 'house-run.gif'}")
    write_gif(part.geometry, rig, trace, out / "house-run.gif", fps=10, outline=part.vertices,
              title="synthetic", size_inches=3.2)
    for f in sorted(out.glob("house-*.png")):
        shrink_png(f)
    total = sum(f.stat().st_size for f in out.iterdir() if f.is_file())
    print(f"{out}: {total / 1024:.0f} KB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
