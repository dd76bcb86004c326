#!/usr/bin/env python3
"""Write the shared test vectors in tests/vectors/ (tests/vectors/README.md).

For each case: compile the plan with the real compiler (`plancc.planning.planner`),
write NAME.bin (plan.bin version 1, as the compiler wrote before version 2:
the model only as the thesis flag, no uncertainty), NAME-v2.bin (the same
plan as the compiler writes it now, version 2), each with NAME[-v2].json
(what `plancc show --json` prints) and NAME[-v2].csv (what `plancc
trajectory --rate 50 --csv` prints); and one v2 plan with a certificate
set through `plancc.formats.planfile.certify` (made-up figures: no
certification ran). Deterministic: the same code gives the same bytes, and
tests/compiler/test_vectors.py checks that the committed files are what
this script makes now.

    .venv/bin/python tools/make_vectors.py            # rewrite tests/vectors/
    .venv/bin/python tools/make_vectors.py --check    # exit 1 if out of date
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from plancc.plan.describe import show_json  # noqa: E402
from plancc.formats.partfile import load_part, parse_state  # noqa: E402
from plancc.formats.planfile import certify, decode_plan, encode_plan, plan_id  # noqa: E402
from plancc.formats.planmeta import Certificate  # noqa: E402
from plancc.planning.planner import Planner, PlanOptions  # noqa: E402
from plancc.model.rig import THESIS_RIG  # noqa: E402
from plancc.plan.trajectory import sample  # noqa: E402

RATE = 50.0
# name: (part file, model, goal, start, modulo symmetry[, other PlanOptions])
CASES = {
    "house-homing-a-left": ("parts/house.json", "thesis", "a:left", None, False),
    "house-known-a-to-e": ("parts/house.json", "robust", "e:left", "a:left", False),
    "rectangle-homing-a-left": ("parts/rectangle-3x2.json", "robust", "a:left", None, True),
    "bracket-homing-c-left": ("parts/bracket-L.json", "thesis", "c:left", None, False),
    # a settling dwell at the loading pose: a first step of length 0 (MOVE)
    "rectangle-homing-settle": ("parts/rectangle-3x2.json", "robust", "a:left", None, True, {"settle": 1.5}),
}
# name: (the v2 case it certifies, its certificate: made up, for the readers' tests)
CERTIFIED = {
    "house-known-a-to-e-v2-certified": ("house-known-a-to-e",
                                        Certificate(trials=100000, successes=99874, wilson_lower=0.9985,
                                                    engine="native", seed=1)),
}


def names() -> list[str]:
    """Every vector's name: each case in v1 and v2, and the certified ones."""
    return [n for c in CASES for n in (c, f"{c}-v2")] + list(CERTIFIED)


def compile_case(name: str) -> bytes:
    """The v2 plan.bin of a case, as the compiler writes it."""
    path, model, goal, start, modulo, *more = CASES[name]
    part = load_part(ROOT / path)
    opts = PlanOptions.thesis() if model == "thesis" else PlanOptions()
    opts = replace(opts, modulo_symmetry=modulo, **(more[0] if more else {}))
    rig = THESIS_RIG.in_units(part.units)
    p = Planner(part.geometry, rig, part.mu_max if part.mu_max is not None else 0.2,
                part.restitution if part.restitution is not None else 0.1, opts)
    g = parse_state(part.geometry, goal, path, "goal")
    s = None if start is None else parse_state(part.geometry, start, path, "start")
    res = p.plan(g, s)
    if not res.reachable:
        raise SystemExit(f"make_vectors: {name}: no plan: {res.reason}")
    return encode_plan(res.plan)


def vector_bytes(name: str) -> bytes:
    if name in CERTIFIED:
        case, cert = CERTIFIED[name]
        return certify(compile_case(case), cert, name)
    if name.endswith("-v2"):
        return compile_case(name[:-3])
    plan = decode_plan(compile_case(name), name)
    # version 1: the model only as flag bit 1 (thesis), no uncertainty, no certificate
    return encode_plan(replace(plan, version=1, model="thesis" if plan.thesis_model else None,
                               uncertainty=None, certificate=None))


def build(name: str):
    data = vector_bytes(name)
    plan = decode_plan(data, name)
    doc = show_json(plan, plan_id(data))
    rows = sample(plan, RATE)
    csv = "t,phi,beta,psi_left,psi_right\n" + "".join(
        ",".join(f"{v:.9g}" for v in row) + "\n" for row in rows)
    return data, json.dumps(doc, indent=1, sort_keys=True) + "\n", csv


def write(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name in names():
        data, doc, csv = build(name)
        (out / f"{name}.bin").write_bytes(data)
        (out / f"{name}.json").write_text(doc)
        (out / f"{name}.csv").write_text(csv)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with tests/vectors/ instead of writing")
    ap.add_argument("--out", default=str(ROOT / "tests/vectors"))
    args = ap.parse_args()
    if not args.check:
        write(Path(args.out))
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        write(Path(tmp))
        stale = [f.name for f in sorted(Path(tmp).iterdir())
                 if not (Path(args.out) / f.name).exists()
                 or (Path(args.out) / f.name).read_bytes() != f.read_bytes()]
    if stale:
        print("make_vectors: out of date: " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
