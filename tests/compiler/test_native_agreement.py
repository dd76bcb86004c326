"""The native engine agrees with pymunk, the reference (docs/simulation.md,
"The native trial engine", "Agreement"): 2 240 single tilts of the house,
both engines, the same trials.

The set: every rest state (10), the tilt that starts on its palm, at 14
openings across the rig's range (35 deg to 165 deg), each at the 16 corners
of the declared uncertainty (mu 0.1 / 0.2, e 0 / 0.3, each servo's error
-5 / +5 deg), start_pos 0.125. Per (state, direction, opening) the two
engines' outcome shares over its 16 trials must be within TOLERANCE (total
variation distance: half the sum of the absolute differences of the
shares), and over the whole set at least MIN_SAME of the trials must end
alike in both. Chaotic trials (a part balancing on a vertex, a bounce at a
band's end) may end differently for a different float order, which is all
that differs between the two builds of Chipmunk; a systematic difference
(a wrong constant, a wrong palm schedule) changes whole cells.

About 2 min on 2 cores. PLANCC_AGREEMENT_OUT=FILE also writes the table
of docs/simulation.md there.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from pathlib import Path

import pytest

from plancc.api import load_part_and_rig
from plancc.mechanics.transitions import rest_states
from plancc.model.states import tilt_direction_from
from plancc.sim import Physics, native, simulate, tilt_samples
from plancc.sim.pool import TrialPool, default_jobs

ROOT = Path(__file__).resolve().parents[2]
OPENINGS_DEG = tuple(range(35, 166, 10))
MU = (0.1, 0.2)
E = (0.0, 0.3)
CALIB_DEG = 5.0
START_POS = 0.125
TOLERANCE = 0.25     # per (state, direction, opening): at most 4 of its 16 trials moved
MIN_SAME = 0.95      # of all trials: the same outcome in both engines

pytestmark = pytest.mark.skipif(not native.available(), reason=f"native engine not built: {native.MISSING}")


def corners() -> list[Physics]:
    d = math.radians(CALIB_DEG)
    return [Physics(mu=mu, restitution=e, calib_error=(sl * d, sr * d), start_pos=START_POS)
            for mu in MU for e in E for sl in (-1, 1) for sr in (-1, 1)]


def outcome(sim, geom, rig, samples, state, ph) -> str:
    try:
        o = sim(geom, rig, samples, state, ph)
    except ValueError:
        return "no_fit"
    return f"{o.state.edge}:{o.state.palm}" if o.kind == "rest" else o.kind


def run_cell(context, task):
    """Both engines on the 16 trials of one (state, opening)."""
    geom, rig = context
    state, phi_deg = task
    samples = tilt_samples(rig, math.radians(phi_deg), tilt_direction_from(state.palm))
    pairs = [(outcome(simulate, geom, rig, samples, state, ph), outcome(native.simulate, geom, rig, samples, state, ph))
             for ph in corners()]
    return state, phi_deg, pairs


def distance(a: Counter, b: Counter, n: int) -> float:
    return 0.5 * sum(abs(a[k] - b[k]) for k in set(a) | set(b)) / n


def table(geom, cells) -> str:
    names = geom.edge_names
    states = sorted({s for s, _ in cells})
    lines = ["| from \\ opening (deg) | " + " | ".join(str(p) for p in OPENINGS_DEG) + " |",
             "|---|" + "---|" * len(OPENINGS_DEG)]
    for s in states:
        row = []
        for p in OPENINGS_DEG:
            pairs = cells[(s, p)]
            d = distance(Counter(a for a, _ in pairs), Counter(b for _, b in pairs), len(pairs))
            row.append("0" if d == 0 else f"{d:.2f}")
        lines.append(f"| {s.label(names)} ({tilt_direction_from(s.palm)}) | " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def test_outcome_shares_agree_with_pymunk():
    part, rig = load_part_and_rig(ROOT / "parts/house.json")
    geom = part.geometry
    tasks = [(s, p) for s in sorted(rest_states(geom)) for p in OPENINGS_DEG]
    cells = {}
    with TrialPool(run_cell, (geom, rig), default_jobs()) as pool:
        for state, phi, pairs in pool.map(tasks, ordered=False):
            cells[(state, phi)] = pairs
    n = sum(len(v) for v in cells.values())
    same = sum(a == b for v in cells.values() for a, b in v)
    worst = max(cells, key=lambda k: distance(Counter(a for a, _ in cells[k]), Counter(b for _, b in cells[k]), 16))
    text = table(geom, cells)
    summary = (f"{n} trials, {same} ({same / n:.1%}) end alike; largest distance "
               f"{distance(Counter(a for a, _ in cells[worst]), Counter(b for _, b in cells[worst]), 16):.2f} "
               f"at {worst[0].label(geom.edge_names)} {worst[1]} deg")
    out = os.environ.get("PLANCC_AGREEMENT_OUT")
    if out:
        import json

        Path(out).write_text(text + "\n" + summary + "\n", encoding="utf-8")
        Path(out + ".json").write_text(json.dumps(
            [[s.label(geom.edge_names), p, pairs] for (s, p), pairs in sorted(cells.items())]), encoding="utf-8")
    assert n >= 2000
    assert same / n >= MIN_SAME, summary + "\n" + text
    bad = {k: v for k, v in cells.items()
           if distance(Counter(a for a, _ in v), Counter(b for _, b in v), len(v)) > TOLERANCE}
    assert not bad, summary + "\n" + text
