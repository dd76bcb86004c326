"""`plancc draw` and plancc.draw (compiler/plancc/draw/, cli/draw.py): the
data behind each picture, the files written, and the errors."""

import math
import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from plancc.mechanics.analysis import analyze
from plancc.cli.main import main
from plancc.draw import common
from plancc.draw.animation import write_gif
from plancc.draw.graph import graph_data, interval_text
from plancc.draw.part import edge_labels
from plancc.draw.plan import plan_panels, strip_figure
from plancc.draw.shadows import shadow_polygons
from plancc.errors import EXIT_BAD_INPUT, ArgumentError, PlanError
from plancc.plan.replay import expected_states
from plancc.formats.partfile import load_part
from plancc.formats.planfile import encode_plan
from plancc.planning.planner import Planner, PlanOptions
from plancc.mechanics.regions import beta_interval
from plancc.model.rig import THESIS_RIG
from plancc.mechanics.stability import edge_support
from plancc.model.states import LEFT, RIGHT, State
from plancc.plan.trajectory import palm_angles
from plancc.mechanics.transitions import rest_states

ROOT = Path(__file__).resolve().parents[2]
HOUSE = ROOT / "parts" / "house.json"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
SVG_NS = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def house():
    part = load_part(HOUSE)
    return part, THESIS_RIG.in_units(part.units)


@pytest.fixture(scope="module")
def plans(house, tmp_path_factory):
    """Thesis-model plans for the house: known start b:left and unknown start, both to a:left."""
    part, rig = house
    planner = Planner(part.geometry, rig, 0.2, 0.1, PlanOptions.thesis())
    out = {}
    d = tmp_path_factory.mktemp("plans")
    for key, start in (("known", State(1, LEFT)), ("homing", None)):
        res = planner.plan(State(0, LEFT), start)
        assert res.reachable
        f = d / f"{key}.bin"
        f.write_bytes(encode_plan(res.plan))
        out[key] = (res.plan, f)
    return out


def run(*argv):
    return main([str(a) for a in argv])


def svg_texts(path) -> list[str]:
    root = ET.parse(path).getroot()  # parses as XML, or raises
    assert root.tag == SVG_NS + "svg"
    return ["".join(t.itertext()).strip() for t in root.iter(SVG_NS + "text")]


def png_size(path) -> tuple[int, int]:
    data = Path(path).read_bytes()
    assert data[:8] == PNG_MAGIC
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


# ------------------------------------------------------------------ common

def test_picture_format_by_extension():
    assert common.picture_format("x.svg") == "svg"
    assert common.picture_format("dir.d/X.PNG") == "png"
    for bad in ("x.jpg", "x", "x.svg.gz"):
        with pytest.raises(ArgumentError, match="unknown picture format"):
            common.picture_format(bad)


@pytest.mark.parametrize("psi_deg", [(180.0, 90.0), (160.0, 60.0), (200.0 - 62.0, 0.0), (150.0, 10.0)])
def test_rest_pose_puts_the_edge_on_its_palm_inside_the_cone(house, psi_deg):
    part, rig = house
    g = part.geometry
    psi_l, psi_r = map(math.radians, psi_deg)
    u = {LEFT: common.palm_direction(psi_l), RIGHT: common.palm_direction(psi_r)}
    for s in rest_states(g):
        pose = common.rest_pose(g, s, psi_l, psi_r, rig.hinge_gap)
        pts = common.place(g.hull, g, pose)
        mine, other = u[s.palm], u[LEFT if s.palm == RIGHT else RIGHT]
        ends = pts[[s.edge, (s.edge + 1) % g.n]]
        cross = lambda p, d: p[..., 0] * d[1] - p[..., 1] * d[0]  # noqa: E731
        # the edge lies on its palm, beyond the palm's inner end
        assert np.allclose(cross(ends, mine), 0.0, atol=1e-9)
        assert np.all(ends @ mine >= rig.hinge_gap / 2 - 1e-9)
        # every hull vertex inside the cone (on the palm side of both rays)
        inside_mine = np.sign(cross(other, mine)) * cross(pts, mine)
        inside_other = np.sign(cross(mine, other)) * cross(pts, other)
        assert np.all(inside_mine >= -1e-9) and np.all(inside_other >= -1e-9)
        # slid as far towards the hinge as it goes: touching the other palm or at the palm's end
        assert min(inside_other.min(), (ends @ mine).min() - rig.hinge_gap / 2) < 1e-9
        # the pose convention: the CG is at (x, y)
        assert np.allclose(common.place(g.cg, g, pose), pose[:2])


def test_rest_pose_on_level_left_palm_is_the_part_as_drawn(house):
    part, _ = house
    g = part.geometry
    pose = common.rest_pose(g, State(0, LEFT), math.pi, math.pi / 2)
    assert pose.theta == pytest.approx(0.0)  # edge a at the bottom, as in the file
    assert pose.y == pytest.approx(g.cg[1] - g.hull[:, 1].min())


# -------------------------------------------------------------------- part

def test_edge_labels_follow_stability():
    part = load_part(ROOT / "parts" / "pseudotriangle.json")
    g = part.geometry
    labels = edge_labels(g)
    sup = edge_support(g)
    assert [e.name for e in labels] == list(g.edge_names)
    assert [e.stable for e in labels] == [bool(x) for x in sup.stable]
    assert any(not e.stable for e in labels) and any(e.stable for e in labels)
    assert all((e.foot is None) != e.stable for e in labels)


def test_draw_part_svg_has_the_edge_names(tmp_path):
    out = tmp_path / "part.svg"
    assert run("draw", "part", HOUSE, "-o", out) == 0
    texts = svg_texts(out)
    for name in "abcde":
        assert name in texts
    for k in range(5):
        assert f"v{k}" in texts
    assert any(t.startswith("CG") for t in texts)


def test_draw_part_png_header_and_size(tmp_path):
    out = tmp_path / "part.png"
    assert run("draw", "part", ROOT / "parts" / "bracket-L.json", "-o", out) == 0
    assert png_size(out) == (round(6.0 * common.DPI), round(5.6 * common.DPI))
    assert Image.open(out).format == "PNG"


# -------------------------------------------------------------------- plan

def test_strip_has_one_panel_per_pose(house, plans):
    part, rig = house
    for key, (plan, _f) in plans.items():
        panels = plan_panels(plan, part.geometry, rig)
        assert len(panels) == 1 + len(plan.steps)
        assert [p.step for p in panels] == list(range(len(panels)))
        assert panels[-1].states == (plan.goal,)
        exp = expected_states(plan, part.geometry, rig)
        assert [p.states for p in panels[1:]] == [tuple(e["states"]) for e in exp]
        for p, s in zip(panels[1:], plan.steps):
            assert (p.psi_left, p.psi_right) == pytest.approx(palm_angles(s.phi, s.beta))
        fig = strip_figure(plan, part.geometry, rig, part.vertices)
        assert len(fig.axes) == len(panels)
    assert plans["known"][0].start == State(1, LEFT)
    assert plan_panels(plans["known"][0], part.geometry, rig)[0].states == (State(1, LEFT),)
    assert len(plan_panels(plans["homing"][0], part.geometry, rig)[0].states) == 10


def test_draw_plan_png(tmp_path, plans):
    out = tmp_path / "strip.png"
    assert run("draw", "plan", HOUSE, plans["known"][1], "-o", out, "--columns", "2") == 0
    w, h = png_size(out)  # 4 panels in 2 columns: 2 rows
    assert w == round(2.6 * 2 * common.DPI)


# ------------------------------------------------------------------- graph

def test_graph_data_is_the_analysis_graph(house):
    part, rig = house
    a = analyze(part.geometry, rig, 0.2, model="lemma9")
    d = graph_data(a)
    assert set(d.nodes) == set(a.rest_states) and len(d.nodes) == 10
    want = {(t.start, v) for t in a.transitions for v in t.to}
    assert {(e.start, e.end) for e in d.edges} == want
    by = {(e.start, e.end): e for e in d.edges}
    for t in a.transitions:
        for v in t.to:
            text = interval_text(t.direction, t.phi_lo, t.phi_hi, v == t.to_frictionless)
            assert text in by[t.start, v].label.split("\n")
    for (u, v), e in by.items():
        assert e.certain == any(len(t.to) == 1 for t in a.transitions if t.start == u and v in t.to)
    # a:left cw 53.7-141.7 -> b:right is a certain arc (Lemma 9 table)
    assert "cw 53.7–141.7°" in by[State(0, LEFT), State(1, RIGHT)].label
    assert by[State(0, LEFT), State(1, RIGHT)].certain
    assert not by[State(0, LEFT), State(2, RIGHT)].certain  # only via the friction rule's c:right
    assert graph_data(a).pos == d.pos  # deterministic
    assert all((d.pos[s][0] < 0) == (s.palm == LEFT) for s in d.nodes)


def test_draw_graph_svg(tmp_path):
    out = tmp_path / "graph.svg"
    assert run("draw", "graph", HOUSE, "-o", out, "--mu-max", "0.1", "--model", "thesis") == 0
    texts = svg_texts(out)
    for s in ("a:left", "e:right"):
        assert s in texts
    assert "cw 53.7–141.7°" in texts


# ----------------------------------------------------------------- shadows

def test_shadow_polygons_match_beta_interval(house):
    part, _ = house
    g = part.geometry
    for s in rest_states(g):
        polys = shadow_polygons(g, s)
        assert polys
        for p in polys:
            assert np.all(np.diff(p.phi) > 0) and np.all(p.beta_lo <= p.beta_hi + 1e-12)
            for j in [*range(0, len(p.phi), 7), len(p.phi) - 1]:
                bi = beta_interval(g, s, float(p.phi[j]))
                assert (p.beta_lo[j], p.beta_hi[j]) == pytest.approx((bi.beta_lo, bi.beta_hi), abs=1e-12)
                assert bi.contact_vertex == p.contact_vertex
            # between samples the polygon is within half a degree of the true boundary
            mids = 0.5 * (p.phi[:-1] + p.phi[1:])
            for j in range(0, len(mids), 5):
                bi = beta_interval(g, s, float(mids[j]))
                assert np.interp(mids[j], p.phi, p.beta_hi) == pytest.approx(bi.beta_hi, abs=math.radians(0.5))
                assert np.interp(mids[j], p.phi, p.beta_lo) == pytest.approx(bi.beta_lo, abs=math.radians(0.5))
        # the pieces cover (0, pi) and contain the baseline (the palm level)
        phis = np.concatenate([p.phi for p in polys])
        assert phis.min() < 1e-3 and phis.max() > math.pi - 1e-3
        for phi in (0.7, 1.6, 2.5):
            bm = (math.pi - phi) / 2 * (1 if s.palm == LEFT else -1)
            poly = next(p for p in polys if p.phi[0] <= phi <= p.phi[-1])
            assert np.interp(phi, poly.phi, poly.beta_lo) - 1e-6 <= bm <= np.interp(phi, poly.phi, poly.beta_hi) + 1e-6


def test_draw_shadows_with_and_without_plan(tmp_path, plans):
    out = tmp_path / "shadows.png"
    assert run("draw", "shadows", HOUSE, plans["homing"][1], "-o", out) == 0
    png_size(out)
    out2 = tmp_path / "one.svg"
    assert run("draw", "shadows", HOUSE, "-o", out2, "--state", "a:left", "--state", "1:right") == 0
    texts = svg_texts(out2)
    assert "a:left" in texts and "b:right" in texts and "c:left" not in texts


# --------------------------------------------------------------- animation

def synthetic_trace(part, rig, rows=12):
    """The house resting on a level left palm, then the cone turning clockwise by 30 deg."""
    g = part.geometry
    phi = math.radians(100.0)
    out = []
    for i in range(rows):
        beta = (math.pi - phi) / 2 - math.radians(30.0) * max(0, i - 3) / (rows - 4)
        psi_l, psi_r = palm_angles(phi, beta)
        out.append((0.04 * i, psi_l, psi_r, *common.rest_pose(g, State(0, LEFT), psi_l, psi_r, rig.hinge_gap)))
    return np.array(out)


def test_write_gif_one_frame_per_row(tmp_path, house):
    part, rig = house
    trace = synthetic_trace(part, rig)
    out = tmp_path / "run.gif"
    assert write_gif(part.geometry, rig, trace, out, fps=20) == len(trace)
    im = Image.open(out)
    assert im.format == "GIF" and im.n_frames == len(trace)
    assert im.info["duration"] == 50
    # the first rows do not move the part: the frames still differ (the time)
    im.seek(0)
    a = np.asarray(im.convert("RGB")).copy()
    im.seek(1)
    assert not np.array_equal(a, np.asarray(im.convert("RGB")))


def test_write_gif_rejects_bad_traces(tmp_path, house):
    part, rig = house
    for bad in (np.zeros((3, 5)), np.zeros((0, 6)), np.full((2, 6), np.nan)):
        with pytest.raises(ValueError):
            write_gif(part.geometry, rig, bad, tmp_path / "x.gif")
    with pytest.raises(ValueError):
        write_gif(part.geometry, rig, synthetic_trace(part, rig, 5), tmp_path / "x.gif", fps=0)
    with pytest.raises(ArgumentError):
        write_gif(part.geometry, rig, synthetic_trace(part, rig, 5), tmp_path / "no" / "x.gif")


# ------------------------------------------------------------------ errors

def test_errors_exit_2_with_one_line(tmp_path, capsys, plans):
    capsys.readouterr()
    bad_plan = tmp_path / "bad.bin"
    bad_plan.write_bytes(b"PLAN" + bytes(20))
    cases = [
        (("draw", "part", HOUSE, "-o", tmp_path / "x.jpg"), "x.jpg: unknown picture format"),
        (("draw", "plan", ROOT / "parts" / "triangle.json", plans["known"][1], "-o", tmp_path / "x.png"),
         "made for another part or rig"),
        (("draw", "shadows", ROOT / "parts" / "triangle.json", plans["known"][1], "-o", tmp_path / "x.png"),
         "made for another part or rig"),
        (("draw", "part", tmp_path / "none.json", "-o", tmp_path / "x.png"), "none.json"),
        (("draw", "plan", HOUSE, tmp_path / "none.bin", "-o", tmp_path / "x.png"), "none.bin"),
        (("draw", "plan", HOUSE, bad_plan, "-o", tmp_path / "x.png"), "bad.bin"),
        (("draw", "part", HOUSE, "-o", tmp_path / "no" / "x.png"), "cannot write"),
        (("draw", "part", HOUSE), "-o/--output"),
        (("draw", "graph", HOUSE, "-o", tmp_path / "x.png", "--mu-max", "-1"), "--mu-max"),
        (("draw", "shadows", HOUSE, "-o", tmp_path / "x.png", "--state", "z:left"), "--state"),
        (("draw", "clouds", HOUSE, "-o", tmp_path / "x.png"), "clouds"),
    ]
    for argv, needle in cases:
        assert run(*argv) == EXIT_BAD_INPUT, argv
        err = capsys.readouterr().err
        assert err.startswith("plancc: error: ") and err.count("\n") == 1 and needle in err, (argv, err)
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "x.jpg").exists()


def test_mismatched_plan_is_a_plan_error(house, plans):
    tri = load_part(ROOT / "parts" / "triangle.json")
    with pytest.raises(PlanError):
        plan_panels(plans["known"][0], tri.geometry, THESIS_RIG.in_units(tri.units))
