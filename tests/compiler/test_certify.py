"""The sequential certification rule (plancc.verify.certify) against
independent numbers: the Wilson bound solved by bisection from its
definition, and brute force over the budget."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import NamedTuple

import jsonschema
import pytest
from hypothesis import given, settings, strategies as st

from plancc.verify.certify import CERTIFIED, FAILED, GO_ON, certificate, decision, round_sizes
from plancc.verify.statistics import WILSON_Z

ROOT = Path(__file__).resolve().parents[2]


def wilson_lower_by_bisection(s: int, n: int, z: float = WILSON_Z) -> float:
    """The smallest p with |s/n - p| <= z sqrt(p (1 - p) / n), by bisection
    on [0, s/n] (the definition of the score interval)."""
    ph = s / n
    if s == 0:
        return 0.0
    lo, hi = 0.0, ph
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if abs(ph - mid) <= z * math.sqrt(mid * (1 - mid) / n):
            hi = mid
        else:
            lo = mid
    return hi


def test_no_failure_certifies_from_381_trials():
    # n / (n + z^2) >= 0.99  <=>  n >= 99 z^2 = 380.3
    assert decision(380, 380, max_trials=2000) == GO_ON
    assert decision(381, 381, max_trials=2000) == CERTIFIED
    assert wilson_lower_by_bisection(381, 381) >= 0.99 > wilson_lower_by_bisection(380, 380)


def test_too_many_failures_stop_at_once():
    # 16 failures in 100: even 984 of 1000 has a lower bound under 0.99
    assert wilson_lower_by_bisection(984, 1000) < 0.99
    assert decision(84, 100) == FAILED
    # 1 failure in 100 can still be certified within 1000 (999 of 1000)
    assert wilson_lower_by_bisection(999, 1000) >= 0.99
    assert decision(99, 100) == GO_ON


def test_budget_spent_is_a_failure():
    assert decision(990, 1000) == FAILED
    assert decision(0, 0) == GO_ON


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 400), st.data())
def test_decision_matches_brute_force(n_max, data):
    n = data.draw(st.integers(0, n_max))
    s = data.draw(st.integers(0, n))
    target = data.draw(st.sampled_from([0.9, 0.95, 0.99]))
    got = decision(s, n, n_max, target)
    lower_now = wilson_lower_by_bisection(s, n) if n else 0.0
    if n and lower_now >= target - 1e-9 and abs(lower_now - target) > 1e-6:
        assert got == CERTIFIED
    elif abs(lower_now - target) > 1e-6:
        # can any continuation reach the target? brute force over the successes to come
        reachable = any(wilson_lower_by_bisection(s + k, n + k) >= target + 1e-6
                        for k in range(1, n_max - n + 1)) if n < n_max else False
        if reachable:
            assert got == GO_ON
        elif n_max - n > 0 and wilson_lower_by_bisection(s + n_max - n, n_max) < target - 1e-6:
            assert got == FAILED


def test_round_sizes():
    assert round_sizes(1000, 100) == [100, 200, 300, 400, 500, 600, 700, 800, 900, 1000]
    assert round_sizes(250, 100) == [100, 200, 250]
    with pytest.raises(ValueError):
        round_sizes(0, 100)


def test_certificate_record():
    c = certificate(400, 400, mu=(0.1, 0.2), restitution=(0.0, 0.3), calib_error_deg=5.0,
                    starts="rest states", engine="native", seed=7)
    assert c.certified and c.trials == 400 and c.successes == 400
    assert c.lower == pytest.approx(wilson_lower_by_bisection(400, 400), abs=1e-9)
    assert c.as_json()["mu"] == [0.1, 0.2]
    c = certificate(95, 100, mu=(0.1, 0.2), restitution=(0.0, 0.3), calib_error_deg=5.0,
                    starts="rest states", engine="native", seed=7)
    assert not c.certified and c.lower < 0.99


# ---------------------------------------------------------------- certify() with a fake engine

class _Outcome(NamedTuple):
    kind: str
    state: object
    t_end: float
    trace: object


class FakeEngine:
    """Ends at the goal unless mu is above `mu_fail` (then it falls off)."""

    name = "fake"

    def __init__(self, goal, mu_fail):
        from plancc.sim import Physics

        self.Physics = Physics
        self.goal, self.mu_fail, self.calls = goal, mu_fail, 0

    def simulate(self, geom, rig, samples, start, physics, *, record=False, record_every=0.02):
        self.calls += 1
        if physics.mu > self.mu_fail:
            return _Outcome("fell_off", None, 1.0, None)
        return _Outcome("rest", self.goal, 1.0, None)


def _house_setup():
    from plancc.api import load_part_and_rig, load_plan
    from plancc.plan.replay import start_set
    from plancc.verify.trials import make_setup

    part, rig = load_part_and_rig(ROOT / "parts/house.json")
    plan, _ = load_plan(ROOT / "tests/vectors/house-homing-a-left.bin")
    return plan, make_setup(plan, part.geometry, rig), start_set(plan, part.geometry)


@pytest.mark.parametrize("mu_fail, trials, ok", [(1.0, 400, True), (0.19, 100, False), (0.1995, None, None)])
def test_certify_stops_when_the_bound_decides(mu_fail, trials, ok):
    from plancc.verify.certify import certify

    plan, setup, starts = _house_setup()
    eng = FakeEngine(plan.goal, mu_fail)
    seen = []
    cert, params, results = certify(setup, starts, (0.1, 0.2), (0.0, 0.3), 5.0, eng, seed=3, jobs=1,
                                    progress=seen.append)
    assert cert.trials == len(results) == len(params) == eng.calls
    assert seen == list(range(1, cert.trials + 1))
    assert cert.successes == sum(p.mu <= mu_fail for p in params)
    assert cert.engine == "fake" and cert.seed == 3
    if trials is not None:
        assert (cert.trials, cert.certified) == (trials, ok)
    else:
        # about 1 failure in 200: the bound is decided somewhere in the budget
        assert cert.trials % 100 == 0 and cert.trials <= 1000
        assert decision(cert.successes, cert.trials) != GO_ON


# ---------------------------------------------------------------- the CLI: --starts, --certify

VECTORS = ROOT / "tests/vectors"
SCHEMA = json.loads((ROOT / "compiler/plancc/formats/schemas/verify-report.schema.json").read_text())


@pytest.fixture
def fake_engine(monkeypatch):
    """plancc verify's engine: FakeEngine for the plan the command reads."""
    from plancc.cli import verify as cli_verify
    from plancc.formats.planfile import read_plan

    made = {}

    def load(engine=None, plan_file=None):
        return made["engine"]

    def arm(plan_file, mu_fail):
        made["engine"] = FakeEngine(read_plan(plan_file).goal, mu_fail)
        return made["engine"]

    monkeypatch.setattr(cli_verify, "load_backend", load)
    return arm


def run_cli(capsys, *argv):
    from plancc.cli.main import main

    code = main(["verify", *[str(a) for a in argv]])
    out, err = capsys.readouterr()
    return code, out, err


def test_verify_starts_drops(capsys, fake_engine):
    plan = VECTORS / "rectangle-homing-a-left.bin"
    eng = fake_engine(plan, 0.18)
    code, out, err = run_cli(capsys, ROOT / "parts/rectangle-3x2.json", plan, "--trials", "30", "--jobs", "1",
                             "--starts", "drops", "--json", "--quiet", "--mu", "0.1..0.2")
    assert code == 0, err
    doc = json.loads(out)
    jsonschema.validate(doc, SCHEMA)
    assert doc["settings"]["starts"] == "drops" and eng.calls == 30
    (run,) = doc["runs"]
    assert list(run["by_start"]) == ["drop"] and run["by_start"]["drop"]["trials"] == 30
    assert {t["start"] for t in run["trial_list"]} == {"drop"}
    assert run["success"] == sum(t["mu"] <= 0.18 for t in run["trial_list"])
    code, out, err = run_cli(capsys, ROOT / "parts/rectangle-3x2.json", plan, "--trials", "10", "--jobs", "1",
                             "--starts", "both", "--json", "--quiet")
    doc = json.loads(out)
    starts = [t["start"] for t in doc["runs"][0]["trial_list"]]
    assert starts[0::2] == ["drop"] * 5 and "drop" not in starts[1::2]


def test_verify_drops_need_a_homing_plan(capsys, fake_engine):
    plan = VECTORS / "house-known-a-to-e.bin"
    fake_engine(plan, 1.0)
    code, out, err = run_cli(capsys, ROOT / "parts/house.json", plan, "--starts", "drops", "--quiet")
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "--starts rests" in err and "Traceback" not in err


def test_verify_certify(capsys, fake_engine):
    plan = VECTORS / "rectangle-homing-a-left.bin"
    eng = fake_engine(plan, 1.0)
    code, out, err = run_cli(capsys, ROOT / "parts/rectangle-3x2.json", plan, "--certify", "--jobs", "1",
                             "--json", "--quiet", "--mu", "0.1..0.2", "--starts", "both")
    assert code == 0, err
    doc = json.loads(out)
    jsonschema.validate(doc, SCHEMA)
    c = doc["certificate"]
    assert (c["trials"], c["successes"], c["certified"]) == (400, 400, True) and eng.calls == 400
    assert c["mu"] == [0.1, 0.2] and c["starts"] == "both" and c["engine"] == "fake"
    assert doc["settings"]["trials"] == 400 and doc["runs"][0]["trials"] == 400
    fake_engine(plan, 0.15)
    code, out, err = run_cli(capsys, ROOT / "parts/rectangle-3x2.json", plan, "--certify", "--jobs", "1",
                             "--quiet", "--mu", "0.1..0.2")
    assert code == 0, err
    assert "NOT certified" in out and "after" in out and "/100 successes" in out


def test_verify_certify_refuses_the_sweep(capsys, fake_engine):
    plan = VECTORS / "rectangle-homing-a-left.bin"
    fake_engine(plan, 1.0)
    code, out, err = run_cli(capsys, ROOT / "parts/rectangle-3x2.json", plan, "--certify", "--calib-sweep")
    assert code == 2 and "--calib-sweep" in err and len(err.strip().splitlines()) == 1


# ---------------------------------------------------------------- plancc compile: certification

@pytest.fixture
def compile_engine(monkeypatch, tmp_path):
    """The engine plancc compile's certification runs on: a FakeEngine with
    goal and mu_fail set by the test; an empty cache of its own."""
    import plancc.sim.engine as engine_mod

    monkeypatch.setenv("PLANCC_CACHE_DIR", str(tmp_path / "cache"))
    made = {}
    real = engine_mod.engine_named

    def named(name=None):
        return made.get("engine") or real(name)

    monkeypatch.setattr(engine_mod, "engine_named", named)

    def arm(goal, mu_fail):
        from plancc.model.states import State

        made["engine"] = FakeEngine(State(*goal), mu_fail)
        made["engine"].name = "pymunk"   # a name the plan header can store
        return made["engine"]

    return arm


def compile_cli(capsys, *argv):
    from plancc.cli.main import main

    code = main(["compile", *[str(a) for a in argv]])
    out, err = capsys.readouterr()
    return code, out, err


HOUSE_THESIS = [ROOT / "parts/house.json", "--model", "thesis", "--goal", "a:left", "--jobs", "1", "--quiet"]


def test_compile_certifies_and_caches_the_certificate(capsys, compile_engine, tmp_path):
    eng = compile_engine((0, "left"), 1.0)
    out_file = tmp_path / "p.bin"
    code, out, err = compile_cli(capsys, *HOUSE_THESIS, "--certify", "-o", out_file, "--json")
    assert code == 0, err
    c = json.loads(out)["certificate"]
    assert (c["certified"], c["trials"], c["successes"], c["starts"]) == (True, 400, 400, "both")
    assert c["mu"] == [0.1, 0.2] and c["restitution"] == [0.0, 0.3] and c["calib_error_deg"] == 5.0
    assert out_file.exists() and eng.calls == 400
    from plancc.formats.planfile import read_plan

    stored = read_plan(out_file).certificate        # in the plan's header too
    assert (stored.trials, stored.successes, stored.engine, stored.seed) == (400, 400, "pymunk", 0)
    assert stored.wilson_lower == pytest.approx(c["lower"], abs=1e-4)
    # warm: the same plan, uncertainty, engine and seed: the cached certificate, no trial
    code, out, err = compile_cli(capsys, *HOUSE_THESIS, "--certify", "-o", out_file)
    assert code == 0 and eng.calls == 400
    assert "certified: 400/400 successes" in out
    # another seed is another certification
    code, out, err = compile_cli(capsys, *HOUSE_THESIS, "--certify", "--certify-seed", "1", "-o", out_file)
    assert code == 0 and eng.calls == 800


def test_compile_does_not_write_an_uncertified_plan(capsys, compile_engine, tmp_path):
    eng = compile_engine((0, "left"), 0.17)
    out_file = tmp_path / "p.bin"
    code, out, err = compile_cli(capsys, *HOUSE_THESIS, "--certify", "-o", out_file)
    assert code == 3 and not out_file.exists() and out == ""
    (line,) = err.strip().splitlines()
    assert "not certified" in line and "--uncertified" in line and "/100 successes" in line
    assert eng.calls == 100
    code, out, err = compile_cli(capsys, *HOUSE_THESIS, "--uncertified", "-o", out_file, "--json")
    assert code == 0 and out_file.exists() and json.loads(out)["certificate"] is None and eng.calls == 100
    code, out, err = compile_cli(capsys, *HOUSE_THESIS, "--uncertified", "--certify")
    assert code == 2 and "exclude each other" in err


def test_compile_all_goals_lists_candidates_unless_asked_to_certify(capsys, compile_engine):
    eng = compile_engine((0, "left"), 1.0)
    code, out, err = compile_cli(capsys, ROOT / "parts/house.json", "--model", "thesis", "--all-goals", "--quiet")
    assert code == 0 and eng.calls == 0 and "not certified" in out


# ---------------------------------------------------------------- the measured rig is the declared uncertainty

def test_compile_takes_the_uncertainty_from_the_measured_rig(tmp_path):
    from plancc.cli.compile import uncertainty_of
    from plancc.model.rig import THESIS_RIG
    from plancc.cli.main import _build_parser as build_parser

    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"mu_range": [0.12, 0.18], "restitution_range": [0.05, 0.25],
                               "calib_error_deg": 3.0}))
    parser = build_parser()
    args = parser.parse_args(["compile", str(ROOT / "parts/house.json"), "--rig", str(rig)])
    u = uncertainty_of(args, 0.2, THESIS_RIG)
    assert (u.mu, u.restitution, u.calib_error_deg) == ((0.12, 0.18), (0.05, 0.25), 3.0)
    # options still win
    args = parser.parse_args(["compile", str(ROOT / "parts/house.json"), "--rig", str(rig),
                              "--mu-range", "0.1..0.2", "--calib-error", "5"])
    u = uncertainty_of(args, 0.2, THESIS_RIG)
    assert (u.mu, u.restitution, u.calib_error_deg) == ((0.1, 0.2), (0.05, 0.25), 5.0)
    # no rig file: the defaults
    u = uncertainty_of(parser.parse_args(["compile", str(ROOT / "parts/house.json")]), 0.2, THESIS_RIG)
    assert (u.mu, u.restitution, u.calib_error_deg) == ((0.1, 0.2), (0.0, 0.3), 5.0)


def test_calibration_speeds_follow_the_rig():
    """The calibration's speeds: the thesis rig's defaults, scaled to the rig
    by dynamic similarity and capped at its top speed; a given speed above
    the rig's refused."""
    from dataclasses import replace

    from plancc import api
    from plancc.cli.compile import uncertainty_of
    from plancc.cli.main import _build_parser as build_parser
    from plancc.errors import ArgumentError
    from plancc.model.rig import THESIS_RIG

    house = str(ROOT / "parts/house.json")
    parser = build_parser()
    # the thesis rig: the old defaults, so its cached tables keep their keys
    u = uncertainty_of(parser.parse_args(["compile", house]), 0.2, THESIS_RIG)
    assert (u.omega, u.accel, u.dwell, u.slow_omega, u.squeeze_omega) == (0.5, 1.0, 0.5, 0.0, 0.0)
    assert api.time_scale(THESIS_RIG.in_units("mm")) == 1.0
    # a vertical rig (g ten times the air table's): sqrt(10) faster, ten times the acceleration
    vertical = replace(THESIS_RIG, gravity=980.0, omega_max=3.0)
    assert api.time_scale(vertical) == pytest.approx(10 ** -0.5)
    u = uncertainty_of(parser.parse_args(["compile", house]), 0.2, vertical)
    assert (u.omega, u.accel, u.dwell) == (1.581, 10.0, 0.158)
    assert api.plan_options("calibrated", rig=vertical).settle == 0.632
    # ... capped at the rig's top speed
    u = uncertainty_of(parser.parse_args(["compile", house]), 0.2, replace(vertical, omega_max=1.0))
    assert u.omega == 1.0
    u = uncertainty_of(parser.parse_args(["compile", house, "--calib-speed", "2", "--calib-slow", "0.5",
                                          "--calib-accel", "8", "--calib-squeeze", "1"]), 0.2, vertical)
    assert (u.omega, u.slow_omega, u.accel, u.squeeze_omega, u.squeeze_speed) == (2.0, 0.5, 8.0, 1.0, 1.0)
    with pytest.raises(ArgumentError, match="omega_max_rad_s 0.5"):
        uncertainty_of(parser.parse_args(["compile", house, "--calib-speed", "2"]), 0.2, THESIS_RIG)
