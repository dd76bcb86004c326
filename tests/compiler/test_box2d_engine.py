"""The Box2D trial engine (plancc.sim.box2d_engine, docs/simulation.md, "The
Box2D engine"): an independent engine for `plancc verify --engine box2d`.
Simple mechanics against numbers worked out by hand, the house's single
tilts against pymunk, bad input as one ValueError line, the engine switch,
and `plancc verify --engine box2d` on a calibrated house plan.

The agreement with pymunk: PLANCC_BOX2D_AGREEMENT=full runs the native
agreement test's whole set (2 240 trials per engine, ~10 min on 2 shared
cores) instead of the default subset, and PLANCC_AGREEMENT_OUT=FILE writes
the table of docs/simulation.md there.
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from plancc.api import load_part_and_rig
from plancc.mechanics.transitions import rest_states
from plancc.model.geometry import part_geometry
from plancc.model.rig import THESIS_RIG
from plancc.model.states import LEFT, RIGHT, State, tilt_direction_from
from plancc.sim import Physics, box2d_engine, box2d_world, engine, hold_samples, simulate, tilt_samples
from plancc.sim.classify import rest_state
from plancc.sim.pool import TrialPool, default_jobs

ROOT = Path(__file__).resolve().parents[2]
PI = math.pi
pytestmark = pytest.mark.skipif(not box2d_engine.available(),
                                reason=f"Box2D not installed: {box2d_engine.missing()}")


@pytest.fixture(scope="module")
def house():
    part, rig = load_part_and_rig(ROOT / "parts/house.json")
    return part.geometry, rig


def level(palm, seconds=0.3):
    return hold_samples(PI, PI / 2, seconds) if palm == LEFT else hold_samples(PI / 2, 0.0, seconds)


# ---------------------------------------------------------------- simple mechanics, by hand

BLOCK = part_geometry(np.array([[-2.0, 0.0], [2.0, 0.0], [2.0, 1.0], [-2.0, 1.0]]))   # cm: never rolls


def slide_down(mu, tilt, seconds=1.0):
    """The block on edge 0 of the right palm tilted up by `tilt` (pushed
    towards the hinge), the left palm 90 deg further, out of the way: how
    far (cm) it moved down the palm in `seconds`, and how much it turned."""
    rig = THESIS_RIG
    out = box2d_engine.simulate(BLOCK, rig, hold_samples(tilt + PI / 2, tilt, seconds), State(0, RIGHT),
                                Physics(mu=mu, restitution=0.0, settle_time=0.0, start_pos=0.6),
                                record=True, record_every=0.01)
    tr = out.trace
    u = np.array([math.cos(tilt), math.sin(tilt)])
    return float(-((tr[-1, 3:5] - tr[0, 3:5]) @ u)), float(np.max(np.abs(tr[:, 5] - tr[0, 5])))


@pytest.mark.parametrize("mu", [0.2, 0.4])
def test_a_block_sticks_below_the_friction_angle_and_slides_above(mu):
    """mu = tan(theta): 0.25 deg below atan(mu) the block stays, 0.25 deg
    above it slides; 2 deg above it slides the distance
    1/2 g (sin d - mu cos d) t^2 of Coulomb friction."""
    theta = math.atan(mu)
    down, turn = slide_down(mu, theta - math.radians(0.25))
    assert abs(down) < 1e-3 and turn < 1e-3           # cm (the block is 4 cm), rad
    down, turn = slide_down(mu, theta + math.radians(0.25))
    assert down > 0.1 and turn < 1e-3
    d = theta + math.radians(2.0)
    down, turn = slide_down(mu, d)
    expect = 0.5 * THESIS_RIG.gravity * (math.sin(d) - mu * math.cos(d)) * 1.0 ** 2
    assert down == pytest.approx(expect, rel=0.03) and turn < 1e-3


def test_a_part_on_an_unstable_edge_rolls_onto_its_stable_edge():
    """An obtuse triangle (0,0), (6,0), (7,1): the CG (13/3, 1/3) projects
    outside the short edge (6,0)-(7,1), so put on it on a level palm it rolls
    over the vertex (6,0) onto the long bottom edge, and rests there."""
    geom = part_geometry(np.array([[0.0, 0.0], [6.0, 0.0], [7.0, 1.0]]))
    edges = {tuple(map(float, geom.hull[i])): i for i in range(geom.n)}
    short, bottom = edges[(6.0, 0.0)], edges[(0.0, 0.0)]
    for palm in (LEFT, RIGHT):
        out = box2d_engine.simulate(geom, THESIS_RIG, level(palm, 0.5), State(short, palm),
                                    Physics(mu=0.5, restitution=0.0))
        assert (out.kind, out.state) == ("rest", State(bottom, palm))


@pytest.mark.parametrize("tip_deg,edge", [(30.0, 0), (46.0, 1)])
def test_a_house_dropped_on_a_vertex_falls_back_or_over(house, tip_deg, edge):
    """The house let go on its right bottom corner (2, 0), turned
    clockwise by tip_deg, 0.05 cm above the level left palm: its CG is
    above that corner at atan(2 / 2.5333) = 38.3 deg, so from 30 deg it falls
    back onto a (edge 0), from 46 deg over onto b (edge 1, the right wall)."""
    geom, rig = house
    assert math.degrees(math.atan2(2.0, geom.cg[1])) == pytest.approx(38.29, abs=0.01)
    w = box2d_world.build_world(geom, rig, 0.5, 0.0)
    k = w.scale
    w.palms[LEFT].transform = ((0.0, 0.0), PI)
    w.palms[RIGHT].transform = ((0.0, 0.0), PI / 2)
    a = -math.radians(tip_deg)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    corner = np.array([-15.0, 0.05])        # where the corner (2, 0) is let go, on the left palm
    cg = corner + rot @ (geom.cg - np.array([2.0, 0.0]))
    w.part.transform = ((k * cg[0], k * cg[1]), a)
    for _ in range(3000):
        w.world.Step(1e-3, 40, box2d_engine.POSITION_ITERATIONS)
    p = w.part.position
    st = rest_state(geom, rig, w.normals, p[0] / k, p[1] / k, w.part.angle, PI, PI / 2, w.palm_loads(1e-3))
    assert st == State(edge, LEFT)


def test_resting_on_each_edge_of_a_level_palm_carries_its_weight(house):
    geom, rig = house
    for palm in (LEFT, RIGHT):
        for e in range(geom.n):
            out = box2d_engine.simulate(geom, rig, level(palm), State(e, palm), Physics(0.2, 0.1))
            assert (out.kind, out.state) == ("rest", State(e, palm))


def test_the_skin_and_the_fan():
    """The model's surfaces are where Box2D's skins end; a hull of more
    vertices than b2_maxPolygonVertices is a fan of pieces covering it."""
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert np.allclose(box2d_world.inset(sq, 0.1), sq * 0.8 + 0.1)
    with pytest.raises(ValueError, match="too small"):
        box2d_world.inset(sq, 0.6)
    ring = np.array([[math.cos(t), math.sin(t)] for t in np.linspace(0, 2 * PI, 24, endpoint=False)])
    pieces = box2d_world.fan(ring, 8)
    assert all(3 <= len(p) <= 8 for p in pieces)
    area = sum(box2d_world.polygon_area(p) for p in pieces)
    assert area == pytest.approx(box2d_world.polygon_area(ring), rel=1e-12)
    assert {tuple(v) for p in pieces for v in p} == {tuple(v) for v in ring}


def test_a_24_gon_has_the_models_mass_and_moment():
    disc = part_geometry(np.array([[3 * math.cos(t), 3 * math.sin(t)]
                                   for t in np.linspace(0, 2 * PI, 24, endpoint=False)]))
    w = box2d_world.build_world(disc, THESIS_RIG, 0.2, 0.1)
    k = w.scale
    assert len(w.part.fixtures) == len(box2d_world.fan(disc.hull, box2d_world.max_vertices())) >= 2
    assert w.part.mass == pytest.approx(1.0)
    assert w.part.inertia == pytest.approx((k * disc.rho) ** 2, rel=1e-6)
    assert tuple(w.part.localCenter) == pytest.approx((0.0, 0.0), abs=1e-9)


def test_friction_and_restitution_of_the_contact_are_the_trials():
    """Box2D mixes sqrt(f_a f_b) and max(e_a, e_b): both bodies carry mu and e."""
    w = box2d_world.build_world(BLOCK, THESIS_RIG, 0.15, 0.25)
    for body in (w.part, w.palms[LEFT], w.palms[RIGHT]):
        for f in body.fixtures:
            assert (f.friction, f.restitution) == pytest.approx((0.15, 0.25))


def test_same_inputs_give_the_same_outcome_and_trace(house):
    geom, rig = house
    s = tilt_samples(rig, math.radians(80), "cw")
    ph = Physics(mu=0.2, restitution=0.1, calib_error=(0.02, -0.03), start_pos=0.3)
    a = box2d_engine.simulate(geom, rig, s, State(1, LEFT), ph, record=True)
    b = box2d_engine.simulate(geom, rig, s, State(1, LEFT), ph, record=True)
    assert (a.kind, a.state, a.t_end) == (b.kind, b.state, b.t_end)
    assert np.array_equal(a.trace, b.trace)
    assert np.allclose(a.trace[:, 1], np.interp(a.trace[:, 0], s[:, 0], s[:, 3]) + 0.02, atol=1e-9)
    assert np.allclose(a.trace[:, 2], np.interp(a.trace[:, 0], s[:, 0], s[:, 4]) - 0.03, atol=1e-9)
    assert a.trace[-1, 0] == pytest.approx(a.t_end)


# ---------------------------------------------------------------- against pymunk

FULL = os.environ.get("PLANCC_BOX2D_AGREEMENT") == "full"
OPENINGS_DEG = tuple(range(35, 166, 10)) if FULL else tuple(range(35, 166, 20))
MU, E, CALIB_DEG, START_POS = (0.1, 0.2), (0.0, 0.3), 5.0, 0.125
# measured on the full set (2026-12-18, docs/simulation.md): 2 224 of 2 240 trials (99.3 %) end
# alike, no (state, direction, opening) differs by more than 2 of its 16 trials
MIN_SAME = 0.95      # of all trials: the same outcome in both engines
TOLERANCE = 0.25     # per (state, direction, opening): the total-variation distance of the outcome shares


def corners() -> list[Physics]:
    d = math.radians(CALIB_DEG)
    signs = [(sl, sr) for sl in (-1, 1) for sr in (-1, 1)] if FULL else [(-1, 1), (1, -1)]
    return [Physics(mu=mu, restitution=e, calib_error=(sl * d, sr * d), start_pos=START_POS)
            for mu in MU for e in E for sl, sr in signs]


def outcome(sim, geom, rig, samples, state, ph) -> str:
    try:
        o = sim(geom, rig, samples, state, ph)
    except ValueError:
        return "no_fit"
    return f"{o.state.edge}:{o.state.palm}" if o.kind == "rest" else o.kind


def run_cell(context, task):
    geom, rig = context
    state, phi_deg = task
    samples = tilt_samples(rig, math.radians(phi_deg), tilt_direction_from(state.palm))
    return state, phi_deg, [(outcome(simulate, geom, rig, samples, state, ph),
                             outcome(box2d_engine.simulate, geom, rig, samples, state, ph)) for ph in corners()]


def distance(pairs) -> float:
    a, b = Counter(x for x, _ in pairs), Counter(y for _, y in pairs)
    return 0.5 * sum(abs(a[k] - b[k]) for k in set(a) | set(b)) / len(pairs)


def test_single_tilts_of_the_house_agree_with_pymunk_on_most_outcomes(house):
    """The native agreement test's set (every rest state, its tilt, openings
    35-165 deg; by default every other opening and 8 of its 16 corners):
    the same outcome in at least MIN_SAME of the trials, and no cell's
    outcome shares further apart than TOLERANCE. Box2D is another engine
    (other contact model, skin, solver), not another build of one: chaotic
    trials and trials near a band's end may end otherwise."""
    geom, rig = house
    tasks = [(s, p) for s in sorted(rest_states(geom)) for p in OPENINGS_DEG]
    cells = {}
    with TrialPool(run_cell, (geom, rig), default_jobs()) as pool:
        for state, phi, pairs in pool.map(tasks, ordered=False):
            cells[(state, phi)] = pairs
    n = sum(len(v) for v in cells.values())
    same = sum(a == b for v in cells.values() for a, b in v)
    summary = f"{n} trials, {same} ({same / n:.1%}) end alike in pymunk and Box2D"
    out = os.environ.get("PLANCC_AGREEMENT_OUT")
    if out:
        names = geom.edge_names
        lines = ["| from \\ opening (deg) | " + " | ".join(str(p) for p in OPENINGS_DEG) + " |",
                 "|---|" + "---|" * len(OPENINGS_DEG)]
        for s in sorted({s for s, _ in cells}):
            row = [("0" if distance(cells[(s, p)]) == 0 else f"{distance(cells[(s, p)]):.2f}") for p in OPENINGS_DEG]
            lines.append(f"| {s.label(names)} ({tilt_direction_from(s.palm)}) | " + " | ".join(row) + " |")
        kinds = Counter(k for v in cells.values() for pair in v for k in pair)
        Path(out).write_text("\n".join(lines) + f"\n\n{summary}\n{dict(kinds)}\n", encoding="utf-8")
        Path(out + ".json").write_text(json.dumps(
            [[s.label(geom.edge_names), p, pairs] for (s, p), pairs in sorted(cells.items())]), encoding="utf-8")
    assert same / n >= MIN_SAME, summary
    bad = {f"{s.label(geom.edge_names)} {p}": distance(v) for (s, p), v in cells.items() if distance(v) > TOLERANCE}
    assert not bad, f"{summary}; cells apart: {bad}"


# ---------------------------------------------------------------- bad input

def one_line_value_error(fn, *words):
    with pytest.raises(ValueError) as ei:
        fn()
    msg = str(ei.value)
    assert "\n" not in msg and msg.startswith("plancc box2d engine: ")
    for w in words:
        assert w in msg, msg


def test_nan_or_out_of_range_physics_is_refused(house):
    geom, rig = house
    ph = Physics(mu=0.2, restitution=0.1)
    run = lambda p: box2d_engine.simulate(geom, rig, level(LEFT), State(0, LEFT), p)  # noqa: E731
    one_line_value_error(lambda: run(replace(ph, mu=float("nan"))), "physics.mu", "finite")
    one_line_value_error(lambda: run(replace(ph, mu=-0.1)), "physics.mu")
    one_line_value_error(lambda: run(replace(ph, restitution=1.5)), "physics.restitution")
    one_line_value_error(lambda: run(replace(ph, calib_error=(0.0, float("inf")))), "calib_error")
    one_line_value_error(lambda: run(replace(ph, dt=0.0)), "physics.dt")
    one_line_value_error(lambda: run(replace(ph, iterations=0)), "physics.iterations")
    one_line_value_error(lambda: run(replace(ph, dt=1e-9)), "more than", "steps")


def test_an_empty_or_bad_trajectory_is_refused(house):
    geom, rig = house
    ph = Physics(mu=0.2, restitution=0.1)
    run = lambda s: box2d_engine.simulate(geom, rig, s, State(0, LEFT), ph)  # noqa: E731
    one_line_value_error(lambda: run(np.zeros((0, 5))), "samples", "empty")
    one_line_value_error(lambda: run(np.zeros((3, 4))), "samples")
    bad = level(LEFT).copy()
    bad[1, 3] = float("nan")
    one_line_value_error(lambda: run(bad), "samples", "finite")
    one_line_value_error(lambda: run(tilt_samples(rig, 1.5, "cw")[::-1].copy()), "time goes back")


@pytest.mark.parametrize("hull,why", [
    ([[0, 0], [1, 0], [2, 0]], "convex"),                  # collinear: no area
    ([[0, 0], [1, 0]], "too short"),                       # two vertices
    ([[0, 0], [0, 1], [1, 0]], "convex"),                  # clockwise
    ([[0, 0], [1, 0], [1, 0], [0, 1]], "coincide"),        # a repeated vertex
    ([[0, 0], [2, 0], [1, 1], [2, 2], [0, 2]], "convex"),  # not convex
])
def test_a_degenerate_part_is_refused(house, hull, why):
    geom, rig = house
    bad = replace(geom, hull=np.array(hull, dtype=float))
    one_line_value_error(lambda: box2d_engine.simulate(bad, rig, level(LEFT), State(0, LEFT),
                                                       Physics(0.2, 0.1)), "part.hull", why)
    one_line_value_error(lambda: box2d_engine.simulate(replace(geom, rho=0.0), rig, level(LEFT), State(0, LEFT),
                                                       Physics(0.2, 0.1)), "part.rho")
    one_line_value_error(lambda: box2d_engine.simulate(geom, rig, level(LEFT), State(7, LEFT),
                                                       Physics(0.2, 0.1)), "start.edge")


# ---------------------------------------------------------------- the switch and the CLI

def test_the_switch_lists_box2d_and_the_calibration_refuses_it(monkeypatch):
    assert engine.available_engines()[-1] == "box2d"
    eng = engine.engine_named("box2d")
    assert eng.name == "box2d" and eng.simulate is box2d_engine.simulate and eng.Physics is Physics
    with pytest.raises(ValueError, match="calibration runs on native or pymunk"):
        engine.calibration_engine("box2d")
    monkeypatch.setattr(box2d_engine, "available", lambda: False)
    monkeypatch.setattr(box2d_engine, "missing", lambda: "ImportError: No module named 'Box2D'")
    assert "box2d" not in engine.available_engines()
    with pytest.raises(ValueError) as ei:
        engine.engine_named("box2d")
    assert "\n" not in str(ei.value) and "pip install Box2D" in str(ei.value)


def test_cli_box2d_missing_or_given_to_compile_is_one_line_exit_2(monkeypatch, capsys, tmp_path):
    from plancc.cli.main import main

    house = str(ROOT / "parts/house.json")
    assert main(["compile", house, "--engine", "box2d", "--model", "thesis", "-o", str(tmp_path / "x.bin")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "calibration runs on native or pymunk" in err
    plan = str(ROOT / "tests/vectors/house-homing-a-left.bin")
    monkeypatch.setattr(box2d_engine, "available", lambda: False)
    assert main(["verify", house, plan, "--engine", "box2d", "--trials", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install Box2D" in err


COARSE = ["--calib-trials", "3", "--calib-coarse", "20", "--calib-step", "5", "--calib-error", "2",
          "--mu-range", "0.15..0.2"]


def test_verify_a_calibrated_house_plan_on_box2d_end_to_end(monkeypatch, capsys, tmp_path):
    """A (coarsely) calibrated house plan, `plancc verify --engine box2d`:
    the report of both trials, in the same format as Chipmunk's."""
    from plancc.cli.main import main

    monkeypatch.setenv("PLANCC_CACHE_DIR", str(tmp_path / "cache"))
    house, plan = str(ROOT / "parts/house.json"), tmp_path / "h.bin"
    assert main(["compile", house, "--goal", "a:right", "-o", str(plan), "--json", "-q"] + COARSE) == 0
    info = json.loads(capsys.readouterr().out)
    rep = tmp_path / "v.json"
    assert main(["verify", house, str(plan), "--engine", "box2d", "--trials", "2", "--jobs", "1",
                 "--mu", "0.15..0.2", "--calib-error", "2", "--calibration", info["calibration_file"],
                 "--json", "--quiet", "-o", str(rep)]) == 0
    doc = json.loads(rep.read_text())
    run = doc["runs"][0]
    assert doc["model"] == "calibrated" and run["trials"] == 2
    assert sum(run["outcomes"].values()) == 2 and run["outcomes"]["success"] == run["success"]
    assert len(run["steps"]) == info["plan_steps"]
