"""`plancc verify`'s text report, from its JSON report (docs/cli.md)."""

from __future__ import annotations

from plancc.verify.trials import SWEEP_DEG

REPORT_FORMAT = "plancc-verify-report"
REPORT_VERSION = 1


def _pct(x: float) -> str:
    return f"{100.0 * x:.1f}%"


def _range_text(r) -> str:
    return f"{r[0]:g}" if r[0] == r[1] else f"{r[0]:g}..{r[1]:g}"


def _run_line(run: dict) -> list[str]:
    o = run["outcomes"]
    lo, hi = run["wilson95"]
    wrong = ", ".join(f"{k} {v}" for k, v in run["wrong_states"].items())
    return [
        f"success {run['success']}/{run['trials']} = {_pct(run['success_rate'])}  "
        f"(Wilson 95%: {_pct(lo)} .. {_pct(hi)})",
        f"  wrong state {o['wrong_state']}" + (f" ({wrong})" if wrong else "")
        + f", fell off {o['fell_off']}, jammed {o['jammed']}, still moving {o['moving']}",
    ]


def _divergence_lines(run: dict) -> list[str]:
    lines = []
    for s in run["steps"]:
        if not s["first_divergences"]:
            continue
        tr = "; ".join(f"{t['from']} -> {t['to']} {t['count']} (expected {', '.join(t['expected'])})"
                       for t in s["transitions"][:4])
        more = "; …" if len(s["transitions"]) > 4 else ""
        lines.append(f"  step {s['step']:>2} {s['kind']:<18} {s['first_divergences']:>5} trials: {tr}{more}")
    if not lines:
        return ["every trial stayed in the expected states at every step"]
    head = "first step at which the part left the expected states (state before -> after):"
    tail = []
    if run["diverged_but_succeeded"]:
        tail = [f"  ({run['diverged_but_succeeded']} of these trials still ended in the goal)"]
    return [head] + lines + tail


STARTS_TEXT = {"rests": "start position 0..1",
               "drops": "dropped into the loading V",
               "both": "every other trial dropped into the loading V, the others at positions 0..1"}


def certificate_line(c: dict) -> str:
    """One line of a certification (plancc.verify.certify)."""
    verdict = "certified" if c["certified"] else "NOT certified"
    cmp = ">=" if c["certified"] else "<"
    return (f"  {verdict}: Wilson 95% lower bound {_pct(c['lower'])} {cmp} {_pct(c['target'])} after "
            f"{c['successes']}/{c['trials']} successes ({c['engine']} engine, seed {c['seed']})")


def text_report(doc: dict) -> str:
    s = doc["settings"]
    cal = ("swept: " + ", ".join(f"{m:g}" for m in SWEEP_DEG) + " deg per servo, random sign"
           if s["calib_sweep"] else f"±{s['calib_error_deg']:g} deg per servo (uniform)")
    lines = [
        f"{doc['part']} ({doc['plan_file']}, plan id {doc['plan_id']}): {s['trials']} trials"
        + (" per row" if s["calib_sweep"] else "")
        + f", start {doc['start']}, goal {', '.join(doc['goal_set'])}"
        + (f" (modulo symmetry: {doc['goal_set_source']})" if len(doc["goal_set"]) > 1 else ""),
        f"  mu {_range_text(s['mu'])}, e {_range_text(s['restitution'])}, calibration error {cal}, "
        f"{STARTS_TEXT[s.get('starts', 'rests')]}, seed {s['seed']}, {s['jobs']} job{'s' if s['jobs'] != 1 else ''}",
    ]
    if "ranges_from" in s:
        r = s["ranges_from"]
        lines.append(f"  ranges from: mu {r['mu']}; e {r['restitution']}; calibration error {r['calib_error_deg']}")
    if "expected_from" in s:
        lines.append(f"  expected states from {s['expected_from']}")
    if "certificate" in doc:
        lines.append(certificate_line(doc["certificate"]))
    if not s["calib_sweep"]:
        run = doc["runs"][0]
        lines += _run_line(run)
        if len(run["by_start"]) > 1:
            lines.append("  by start state: " + ", ".join(f"{k} {v['success']}/{v['trials']}"
                                                         for k, v in sorted(run["by_start"].items())))
        lines += _divergence_lines(run)
    else:
        lines += ["", "calibration error per servo (±, random sign) against success "
                      "(thesis Tables 3.1 and 5.2):",
                  f"{'error':>7} {'success':>9} {'ratio':>7} {'Wilson 95%':>16} {'wrong':>6} "
                  f"{'fell off':>8} {'jammed':>6} {'moving':>6} {'1st div step':>12}"]
        for run in doc["runs"]:
            o = run["outcomes"]
            lo, hi = run["wilson95"]
            fd = "-" if run["first_divergence_step"] is None else str(run["first_divergence_step"])
            lines.append(f"{run['calib_error_deg']:>5g}° {run['success']:>4}/{run['trials']:<4} "
                         f"{_pct(run['success_rate']):>7} {_pct(lo) + '..' + _pct(hi):>16} "
                         f"{o['wrong_state']:>6} {o['fell_off']:>8} {o['jammed']:>6} {o['moving']:>6} "
                         f"{fd:>12}")
    return "\n".join(lines) + "\n"
