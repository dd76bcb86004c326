"""The native trial engine (plancc.sim.native, compiler/native): the trials
of plancc.sim.runner.simulate with the same interface, bad batches as one
ValueError line (never a crash), batches, the engine switch and its
fallback, and the calibration cache key of each engine. The agreement with
pymunk over 2 240 trials is tests/compiler/test_native_agreement.py."""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from plancc.api import load_part_and_rig
from plancc.calibration.cache import cache_key, engine_of
from plancc.calibration.uncertainty import Uncertainty
from plancc.model.geometry import part_geometry
from plancc.model.states import LEFT, RIGHT, State
from plancc.sim import Outcome, Physics, engine, hold_samples, native, simulate, tilt_samples
from plancc.sim.placement import start_pose

ROOT = Path(__file__).resolve().parents[2]
PI = math.pi
needs_native = pytest.mark.skipif(not native.available(), reason=f"native engine not built: {native.MISSING}")


@pytest.fixture(scope="module")
def house():
    part, rig = load_part_and_rig(ROOT / "parts/house.json")
    return part.geometry, rig


def level(palm, seconds=0.3):
    return hold_samples(PI, PI / 2, seconds) if palm == LEFT else hold_samples(PI / 2, 0.0, seconds)


# ---------------------------------------------------------------- same trials as pymunk

@needs_native
@pytest.mark.parametrize("phi_deg,edge", [(40, 0), (60, 1), (80, 2), (100, 3), (120, 4), (100, 0)])
def test_single_tilts_end_as_in_pymunk(house, phi_deg, edge):
    geom, rig = house
    s = tilt_samples(rig, math.radians(phi_deg), "cw")
    ph = Physics(mu=0.2, restitution=0.1, start_pos=0.5)
    a = simulate(geom, rig, s, State(edge, LEFT), ph)
    b = native.simulate(geom, rig, s, State(edge, LEFT), ph)
    assert isinstance(b, Outcome)
    assert (b.kind, b.state) == (a.kind, a.state)
    assert b.t_end == pytest.approx(a.t_end, abs=0.05)


@needs_native
def test_trace_rows_as_in_pymunk(house):
    """Rows (t, psi_left, psi_right, x, y, theta) at the same times, the same
    palm angles (commanded + calib_error), the same start pose; the part's
    path close to pymunk's."""
    geom, rig = house
    s = tilt_samples(rig, math.radians(100), "cw")
    err = (math.radians(3.0), math.radians(-2.0))
    ph = Physics(mu=0.3, restitution=0.0, calib_error=err, start_pos=0.2)
    a = simulate(geom, rig, s, State(0, LEFT), ph, record=True, record_every=0.05)
    b = native.simulate(geom, rig, s, State(0, LEFT), ph, record=True, record_every=0.05)
    assert (b.kind, b.state) == (a.kind, a.state) == ("rest", State(1, RIGHT))
    n = min(len(a.trace), len(b.trace))
    assert b.trace.shape[1] == 6 and abs(len(a.trace) - len(b.trace)) <= 1
    assert np.allclose(b.trace[:n, 0], a.trace[:n, 0], atol=1e-12)
    assert np.allclose(b.trace[:n, 1:3], a.trace[:n, 1:3], atol=1e-12)
    x, y, th = start_pose(geom, rig, State(0, LEFT), PI + err[0], s[0, 4] + err[1], 0.2)
    assert np.allclose(b.trace[0, 3:6], (x, y, th), atol=1e-9)
    assert np.allclose(b.trace[-1, 3:5], a.trace[-1, 3:5], atol=0.05)   # cm, the house is 4.8 cm
    assert b.trace[-1, 0] == pytest.approx(b.t_end)


@needs_native
@pytest.mark.parametrize("palm", [LEFT, RIGHT])
@pytest.mark.parametrize("edge", range(5))
def test_rest_on_level_palm(house, palm, edge):
    geom, rig = house
    out = native.simulate(geom, rig, level(palm), State(edge, palm),
                          Physics(mu=0.3, restitution=0.0, settle_time=1.0))
    assert out.kind == "rest" and out.state == State(edge, palm)
    assert out.t_end < 0.3 + 0.5


@needs_native
def test_fell_off_moving_jammed_and_the_gap(house):
    geom, rig = house
    off = native.simulate(geom, rig, hold_samples(PI / 2 - 0.44, -0.44, 4.0), State(0, RIGHT),
                          Physics(mu=0.2, restitution=0.0, start_pos=0.9))
    assert off.kind == "fell_off" and off.t_end < 4.0
    moving = native.simulate(geom, rig, hold_samples(PI / 2 - 0.44, -0.44, 0.2), State(0, RIGHT),
                             Physics(mu=0.2, restitution=0.0, start_pos=0.1, settle_time=0.1))
    assert moving.kind == "moving" and moving.t_end == pytest.approx(0.3)
    jammed = native.simulate(geom, rig, hold_samples(PI / 2 + 0.5, PI / 2 - 0.5, 1.5), State(0, LEFT),
                             Physics(mu=0.3, restitution=0.0, start_pos=0.3))
    assert jammed.kind == "jammed" and jammed.state is None
    wide = replace(rig, hinge_gap=10.0)
    gap = native.simulate(geom, wide, hold_samples(PI / 2 + 0.7, PI / 2 - 0.7, 3.0), State(0, LEFT),
                          Physics(mu=0.2, restitution=0.0, start_pos=0.2), record=True)
    assert gap.kind == "fell_off" and gap.trace[-1, 4] < 0.0


@needs_native
def test_deterministic_and_a_batch_is_its_trials(house):
    geom, rig = house
    s = tilt_samples(rig, math.radians(80), "cw")
    trials = [(State(e, LEFT), Physics(mu=0.1 + 0.02 * e, restitution=0.05 * e, start_pos=0.1 * e))
              for e in range(5)]
    batch = native.simulate_batch(geom, rig, s, trials, record=True)
    for (st, ph), got in zip(trials, batch):
        one = native.simulate(geom, rig, s, st, ph, record=True)
        assert (one.kind, one.state, one.t_end) == (got.kind, got.state, got.t_end)
        assert np.array_equal(one.trace, got.trace)


@needs_native
def test_a_start_that_does_not_fit_is_a_value_error_as_in_pymunk(house):
    geom, rig = house
    narrow = hold_samples(PI, PI - 0.2, 1.0)     # a cone far too narrow for the house
    ph = Physics(mu=0.2, restitution=0.0)
    with pytest.raises(ValueError, match="does not fit on the left palm") as ref:
        simulate(geom, rig, narrow, State(0, LEFT), ph)
    with pytest.raises(ValueError, match="does not fit on the left palm") as got:
        native.simulate(geom, rig, narrow, State(0, LEFT), ph)
    assert str(got.value).split("(")[0] == str(ref.value).split("(")[0]
    # in a batch: an error in its place, the other trials run (a servo error narrows one cone)
    cone = hold_samples(PI, PI - 0.3, 1.0)
    out = native.simulate_batch(geom, rig, cone, [(State(0, LEFT), replace(ph, calib_error=(0.0, 0.15))),
                                                  (State(0, LEFT), ph)])
    assert isinstance(out[0], ValueError) and isinstance(out[1], Outcome)


@needs_native
def test_a_failed_check_inside_chipmunk_runs_the_trial_again_on_pymunk(house, monkeypatch):
    if not native.catches_chipmunk_checks():
        pytest.skip("a Chipmunk compiled with NDEBUG: no debug checks to catch")
    msg = native.failed_check_message()
    assert "Mass must be positive" in msg and "\n" not in msg
    geom, rig = house
    ok = native.run_batch(native.batch_text(geom, rig, level(LEFT), [(State(0, LEFT), Physics(0.2, 0.1))]))
    # the first of two trials fails a check: it runs again on pymunk, the second is the engine's
    monkeypatch.setattr(native, "run_batch", lambda text: [{"kind": "failed", "error": msg}] + ok)
    monkeypatch.setattr(native, "FALLBACKS", [])
    out = native.simulate_batch(geom, rig, level(LEFT), [(State(1, LEFT), Physics(0.2, 0.1)),
                                                         (State(0, LEFT), Physics(0.2, 0.1))])
    ref = simulate(geom, rig, level(LEFT), State(1, LEFT), Physics(0.2, 0.1))
    assert (out[0].kind, out[0].state, out[0].t_end) == (ref.kind, ref.state, ref.t_end)
    assert out[1].state == State(0, LEFT)
    assert len(native.FALLBACKS) == 1 and "Chipmunk check failed" in native.FALLBACKS[0]


# ---------------------------------------------------------------- bad batches

def one_line_value_error(call, *match):
    with pytest.raises(ValueError) as e:
        call()
    text = str(e.value)
    assert "\n" not in text and text
    for m in match:
        assert m in text, text
    return text


@needs_native
def test_nan_and_infinity_are_refused_by_name(house):
    geom, rig = house
    s = tilt_samples(rig, 1.5, "cw")
    ph = Physics(mu=0.2, restitution=0.1)
    bad = s.copy()
    bad[7, 3] = np.nan
    one_line_value_error(lambda: native.simulate(geom, rig, bad, State(0, LEFT), ph), "samples[7][3]", "NaN")
    bad[7, 3] = np.inf
    one_line_value_error(lambda: native.simulate(geom, rig, bad, State(0, LEFT), ph), "samples[7][3]", "Infinity")
    for field, p in (("mu", replace(ph, mu=math.nan)), ("restitution", replace(ph, restitution=math.inf)),
                     ("calib_error[1]", replace(ph, calib_error=(0.0, math.nan))),
                     ("start_pos", replace(ph, start_pos=-math.inf)), ("dt", replace(ph, dt=math.nan)),
                     ("settle_time", replace(ph, settle_time=math.nan))):
        one_line_value_error(lambda: native.simulate(geom, rig, s, State(0, LEFT), p), f"trials[0].{field}")
    nan_rig = replace(rig, gravity=math.nan)
    one_line_value_error(lambda: native.simulate(geom, nan_rig, s, State(0, LEFT), ph), "rig.gravity")


@needs_native
def test_an_empty_or_bad_trajectory_is_refused(house):
    geom, rig = house
    ph = Physics(mu=0.2, restitution=0.1)
    one_line_value_error(lambda: native.simulate(geom, rig, np.zeros((0, 5)), State(0, LEFT), ph),
                         "samples", "empty")
    one_line_value_error(lambda: native.simulate(geom, rig, np.zeros((3, 4)), State(0, LEFT), ph), "samples")
    back = tilt_samples(rig, 1.5, "cw")[::-1].copy()
    one_line_value_error(lambda: native.simulate(geom, rig, back, State(0, LEFT), ph), "time goes back")
    one_line_value_error(lambda: native.simulate(geom, rig, level(LEFT), State(0, LEFT), replace(ph, dt=1e-9)),
                         "more than", "steps")


@needs_native
@pytest.mark.parametrize("hull,why", [
    ([[0, 0], [1, 0], [2, 0]], "convex"),                 # collinear: no area
    ([[0, 0], [1, 0]], "too short"),                      # two vertices
    ([[0, 0], [0, 1], [1, 0]], "convex"),                 # clockwise
    ([[0, 0], [1, 0], [1, 0], [0, 1]], "coincide"),       # a repeated vertex
    ([[0, 0], [2, 0], [1, 1], [2, 2], [0, 2]], "convex"),  # not convex
    ([[0, 0], [1, 0], [0, 1], [-1, 0], [0, -1], [1, 0.1]], "convex"),
])
def test_a_degenerate_part_is_refused(house, hull, why):
    _, rig = house
    geom = part_geometry(np.array([[-2, 0], [2, 0], [2, 4], [0, 6], [-2, 4]], dtype=float))
    bad = replace(geom, hull=np.array(hull, dtype=float))
    one_line_value_error(lambda: native.simulate(bad, rig, level(LEFT), State(0, LEFT),
                                                 Physics(mu=0.2, restitution=0.1)), "part.hull", why)


@needs_native
def test_no_mass_or_a_bad_start_is_refused(house):
    geom, rig = house
    ph = Physics(mu=0.2, restitution=0.1)
    one_line_value_error(lambda: native.simulate(replace(geom, rho=0.0), rig, level(LEFT), State(0, LEFT), ph),
                         "part.rho")
    one_line_value_error(lambda: native.simulate(geom, rig, level(LEFT), State(5, LEFT), ph), "start.edge")
    one_line_value_error(lambda: native.simulate(geom, rig, level(LEFT), State(0, "up"), ph), "start.palm")
    one_line_value_error(lambda: native.simulate(geom, rig, level(LEFT), State(0, LEFT), ph, record=True,
                                                 record_every=0.0), "record_every")


@needs_native
@pytest.mark.parametrize("text,why", [
    ("", "not JSON"), ("{", "not JSON"), ("[1, 2]", "object"), ('{"format": "x"}', "format"),
    ("NaN", "not JSON"), ("\x00\xff\n{", "not JSON"),
])
def test_raw_batches_that_are_not_batches(text, why):
    one_line_value_error(lambda: native.run_batch(text), why)


@needs_native
def test_raw_batch_fields(house):
    """The engine checks the JSON itself: a field missing or mistyped, a
    number too large for a double."""
    geom, rig = house
    good = json.loads(native.batch_text(geom, rig, level(LEFT), [(State(0, LEFT), Physics(0.2, 0.1))]))
    assert native.run_batch(json.dumps(good))[0]["kind"] == "rest"
    for path, value, why in ((("trials", 0, "mu"), "0.2", "must be a number"),
                             (("trials", 0, "iterations"), 40.5, "integer"),
                             (("rig", "hinge_gap"), 1e3, "smaller than palm_length"),
                             (("model", "check_every"), 0, "check_every"),
                             (("part", "cg"), [1.0], "[x, y]"),
                             (("record",), 1, "true or false")):
        doc = json.loads(json.dumps(good))
        node = doc
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value
        one_line_value_error(lambda: native.run_batch(json.dumps(doc)), why)
    doc = json.loads(json.dumps(good))
    del doc["trials"][0]["dt"]
    one_line_value_error(lambda: native.run_batch(json.dumps(doc)), 'missing "dt"')
    text = json.dumps(good).replace('"mu": 0.2', '"mu": 1e999')
    one_line_value_error(lambda: native.run_batch(text), "number overflow")


# ---------------------------------------------------------------- the switch and the cache key

def test_engine_switch():
    assert engine.engine_named("pymunk").simulate is simulate
    assert "pymunk" in engine.available_engines()
    with pytest.raises(ValueError, match="unknown engine"):
        engine.engine_named("bullet")
    eng = engine.engine_named(None)
    assert eng.name == engine.default_engine()
    assert eng.Physics is Physics
    if native.available():
        assert eng.name == "native" and eng.simulate is native.simulate


def test_without_the_extension_native_falls_back_to_pymunk_in_one_line(monkeypatch, capsys):
    monkeypatch.setattr(native, "_engine", None)
    monkeypatch.setattr(native, "MISSING", "ImportError: no module named plancc.sim._engine")
    monkeypatch.setattr(engine, "_warned", [])
    assert engine.available_engines()[0] == "pymunk" and "native" not in engine.available_engines()
    eng = engine.engine_named("native")
    assert eng.name == "pymunk" and eng.simulate is simulate
    engine.engine_named(None)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "native trial engine is not built" in err and "pymunk" in err


def test_each_engine_has_its_own_cache_key(house):
    import hashlib

    import pymunk

    from plancc.calibration.table import FORMAT
    from plancc.formats.planfile import canonical_description
    from plancc.sim.model import MODEL_VERSION

    geom, rig = house
    rests = [State(0, LEFT), State(1, RIGHT)]
    unc = Uncertainty(mu=(0.1, 0.2), restitution=(0.0, 0.3), calib_error_deg=5.0)
    # pymunk's key is the one it had before the native engine
    text = json.dumps({"format": FORMAT, "part_rig": canonical_description(geom, rig),
                       "rests": [[s.edge, s.palm] for s in sorted(rests)], "uncertainty": unc.as_json(),
                       "engine": f"pymunk {pymunk.version}", "sim": MODEL_VERSION}, sort_keys=True)
    assert cache_key(geom, rig, rests, unc) == hashlib.sha256(text.encode()).hexdigest()[:20]
    assert engine_of(simulate) is None and engine_of(lambda *a, **k: None) is None
    if native.available():
        assert engine_of(native.simulate).startswith("chipmunk-native ")
        assert cache_key(geom, rig, rests, unc, engine_of(native.simulate)) != cache_key(geom, rig, rests, unc)


def test_the_engine_option_of_compile_and_verify(capsys):
    from plancc.cli.main import main

    part = str(ROOT / "parts/house.json")
    assert main(["compile", part, "--model", "thesis", "--engine", "pymunk"]) == 0
    assert main(["compile", part, "--engine", "ode"]) == 2
    assert main(["verify", part, "plan.bin", "--engine", "ode"]) == 2
    assert capsys.readouterr().err.count("invalid choice") == 2


def test_the_model_constants_are_the_python_modules():
    from plancc.sim import classify, placement, runner, world

    m = native.model_constants()
    assert m["check_every"] == runner.CHECK_EVERY and m["rest_hold"] == classify.REST_HOLD
    assert m["palm_thickness"] == world.PALM_THICKNESS and m["slop_rel"] == world.SLOP_REL
    assert m["clearance_rel"] == placement.CLEARANCE_REL and m["load_share"] == classify.LOAD_SHARE
    assert (m["rest_v"], m["flat_angle"]) == (classify.AT_REST.rest_v, classify.AT_REST.flat_angle)


@needs_native
def test_a_calibration_cell_in_one_batch_counts_as_one_call_per_trial(house):
    """plancc.calibration.trials.run_cell hands an engine with `simulate.batch`
    the cell's trials at once: the same counts as one call per trial."""
    from plancc.api import make_uncertainty
    from plancc.calibration.trials import CellContext, run_cell

    geom, rig = house
    unc = replace(make_uncertainty(0.2), trials=6)

    def per_trial(*a, **k):
        return native.simulate(*a, **k)

    task = (State(0, LEFT), "cw", 3, math.radians(70.0), False)
    assert native.simulate.batch is native.simulate_batch
    got = run_cell(CellContext(geom, rig, unc, native.simulate), task)
    ref = run_cell(CellContext(geom, rig, unc, per_trial), task)
    assert got == ref and sum(got[-1].values()) == 6


@needs_native
def test_mutated_batches_run_or_raise_never_crash(house):
    """300 batches with one field replaced by an odd JSON value: each runs,
    or raises ValueError (bad input) or RuntimeError (a failed Chipmunk
    check); a crash would end this test process."""
    geom, rig = house
    base = json.loads(native.batch_text(geom, rig, level(LEFT, 0.1),
                                        [(State(0, LEFT), Physics(0.2, 0.1, settle_time=0.2))], record=True))
    leaves = []

    def walk(node, path):
        items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
        for k, v in items:
            if isinstance(v, (dict, list)) and not (k == "samples" and len(path) == 0):
                walk(v, path + [k])
            leaves.append(path + [k])

    walk(base, [])
    odd = [None, "x", "NaN", -1, 0, 1, 3, 0.5, -0.5, 1e6, -1e6, 1e-300, 1e308, -1e308, True, [], {}, [1.0, 2.0],
           [[0.0, 0.0, 0.0, 0.0, 0.0]]]
    rng = np.random.default_rng(15)
    seen = Counter()
    for _ in range(300):
        doc = json.loads(json.dumps(base))
        path = leaves[rng.integers(len(leaves))]
        node = doc
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = odd[rng.integers(len(odd))]
        try:
            native.run_batch(json.dumps(doc))
            seen["ran"] += 1
        except ValueError as e:
            assert "\n" not in str(e)
            seen["ValueError"] += 1
        except RuntimeError:
            seen["RuntimeError"] += 1
    assert seen["ValueError"] > 100 and seen["ran"] > 10
