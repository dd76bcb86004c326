#!/usr/bin/env python3
"""Measure every plan of every example part in the simulated rig and write
the tables of docs/results.md.

    .venv/bin/python tools/results.py [--models thesis,robust,calibrated]
        [--parts parts/house.json ...] [--trials 200] [--seed 1]
        [--mu 0.02..0.2] [--calib-error 5] [--sweep PART:EDGE:PALM]
        [--sweep-trials 100] [--engines native,box2d] [--out out/results] [--reuse]
        [--rig RIG.json] [--certify] [--doc docs/results.md --section NAME]

For each part and model it compiles a homing plan (unknown start) for every
goal the model reaches (`plancc compile --all-goals`; symmetric parts with
--modulo-symmetry), runs `plancc verify --json` on each at mu in --mu,
e in [0, 0.3] and +---calib-error deg servo error, and collects the success
rate, its Wilson interval, the failure breakdown and, per plan, the step
where trials first left the expected states (for calibrated plans: those of
their own calibration table) with the transitions seen there. `--sweep
house:a:left` also runs the calibration sweep (0-11 deg) of that plan.
`--engines native,box2d` verifies every plan on each of these trial engines
(`plancc verify --engine`, docs/simulation.md): the first gives the table's
columns, each other one adds its success, Wilson interval and how many
trials ended (and were observed after every step) as on the first; a plan file
that is byte for byte one already verified reuses that report. The JSON
reports stay in --out; the tables are printed and, with --doc, replace
the part of that file between `<!-- results:SECTION:begin -->` and
`<!-- results:SECTION:end -->`.

`--rig` plans and verifies on that rig (default: the thesis rig).
`--certify` compiles each calibrated plan certified (`plancc compile`
without `--uncertified`, docs/planning.md "Certification"): the table gains
the certificate's column (successes of trials, the Wilson 95 % lower bound),
and a goal whose plan is not certified is listed as such, not verified;
the compile time of each plan (certification included; cold when nothing
was cached) is its own column.

The verify seed (default 1) differs from the calibration seed (0), so the
calibrated plans are measured on trials their calibration never saw.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def plancc() -> list[str]:
    exe = ROOT / ".venv/bin/plancc"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "plancc"]


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def symmetric(part: str) -> bool:
    from plancc.formats.partfile import load_part
    from plancc.model.symmetry import rotational_symmetries

    return len(rotational_symmetries(load_part(part).geometry)) > 1


def goals_of(part: str, model: str, extra: list[str], out: Path) -> tuple[list[str], dict]:
    rep = out / f"{Path(part).stem}-{model}-goals.json"
    r = run(plancc() + ["compile", part, "--model", model, "--all-goals", "--report", str(rep), "--quiet"] + extra)
    if r.returncode != 0:
        raise SystemExit(f"results: plancc compile --all-goals {part} --model {model}: {r.stderr.strip()}")
    doc = json.loads(rep.read_text())
    return [f"{g['goal']['name']}:{g['goal']['palm']}" for g in doc["goals"] if g["reachable"]], doc


def verify(part: str, plan: Path, args, out: Path, sweep: bool = False,
           calibration: str | None = None, plan_id: str | None = None, engine: str | None = None) -> dict:
    rep = out / (plan.stem + ("-sweep" if sweep else "") + (f"-{engine}" if engine else "") + ".json")
    if args.reuse and rep.exists():
        doc = json.loads(rep.read_text())
        if doc.get("plan_id") == plan_id:
            return doc
        raise SystemExit(f"results: --reuse: {rep} is of plan {doc.get('plan_id')}, not {plan_id}")
    cmd = plancc() + ["verify", part, str(plan), "--json", "--quiet", "-o", str(rep),
                      "--seed", str(args.seed), "--mu", args.mu] + (["--rig", args.rig] if args.rig else [])
    if sweep:
        cmd += ["--trials", str(args.sweep_trials), "--calib-sweep"]
    else:
        cmd += ["--trials", str(args.trials), "--calib-error", str(args.calib_error)]
    if calibration:
        cmd += ["--calibration", calibration]
    if engine:
        cmd += ["--engine", engine]
    r = run(cmd)
    if r.returncode != 0:
        raise SystemExit(f"results: {' '.join(cmd)}: {r.stderr.strip()}")
    return json.loads(rep.read_text())


def pct(x: float) -> str:
    """A share in per cent to one decimal ("99.8 %"), whole ones without it."""
    t = f"{100 * x:.1f}"
    return f"{t[:-2] if t.endswith('.0') else t} %"


def first_failure(run_doc: dict) -> str:
    """The step where most of the failed trials first left the plan's
    expected states, with the transition seen most there (a trial that
    leaves them and still ends in the goal is not counted)."""
    by_step: dict = {}
    for t in run_doc["trial_list"]:
        k = t["first_divergence_step"]
        if t["outcome"] == "success" or k is None:
            continue
        obs = t["observed"]
        before = t["start"] if k == 1 else obs[k - 2]
        by_step.setdefault(k, []).append((before, obs[k - 1]))
    if not by_step:
        return "—"
    k = max(by_step, key=lambda k: (len(by_step[k]), -k))
    step = run_doc["steps"][k - 1]
    pairs = by_step[k]
    (a, b), n = max(((p, pairs.count(p)) for p in set(pairs)), key=lambda x: (x[1], x[0]))
    return (f"step {k} {step['kind']}: {len(pairs)} of {len(sum(by_step.values(), []))}; "
            f"{a} → {b} ({n}×, expected {'/'.join(step['expected'])})")


def calibration_summary(path: str) -> dict:
    """The shares of a calibration table's sampled grid points
    (CalibrationTable.summary) and its number of simulations."""
    from plancc.calibration.table import load_table

    t = load_table(path)
    sm = t.summary()
    sm["points"] -= sm.pop("unsampled")
    sm["simulations"] = t.simulations
    return sm


def friction_split(run_doc: dict) -> tuple[str, str]:
    """Successes ('k/n') of a sweep row's trials with mu >= tan m and with
    mu < tan m, m its servo error ('—' when none)."""
    import math

    t = math.tan(math.radians(run_doc["calib_error_deg"]))
    out = []
    for keep in (lambda mu: mu >= t, lambda mu: mu < t):
        got = [x["outcome"] == "success" for x in run_doc["trial_list"] if keep(x["mu"])]
        out.append(f"{sum(got)}/{len(got)}" if got else "—")
    return out[0], out[1]


def success(run_doc: dict) -> str:
    lo, hi = run_doc["wilson95"]
    return (f"{run_doc['success']}/{run_doc['trials']} ({pct(run_doc['success_rate'])}) | "
            f"{pct(lo)}–{pct(hi)}")


def same_trials(run_a: dict, run_b: dict) -> str:
    """Of the trials two engines ran (the same parameters), how many ended
    alike (outcome and state), and how many were also observed alike after
    every step."""
    pairs = list(zip(run_a["trial_list"], run_b["trial_list"]))
    end = sum(a["outcome"] == b["outcome"] and a["state"] == b["state"] for a, b in pairs)
    steps = sum(a["observed"] == b["observed"] for a, b in pairs)
    return f"{end}/{len(pairs)} ({steps})"


def certificate_cell(c: dict | None) -> str:
    """'k/n, ≥ lo' of a certificate (compile --json), '—' for none."""
    if c is None:
        return "—"
    return f"{c['successes']}/{c['trials']}, ≥ {pct(c['lower'])}"


def table(rows: list[dict], others: list[str] = (), certified: bool = False) -> list[str]:
    """The plans' table; `others`: the engines whose success columns follow,
    with the trials that ended as on the first engine (and, in brackets,
    were observed alike after every step); `certified`: the certificate's
    and the compile time's columns (a plan not certified has only those)."""
    extra = "".join(f" success, {e} | Wilson 95 %, {e} | same end, {e} (every step) |" for e in others)
    cert_head, cert_rule = (" certificate | compile (s) |", "---|---|") if certified else ("", "")
    out = ["| part | model | goal | cycle (s) |" + cert_head + " success | Wilson 95 % | wrong state | fell off | jammed | moving | where most failed trials first left the plan |" + extra,
           "|---|---|---|---|" + cert_rule + "---|---|---|---|---|---|---|" + "---|---|---|" * len(others)]
    for r in rows:
        cert = (f" {certificate_cell(r.get('certificate'))} | {r['compile_s']:.0f} |" if certified else "")
        if r.get("verify") is None:   # not certified: not written, not verified
            out.append(f"| {r['part']} | {r['model']} | {r['goal']} | — |{cert} not certified: "
                       f"{r['why']} |" + " |" * (6 + 3 * len(others)))
            continue
        run_doc = r["verify"]["runs"][0]
        o = run_doc["outcomes"]
        out.append(f"| {r['part']} | {r['model']} | {r['goal']} | {r['cycle']:.1f} |{cert} {success(run_doc)} | "
                   f"{o['wrong_state']} | {o['fell_off']} | {o['jammed']} | "
                   f"{o['moving']} | {first_failure(run_doc)} |"
                   + "".join(f" {success(r['also'][e]['runs'][0])} | "
                             f"{same_trials(run_doc, r['also'][e]['runs'][0])} |" for e in others))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--parts", nargs="*", default=sorted(glob.glob(str(ROOT / "parts/*.json"))))
    ap.add_argument("--models", default="thesis,robust")
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--sweep", action="append", default=[], metavar="PART:EDGE:PALM",
                    help="also run the calibration sweep of this part's plan for EDGE:PALM (model: the first)")
    ap.add_argument("--sweep-trials", type=int, default=100)
    ap.add_argument("--mu", default="0.02..0.2", help="friction range of the trials (default 0.02..0.2)")
    ap.add_argument("--calib-error", type=float, default=5.0, help="servo error bound of the trials (deg)")
    ap.add_argument("--engines", default=None, metavar="E1,E2",
                    help="verify every plan on each of these trial engines (plancc verify --engine); "
                         "the first gives the table's columns, the others a success column each")
    ap.add_argument("--rig", default=None, metavar="RIG.json", help="the rig (default: the thesis rig)")
    ap.add_argument("--certify", action="store_true",
                    help="compile the calibrated plans certified, with the certificate and compile time columns")
    ap.add_argument("--out", default=str(ROOT / "out/results"))
    ap.add_argument("--reuse", action="store_true",
                    help="print the tables from the reports an earlier run of the same command left in "
                         "--out (the plans are compiled again and must be the same), without simulating")
    ap.add_argument("--doc", default=None, help="replace the marked section of this Markdown file")
    ap.add_argument("--section", default="main",
                    help="the section: between <!-- results:SECTION:begin --> and <!-- results:SECTION:end -->")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    rows, counts, sweeps, summaries = [], [], [], []
    engines = args.engines.split(",") if args.engines else [None]
    done: dict = {}      # (plan id, engine) -> report: a plan file verified once per engine

    def verified(part, plan, info, engine):
        key = (info["plan_id"], engine)
        if key not in done:
            done[key] = verify(part, plan, args, out, calibration=info.get("calibration_file"),
                               plan_id=info["plan_id"], engine=engine)
        return done[key]
    for part in args.parts:
        stem = Path(part).stem
        sym = symmetric(part)
        extra = (["--modulo-symmetry"] if sym else []) + (["--rig", args.rig] if args.rig else [])
        for model in args.models.split(","):
            goals, doc = goals_of(part, model, extra, out)
            counts.append((doc["part"], model, doc["reachable"], doc["total"], sym))
            if model == "calibrated":
                _, tdoc = goals_of(part, "thesis", extra, out)
                cal_file = next((g["calibration_file"] for g in doc["goals"] if g.get("calibration_file")), None)
                summaries.append((doc["part"], doc["reachable"], tdoc["reachable"], doc["total"], sym,
                                  calibration_summary(cal_file) if cal_file else None))
            for g in goals:
                plan = out / f"{stem}-{model}-{g.replace(':', '-')}.bin"
                # verified below with its own trials; certified first with --certify (calibrated plans)
                certify = args.certify and model == "calibrated"
                t_compile = time.time()
                r = run(plancc() + ["compile", part, "--model", model, "--goal", g, "-o", str(plan), "--json",
                                    "--quiet"] + ([] if certify else ["--uncertified"]) + extra)
                t_compile = time.time() - t_compile
                if certify and r.returncode == 3:
                    why = r.stderr.strip().splitlines()[-1].split(" is not certified: ", 1)[-1].split(" (mu ")[0]
                    print(f"[{time.time() - t0:6.0f} s] {stem} {model} {g}: not certified ({why})", flush=True)
                    rows.append({"part": doc["part"], "model": model, "goal": g, "verify": None, "why": why,
                                 "certificate": None, "compile_s": t_compile})
                    continue
                if r.returncode != 0:
                    raise SystemExit(f"results: compile {part} {g}: {r.stderr.strip()}")
                info = json.loads(r.stdout)
                cycle = info["cycle_time_s"]
                print(f"[{time.time() - t0:6.0f} s] verify {stem} {model} {g} ({cycle:.0f} s cycle)", flush=True)
                rows.append({"part": doc["part"], "model": model, "goal": g, "cycle": cycle,
                             "certificate": info.get("certificate"), "compile_s": t_compile,
                             "verify": verified(part, plan, info, engines[0]),
                             "also": {e: verified(part, plan, info, e) for e in engines[1:]}})
                if f"{stem}:{g}" in args.sweep and model == args.models.split(",")[0]:
                    sweeps.append((doc["part"], model, g, verify(part, plan, args, out, sweep=True,
                                                                 calibration=info.get("calibration_file"),
                                                                 plan_id=info["plan_id"], engine=engines[0])))
    cmd = " ".join(["tools/results.py", "--models", args.models, "--trials", str(args.trials),
                    "--seed", str(args.seed), "--mu", args.mu, "--calib-error", f"{args.calib_error:g}"]
                   + [f"--sweep {s}" for s in args.sweep]
                   + ([f"--engines {args.engines}"] if args.engines else [])
                   + ([f"--rig {os.path.relpath(args.rig, ROOT)}"] if args.rig else [])
                   + (["--certify"] if args.certify else [])
                   + (["--parts"] + [os.path.relpath(p, ROOT) for p in args.parts]
                      if len(args.parts) < len(glob.glob(str(ROOT / "parts/*.json"))) else []))
    meta_path = out / "meta.json"
    if args.reuse:
        # the tables again from the reports of an earlier run (same plans): its command and time
        try:
            meta = json.loads(meta_path.read_text())
        except (OSError, ValueError) as exc:
            raise SystemExit(f"results: --reuse: {meta_path}: {exc}") from None
        if meta.get("cmd") != cmd:
            raise SystemExit(f"results: --reuse: {meta_path} is of `{meta.get('cmd')}`, not `{cmd}`")
    else:
        meta = {"cmd": cmd, "date": time.strftime("%Y-%m-%d"), "seconds": round(time.time() - t0)}
        meta_path.write_text(json.dumps(meta) + "\n")
    lines = [f"Measured with `.venv/bin/python {meta['cmd']}` ({meta['date']}, "
             f"{meta['seconds']} s on this machine's 2 cores).",
             "", "Goals with a homing plan (unknown start) per model:", "",
             "| part | model | goals with a plan | of |", "|---|---|---|---|"]
    for name, model, k, n, sym in counts:
        lines.append(f"| {name} | {model}{' (modulo symmetry)' if sym else ''} | {k} | {n} |")
    if summaries:
        lines += ["", "Calibrated against the thesis' model (goals reached from an unknown start), and "
                  "the calibration table: the share of its sampled openings (all states, both "
                  "directions) that are certain, uncertain (several outcomes, no failure) or unusable "
                  "(some trial failed; the failures seen there, by how many openings saw them):", "",
                  "| part | goals, calibrated | goals, thesis' model | of | simulated tilts | certain | uncertain | unusable | failures at unusable openings |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for name, k, kt, n, sym, cs in summaries:
            if cs is None:
                lines.append(f"| {name}{' (modulo symmetry)' if sym else ''} | {k} | {kt} | {n} | — | — | — | — | — |")
                continue
            pts = cs["points"] or 1
            fails = ", ".join(f"{k2.replace('_', ' ')} {v}" for k2, v in
                              sorted(cs["failures"].items(), key=lambda kv: -kv[1])) or "—"
            lines.append(f"| {name}{' (modulo symmetry)' if sym else ''} | {k} | {kt} | {n} | "
                         f"{cs['simulations']} | {pct(cs['certain'] / pts)} | {pct(cs['uncertain'] / pts)} | "
                         f"{pct(cs['unusable'] / pts)} | {fails} |")
    lines += ["", f"Every plan, {args.trials} trials each, μ ∈ [{args.mu.replace('..', ', ')}], e ∈ [0, 0.3], "
              f"±{args.calib_error:g}° per servo (uniform), random start state and position along the palm"
              + (f"; the engine {engines[0]}, and the success on {', '.join(engines[1:])} (the same trials)"
                 if args.engines else "") + ":", ""]
    lines += table(rows, engines[1:], args.certify)
    if args.certify:
        import statistics
        lines += ["", "Calibrated plans certified, per part, and their cycle:", "",
                  "| part | certified | of the candidates | median cycle (s) | shortest | longest |",
                  "|---|---|---|---|---|---|"]
        for name in dict.fromkeys(r["part"] for r in rows if r["model"] == "calibrated"):
            mine = [r for r in rows if r["part"] == name and r["model"] == "calibrated"]
            cycles = sorted(r["cycle"] for r in mine if r.get("verify") is not None)
            lines.append(f"| {name} | {len(cycles)} | {len(mine)} | "
                         + (f"{statistics.median(cycles):.1f} | {cycles[0]:.1f} | {cycles[-1]:.1f} |"
                            if cycles else "— | — | — |"))
    for name, model, g, doc in sweeps:
        lines += ["", f"Calibration sweep, {name} {model} plan to {g} "
                  f"({doc['runs'][0]['trials']} trials per row, each servo off by exactly ±m):", "",
                  "| servo error m | success | Wilson 95 % | of the trials with μ ≥ tan m | with μ < tan m |",
                  "|---|---|---|---|---|"]
        for r in doc["runs"]:
            lo, hi = r["wilson95"]
            lines.append(f"| {r['calib_error_deg']:g}° | {r['success']}/{r['trials']} "
                         f"({pct(r['success_rate'])}) | {pct(lo)}–{pct(hi)} | "
                         + " | ".join(friction_split(r)) + " |")
        lines += ["", "Below μ = tan m a part slides on a palm that should be level and is tilted "
                  "by m away from the hinge, whatever the plan (docs/calibration.md, \"Limits\")."]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.doc:
        BEGIN, END = f"<!-- results:{args.section}:begin -->", f"<!-- results:{args.section}:end -->"
        doc_path = Path(args.doc)
        old = doc_path.read_text() if doc_path.exists() else f"{BEGIN}\n{END}\n"
        if BEGIN not in old or END not in old:
            raise SystemExit(f"results: {args.doc}: no {BEGIN} … {END} section")
        head, rest = old.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        doc_path.write_text(head + BEGIN + "\n" + text + END + tail)
    return 0


if __name__ == "__main__":
    sys.exit(main())
