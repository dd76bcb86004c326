"""`plancc part import` (compiler/plancc/formats/cad/, cli/part.py): parts from
DXF, SVG and STL files, checked against numbers worked out here by hand.

The drawings are made in the tests: DXF with ezdxf, SVG as plain text, STL
as plain ASCII (and binary) text, so no reader checks itself. Closed forms:
a polygon's area, centroid and polar moment by pieces (rectangles,
triangles, discs, semicircles, with parallel axes); a prism's mass
properties from its cross-section; a box's and a wedge's resting faces."""

from __future__ import annotations

import json
import re
import math
import struct
from pathlib import Path

import ezdxf
import jsonschema
import numpy as np
import pytest

from plancc.cli.main import main
from plancc.errors import ArgumentError, PartError
from plancc.formats.cad.importer import ImportOptions, import_part
from plancc.formats.partfile import load_part, load_schema, part_from_dict

ROOT = Path(__file__).resolve().parents[2]
HOUSE = ROOT / "parts" / "house.json"
HOUSE_XY = [(-2, 0), (2, 0), (2, 4), (0, 6), (-2, 4)]


# ---------------------------------------------------------------- closed forms

def rect(x0, y0, w, h):
    """(area, centroid, polar moment about the centroid) of a rectangle."""
    return w * h, np.array([x0 + w / 2, y0 + h / 2]), w * h * (w * w + h * h) / 12


def disc(cx, cy, r):
    return math.pi * r * r, np.array([cx, cy]), math.pi * r ** 4 / 2


def semidisc(cx, cy, r, direction):
    """Half disc on the diameter through (cx, cy), bulging along `direction` (unit)."""
    a = math.pi * r * r / 2
    off = 4 * r / (3 * math.pi)
    j_centre = math.pi * r ** 4 / 4                 # about the diameter's midpoint
    return a, np.array([cx, cy]) + off * np.asarray(direction, float), j_centre - a * off * off


def combine(pieces):
    """Pieces (sign, (area, centroid, J)) -> area, CG, rho of the union minus the holes."""
    area = sum(s * a for s, (a, c, j) in pieces)
    cg = sum(s * a * c for s, (a, c, j) in pieces) / area
    jj = sum(s * (j + a * float(np.sum((c - cg) ** 2))) for s, (a, c, j) in pieces)
    return area, cg, math.sqrt(jj / area)


def house_closed_form():
    square = rect(-2, 0, 4, 4)
    # isosceles triangle, base 4 on y = 4, apex (0, 6): Ix = b h^3/36, Iy = h b^3/48
    tri = (4.0, np.array([0.0, 4 + 2 / 3]), 4 * 2 ** 3 / 36 + 2 * 4 ** 3 / 48)
    return combine([(1, square), (1, tri)])


# the plate: 60 x 40 mm, two round holes and a slot 15 mm long between its arc
# centres, 7 mm wide (a LWPOLYLINE with two bulges)
PLATE_HOLES = [("disc", (15, 20, 5)), ("disc", (45, 10, 4))]
SLOT = (35.0, 50.0, 28.5, 3.5)   # x of the left and right arc centres, y, radius


def plate_closed_form():
    x0, x1, y, r = SLOT
    pieces = [(1, rect(0, 0, 60, 40))] + [(-1, disc(*args)) for _, args in PLATE_HOLES]
    pieces += [(-1, rect(x0, y - r, x1 - x0, 2 * r)),
               (-1, semidisc(x0, y, r, (-1, 0))), (-1, semidisc(x1, y, r, (1, 0)))]
    return combine(pieces)


# ---------------------------------------------------------------- file makers

def dxf_house(path, units=5):
    doc = ezdxf.new("R2010", units=units)
    doc.modelspace().add_lwpolyline(HOUSE_XY, close=True)
    doc.saveas(path)
    return path


def dxf_plate(path):
    doc = ezdxf.new("R2010", units=4)
    msp = doc.modelspace()
    corners = [(0, 0), (60, 0), (60, 40), (0, 40)]
    for a, b in zip(corners, corners[1:] + corners[:1]):      # a LINE chain, drawn in no particular order
        msp.add_line(b, a) if a[0] == 60 else msp.add_line(a, b)
    for _, (cx, cy, r) in PLATE_HOLES:
        msp.add_circle((cx, cy), r)
    x0, x1, y, r = SLOT
    msp.add_lwpolyline([(x0, y - r, 0), (x1, y - r, 1), (x1, y + r, 0), (x0, y + r, 1)], format="xyb", close=True)
    msp.add_text("PLATE 1", dxfattribs={"layer": "NOTES"})
    doc.saveas(path)
    return path


def svg_text(body, size='width="4cm" height="6cm" viewBox="-2 0 4 6"'):
    return f'<svg xmlns="http://www.w3.org/2000/svg" {size}>\n{body}\n</svg>\n'


# the house as drawn in SVG: y down, the bottom edge of the viewBox at y = 6
SVG_HOUSE = '<path d="M -2 6 L 2 6 L 2 2 L 0 0 L -2 2 Z"/>'


def stl_text(triangles) -> str:
    lines = ["solid test"]
    for t in triangles:
        lines += ["  facet normal 0 0 0", "    outer loop"]
        lines += [f"      vertex {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}" for p in np.asarray(t, dtype=float)]
        lines += ["    endloop", "  endfacet"]
    return "\n".join(lines + ["endsolid test"]) + "\n"


def stl_binary(triangles) -> bytes:
    out = [b"binary test".ljust(80, b" "), struct.pack("<I", len(triangles))]
    for t in triangles:
        out.append(struct.pack("<12fH", 0, 0, 0, *np.asarray(t, dtype=float).reshape(-1), 0))
    return b"".join(out)


def box(a, b, c):
    """The box [0,a] x [0,b] x [0,c], triangles counterclockwise seen from outside."""
    v = {(i, j, k): (i * a, j * b, k * c) for i in (0, 1) for j in (0, 1) for k in (0, 1)}
    quads = [((0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)), ((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)),
             ((0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)), ((0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)),
             ((0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)), ((1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1))]
    return [[v[q[0]], v[q[1]], v[q[2]]] for q in quads] + [[v[q[0]], v[q[2]], v[q[3]]] for q in quads]


def prism(tri_xz, depth):
    """The triangle (x, z) corners counterclockwise, extruded along y over [0, depth]."""
    (ax, az), (bx, bz), (cx, cz) = tri_xz
    A, B, C = (ax, 0, az), (bx, 0, bz), (cx, 0, cz)
    A2, B2, C2 = (ax, depth, az), (bx, depth, bz), (cx, depth, cz)
    # y = 0 end seen from -y: (x, z) counterclockwise is clockwise from outside
    tris = [[A, C, B], [A2, B2, C2]]
    for p, q, p2, q2 in ((A, B, A2, B2), (B, C, B2, C2), (C, A, C2, A2)):
        tris += [[p, q, q2], [p, q2, p2]]
    return tris


WEDGE = ((0, 0), (4, 0), (0, 3))   # right triangle, legs 4 (x) and 3 (z); depth 2 (y)


def write(path: Path, data) -> Path:
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


def imported(path, **kw):
    return import_part(path, ImportOptions(**kw))


def props(part):
    g = part.geometry
    return g.area, g.cg, g.rho


def ring_set(ring, nd=9):
    return {tuple(np.round(p, nd) + 0.0) for p in np.asarray(ring, dtype=float)}


# ---------------------------------------------------------------- DXF

def test_dxf_house_has_the_thesis_numbers(tmp_path):
    area, cg, rho = house_closed_form()
    r = imported(dxf_house(tmp_path / "house.dxf"))
    assert r.document["units"] == "cm"
    assert ring_set(r.document["vertices"]) == ring_set(HOUSE_XY)
    assert r.part.geometry.area == pytest.approx(area, rel=1e-12) == 20
    assert r.document["center_of_mass"] == pytest.approx(cg, abs=1e-9)
    assert r.document["radius_of_gyration"] == pytest.approx(rho, rel=1e-9)
    assert rho ** 2 == pytest.approx(3.449, abs=1e-3)   # docs/part-format.md


def test_dxf_plate_with_holes_matches_the_closed_form(tmp_path):
    area, cg, rho = plate_closed_form()
    r = imported(dxf_plate(tmp_path / "plate.dxf"), tolerance_mm=0.0005, layers=("0",))
    assert len(r.document["holes"]) == 3
    assert r.part.geometry.area == pytest.approx(area, rel=2e-5)     # the outline's less the holes
    assert r.document["center_of_mass"] == pytest.approx(cg, abs=2e-4)
    assert r.document["radius_of_gyration"] == pytest.approx(rho, rel=2e-5)
    # the 60 x 40 outline drawn as 4 LINEs is 4 vertices
    assert ring_set(r.document["vertices"]) == {(0, 0), (60, 0), (60, 40), (0, 40)}
    # the loaded part uses the written CG and rho, not the plain outline's
    assert r.part.geometry.cg == pytest.approx(cg, abs=2e-4)
    assert r.part.geometry.rho == pytest.approx(rho, rel=2e-5)
    assert r.part.geometry.cg[0] != pytest.approx(30, abs=0.1)   # the holes moved it


def _shoelace(ring):
    p = np.asarray(ring, dtype=float)
    return 0.5 * float(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(np.roll(p[:, 0], -1), p[:, 1]))


def test_every_entity_kind_and_the_tolerance(tmp_path):
    """An outline of LINE, ARC, a SPLINE that is straight and a 2-D POLYLINE;
    ELLIPSE and CIRCLE holes. The curves are flattened within the tolerance,
    the straight spline and the collinear polyline points merge away."""
    doc = ezdxf.new("R2010", units=4)
    msp = doc.modelspace()
    msp.add_line((0, 0), (30, 0))
    msp.add_arc((30, 10), 10, -90, 0)                         # (30, 0) -> (40, 10)
    msp.add_spline(fit_points=[(40, 10), (40, 20), (40, 30), (40, 40)])   # straight up
    msp.add_polyline2d([(40, 40), (20, 40), (10, 40), (0, 40)])          # collinear points
    msp.add_line((0, 40), (0, 0))
    msp.add_ellipse((15, 20), major_axis=(6, 0), ratio=0.5)
    msp.add_circle((30, 25), 3)
    path = tmp_path / "kinds.dxf"
    doc.saveas(path)
    tol = 0.01
    r = imported(path, tolerance_mm=tol)
    v = np.array(r.document["vertices"], dtype=float)
    straight = [p for p in v if not (p[0] > 30 and p[1] < 10)]     # off the arc
    assert ring_set(straight, 6) == {(0, 0), (30, 0), (40, 10), (40, 40), (0, 40)}
    arc = v[(v[:, 0] >= 30) & (v[:, 1] <= 10)]
    assert len(arc) >= 3
    assert np.hypot(*(arc - (30, 10)).T) == pytest.approx(10, abs=1e-9)   # on the arc
    # each chord's midpoint within the tolerance of the arc, not needlessly finer
    arc = arc[np.argsort(np.arctan2(arc[:, 1] - 10, arc[:, 0] - 30))]
    sag = 10 - np.hypot(*((arc[1:] + arc[:-1]) / 2 - (30, 10)).T)
    assert tol / 8 < sag.max() <= tol / 2 + 1e-12     # half for flattening, half for merging
    areas = sorted(abs(_shoelace(h)) for h in r.document["holes"])
    assert areas == pytest.approx(sorted([math.pi * 6 * 3, math.pi * 9]), rel=5e-3)
    assert "0.01 mm" in r.document["description"] and "kinds.dxf" in r.document["description"]


def test_dxf_units(tmp_path):
    r = imported(dxf_house(tmp_path / "in.dxf", units=1))
    assert r.document["units"] == "in"
    r = imported(dxf_house(tmp_path / "ft.dxf", units=2))      # feet become inches
    assert r.document["units"] == "in"
    assert ring_set(r.document["vertices"]) == {(12 * x, 12 * y) for x, y in HOUSE_XY}
    plain = dxf_house(tmp_path / "plain.dxf", units=0)
    with pytest.raises(PartError, match=r"plain.dxf: \$INSUNITS: the drawing has no units"):
        imported(plain)
    assert imported(plain, units="mm").document["units"] == "mm"
    with pytest.raises(PartError, match=r"the drawing is in cm \(\$INSUNITS 5\) but --units says mm"):
        imported(dxf_house(tmp_path / "cm.dxf"), units="mm")


def test_dxf_layers_and_pick(tmp_path):
    doc = ezdxf.new("R2010", units=4)
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (10, 0), (10, 10), (0, 10)], close=True, dxfattribs={"layer": "CUT"})
    msp.add_lwpolyline([(20, 0), (50, 0), (50, 5), (20, 5)], close=True, dxfattribs={"layer": "CUT"})
    msp.add_circle((5, 5), 2, dxfattribs={"layer": "ENGRAVE"})
    msp.add_text("x", dxfattribs={"layer": "NOTES"})
    path = tmp_path / "layers.dxf"
    doc.saveas(path)
    r = imported(path, layers=("cut",), pick=1)       # layer names ignore case; 1 = the smaller outline
    assert ring_set(r.document["vertices"]) == {(0, 0), (10, 0), (10, 10), (0, 10)}
    assert "holes" not in r.document                  # the ENGRAVE circle is left out
    r = imported(path, layers=("CUT", "ENGRAVE"), pick=1)
    assert len(r.document["holes"]) == 1
    with pytest.raises(PartError, match=r"2 separate outlines.*choose one with --pick N"):
        imported(path, layers=("CUT",))
    with pytest.raises(PartError, match=r"--layer: no entity on layer MILL \(the drawing's layers: CUT, ENGRAVE"):
        imported(path, layers=("MILL",))


def _dxf(tmp_path, name, build, units=4):
    doc = ezdxf.new("R2010", units=units)
    build(doc.modelspace())
    doc.saveas(tmp_path / name)
    return tmp_path / name


SQUARE = [(0, 0), (10, 0), (10, 10), (0, 10)]
DXF_ERRORS = {
    "open": (lambda m: [m.add_line(a, b) for a, b in zip(SQUARE, SQUARE[1:])],
             r"LINE #\w+ \(layer 0\): its (start|end) \(\d+, \d+\) meets no other entity's end .*the contour is open"),
    "self": (lambda m: m.add_lwpolyline([(0, 0), (10, 10), (10, 0), (0, 10)], close=True),
             r"LWPOLYLINE #\w+ \(layer 0\): the contour crosses or touches itself near \(5, 5\)"),
    "overlap": (lambda m: (m.add_lwpolyline(SQUARE, close=True), m.add_circle((10, 5), 2)),
                r"LWPOLYLINE #\w+ \(layer 0\) and CIRCLE #\w+ \(layer 0\): the contours cross, touch or overlap"),
    "twice": (lambda m: (m.add_lwpolyline(SQUARE, close=True), m.add_lwpolyline(SQUARE, close=True)),
              r"LWPOLYLINE #\w+ \(layer 0\) and LWPOLYLINE #\w+ \(layer 0\): the contours cross, touch or overlap"),
    "disjoint": (lambda m: (m.add_lwpolyline(SQUARE, close=True), m.add_circle((30, 5), 2)),
                 r"\(drawing\): 2 separate outlines, none inside another .*choose one with --pick N"),
    "island": (lambda m: (m.add_lwpolyline(SQUARE, close=True), m.add_circle((5, 5), 3), m.add_circle((5, 5), 1)),
               r"CIRCLE #\w+ \(layer 0\): lies inside the hole CIRCLE #\w+ \(layer 0\): an island"),
    "branch": (lambda m: [m.add_line(a, b) for a, b in zip(SQUARE + [(0, 0)], SQUARE[1:] + SQUARE[:1] + [(10, 10)])],
               r"meet at \(0, 0\): 3 ends at one point"),
    "unknown": (lambda m: (m.add_lwpolyline(SQUARE, close=True), m.add_text("A")),
                r"TEXT #\w+ \(layer 0\): a TEXT is not a contour; plancc reads LWPOLYLINE.*--layer"),
    "nothing": (lambda m: None, r"\(drawing\): the drawing is empty"),
    "tilted": (lambda m: m.add_circle((0, 0), 3, dxfattribs={"extrusion": (0, 1, 1)}),
               r"CIRCLE #\w+ \(layer 0\): lies in a plane tilted out of the drawing's xy plane"),
}


@pytest.mark.parametrize("case", sorted(DXF_ERRORS))
def test_bad_dxf_is_one_line_exit_2_nothing_written(tmp_path, capsys, case):
    build, pattern = DXF_ERRORS[case]
    src = _dxf(tmp_path, f"{case}.dxf", build)
    out = tmp_path / "part.json"
    assert main(["part", "import", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"plancc: error: {src}: ")
    assert re.search(pattern, err), err
    assert not out.exists()


@pytest.mark.parametrize("content,pattern", [
    (b"", r"\(file\): the file is empty"),
    (b"not a drawing at all\n", r"\(file\): not a DXF file"),
])
def test_unreadable_dxf(tmp_path, content, pattern):
    with pytest.raises(PartError, match=pattern):
        imported(write(tmp_path / "bad.dxf", content))
    with pytest.raises(PartError, match=r"missing.dxf: \(file\): no such file"):
        imported(tmp_path / "missing.dxf")


# ---------------------------------------------------------------- SVG

def test_svg_house_y_down_and_units(tmp_path):
    r = imported(write(tmp_path / "house.svg", svg_text(SVG_HOUSE)))
    assert r.document["units"] == "cm"
    assert ring_set(r.document["vertices"]) == ring_set(HOUSE_XY)
    area, cg, rho = house_closed_form()
    assert r.document["center_of_mass"] == pytest.approx(cg, abs=1e-9)
    assert r.document["radius_of_gyration"] == pytest.approx(rho, rel=1e-9)
    # the same house in mm, scaled by a transform, and with no size but --units
    mm = svg_text('<g transform="translate(0 60) scale(10 -10) translate(0 6) scale(1 -1)">'
                  + SVG_HOUSE + "</g>", 'width="40mm" height="60mm" viewBox="-20 0 40 60"')
    r = imported(write(tmp_path / "mm.svg", mm))
    assert r.document["units"] == "mm"
    assert ring_set(r.document["vertices"], 6) == {(10 * x, 10 * y) for x, y in HOUSE_XY}
    bare = write(tmp_path / "bare.svg", svg_text(SVG_HOUSE, 'viewBox="-2 0 4 6"'))
    with pytest.raises(PartError, match=r"bare.svg: <svg>: the drawing has no physical size"):
        imported(bare)
    assert ring_set(imported(bare, units="in").document["vertices"]) == ring_set(HOUSE_XY)
    with pytest.raises(PartError, match=r"the drawing is in cm .* but --units says in"):
        imported(tmp_path / "house.svg", units="in")


def test_svg_plate_with_holes_matches_the_closed_form(tmp_path):
    """rect, circle, an ellipse made by a transform, and the slot as a path of
    lines and arcs; y down (the plate's y = 40 - the SVG's)."""
    x0, x1, y, r = SLOT
    ys = 40 - y
    body = "\n".join([
        '<rect x="0" y="0" width="60" height="40"/>',
        '<circle cx="15" cy="20" r="5"/>',
        '<g transform="translate(45 30)"><circle cx="0" cy="0" r="4"/></g>',
        f'<path d="M {x0} {ys - r} L {x1} {ys - r} A {r} {r} 0 0 1 {x1} {ys + r} L {x0} {ys + r} '
        f'A {r} {r} 0 0 1 {x0} {ys - r} Z"/>',
        '<ellipse cx="10" cy="5" rx="3" ry="1.5" transform="rotate(0)"/>',
    ])
    svg = svg_text(body, 'width="60mm" height="40mm" viewBox="0 0 60 40"')
    got = imported(write(tmp_path / "plate.svg", svg), tolerance_mm=0.0005)
    pieces = [(1, rect(0, 0, 60, 40))] + [(-1, disc(*args)) for _, args in PLATE_HOLES]
    pieces += [(-1, rect(x0, y - r, x1 - x0, 2 * r)),
               (-1, semidisc(x0, y, r, (-1, 0))), (-1, semidisc(x1, y, r, (1, 0))),
               (-1, (math.pi * 3 * 1.5, np.array([10.0, 35.0]), math.pi * 3 * 1.5 * (9 + 2.25) / 4))]
    area, cg, rho = combine(pieces)
    assert len(got.document["holes"]) == 4
    assert got.document["center_of_mass"] == pytest.approx(cg, abs=2e-4)
    assert got.document["radius_of_gyration"] == pytest.approx(rho, rel=2e-5)


@pytest.mark.parametrize("body,pattern", [
    ('<rect width="4" height="6"/><text id="t1" x="1" y="1">A</text>', r'<text id="t1">: a <text> is not a contour'),
    ('<path d="M -2 6 L 2 6 L 2 2"/>', r"<path> #1: its (start|end) .* the contour is open"),
    ('<path d="M -2 6 L 2 2 L 2 6 L -2 2 Z"/>', r"<path> #1: the contour crosses or touches itself"),
    ('<rect id="a" width="3" height="3"/><rect id="b" x="1" y="1" width="3" height="3"/>',
     r'<rect id="a"> and <rect id="b">: the contours cross, touch or overlap'),
    ("", r"\(drawing\): the drawing is empty"),
])
def test_bad_svg(tmp_path, body, pattern):
    with pytest.raises(PartError, match=pattern):
        imported(write(tmp_path / "bad.svg", svg_text(body)))


def test_unreadable_svg(tmp_path):
    with pytest.raises(PartError, match=r"bad.svg: \(file\): not a readable SVG file"):
        imported(write(tmp_path / "bad.svg", "<svg><rect></svg>"))


# ---------------------------------------------------------------- STL

def test_stl_box_resting_faces_and_outline(tmp_path):
    a, b, c = 4.0, 3.0, 2.0
    path = write(tmp_path / "box.stl", stl_text(box(a, b, c)))
    r = imported(path)
    # six faces: a x b twice (CG at c/2), a x c twice, b x c twice; all stable
    faces = r.solid.faces
    assert np.array([(f.area, f.height) for f in faces]) == pytest.approx(
        np.array([(a * b, c / 2)] * 2 + [(a * c, b / 2)] * 2 + [(b * c, a / 2)] * 2))
    assert all(f.stable for f in faces) and r.solid.default_face in (0, 1)
    assert "   <- this part" in "\n".join(r.summary)
    # resting on a x b (the lowest CG): the outline is the a x b rectangle
    assert ring_set(r.document["vertices"]) == {(0, 0), (a, 0), (a, b), (0, b)}
    assert r.document["center_of_mass"] == pytest.approx([a / 2, b / 2])
    assert r.document["radius_of_gyration"] ** 2 == pytest.approx((a * a + b * b) / 12)
    assert r.document["units"] == "mm" and "STL has no units" in r.document["description"]
    # binary STL: the same part
    rb = imported(write(tmp_path / "boxb.stl", stl_binary(box(a, b, c))))
    assert rb.document["vertices"] == r.document["vertices"]


def test_stl_wedge_faces_outlines_and_the_solids_mass_properties(tmp_path):
    path = write(tmp_path / "wedge.stl", stl_text(prism(WEDGE, 2.0)))
    r = imported(path)
    faces = r.solid.faces
    # hypotenuse 5 x 2 (CG 0.8 above: |3(4/3) + 4(1) - 12| / 5), bottom 4 x 2 (CG 1 above),
    # two triangle ends (area 6, CG 1 above), back 3 x 2 (CG 4/3 above); all stable
    assert np.array([(f.area, f.height) for f in faces]) == pytest.approx(
        np.array([(10, 0.8), (8, 1), (6, 1), (6, 1), (6, 4 / 3)]))
    assert all(f.stable for f in faces) and r.solid.default_face == 0
    assert faces[0].normal == pytest.approx([0.6, 0, 0.8])
    # default: the hypotenuse face (lowest CG); its outline the 5 x 2 rectangle
    v = np.array(r.document["vertices"], dtype=float)
    assert len(v) == 4 and sorted(np.ptp(v, axis=0)) == pytest.approx([2, 5])
    # the CG's foot on the hypotenuse (4/3, 1) + (4/25)(3, 4) = (1.8133, 1.64) is
    # 41/15 from (4, 0) and 34/15 from (0, 3); across, it is mid-depth
    cg = np.array(r.document["center_of_mass"])
    lo, hi = v.min(axis=0), v.max(axis=0)
    long_axis = int(np.argmax(hi - lo))
    assert sorted([cg[long_axis] - lo[long_axis], hi[long_axis] - cg[long_axis]]) == pytest.approx([34 / 15, 41 / 15])
    assert cg[1 - long_axis] - lo[1 - long_axis] == pytest.approx(1)
    # rho about the face's normal: the y variance (depth^2/12) plus the triangle's
    # variance along the hypotenuse, t = (0.8, -0.6): covariance = sum (p - c)(p - c)^T / 12
    p = np.array(WEDGE, dtype=float)
    cov = (p - p.mean(axis=0)).T @ (p - p.mean(axis=0)) / 12
    t = np.array([0.8, -0.6])
    assert r.document["radius_of_gyration"] ** 2 == pytest.approx(4 / 12 + t @ cov @ t)
    # on the bottom (face 1): the outline is the 4 x 2 rectangle, but the CG is
    # the triangle's centroid (x = 4/3, not 2) and rho^2 = var_x + depth^2/12
    # (x variance of the triangle: (x1^2 + x2^2 + x3^2 - x1x2 - x2x3 - x3x1) / 18 = 16/18)
    bottom = imported(path, face=1)
    vb = np.array(bottom.document["vertices"], dtype=float)
    assert ring_set(vb) == {(0, 0), (4, 0), (4, 2), (0, 2)}
    assert bottom.document["center_of_mass"] == pytest.approx([4 / 3, 1.0])
    assert bottom.document["radius_of_gyration"] ** 2 == pytest.approx(16 / 18 + 4 / 12)
    assert bottom.part.geometry.rho ** 2 != pytest.approx((16 + 4) / 12)   # not the outline's
    # on a triangle end (face 2 or 3): the outline is the triangle, rho the triangle's
    end = imported(path, face=2)
    ve = np.array(end.document["vertices"], dtype=float)
    assert len(ve) == 3 and abs(_shoelace(ve)) == pytest.approx(6)
    tri_rho2 = (16 / 18) + (9 / 18)      # var_x + var_z of the triangle (0,0), (4,0), (0,3)
    assert end.document["radius_of_gyration"] ** 2 == pytest.approx(tri_rho2)


def test_stl_unstable_face(tmp_path):
    """A sheared wedge, triangle (0,0), (1,0), (3,1): its centroid x = 4/3 lies
    beyond the bottom side [0, 1], so the bottom face is not stable."""
    path = write(tmp_path / "lean.stl", stl_text(prism(((0, 0), (1, 0), (3, 1)), 1.0)))
    r = imported(path)
    unstable = [f.index for f in r.solid.faces if not f.stable]
    assert len(unstable) == 1 and r.solid.faces[unstable[0]].area == pytest.approx(1.0)   # the 1 x 1 bottom
    with pytest.raises(PartError, match=rf"lean.stl: face {unstable[0]}: the centre of mass does not project "
                                        "inside it"):
        imported(path, face=unstable[0])
    with pytest.raises(PartError, match=r"--face: 9 names no face: the convex hull has 5"):
        imported(path, face=9)


def test_stl_through_hole_is_a_hole(tmp_path):
    """A square ring (8 x 8 outside, 4 x 4 inside, 1 thick) lying flat: its
    projection has the hole; CG and rho of the ring."""
    tris = []
    for x0, y0, w, h in ((0, 0, 8, 2), (0, 6, 8, 2), (0, 2, 2, 4), (6, 2, 2, 4)):
        tris += [[tuple(np.add(p, (x0, y0, 0)) * 1.0) for p in t] for t in box(w, h, 1)]
    # four boxes touching face to face are not one closed surface: the test
    # checks that such a file is refused, then uses one watertight ring
    with pytest.raises(PartError, match=r"facets? \d+"):
        imported(write(tmp_path / "four.stl", stl_text(tris)))
    ring = _ring_solid(8, 4, 1)
    r = imported(write(tmp_path / "ring.stl", stl_text(ring)))
    assert len(r.document["holes"]) == 1
    assert ring_set(r.document["holes"][0]) == {(2, 2), (6, 2), (6, 6), (2, 6)}
    area, cg, rho = combine([(1, rect(0, 0, 8, 8)), (-1, rect(2, 2, 4, 4))])
    assert r.document["center_of_mass"] == pytest.approx(cg)
    assert r.document["radius_of_gyration"] == pytest.approx(rho)


def _ring_solid(outer, inner, t):
    """A square frame, outer x outer with an inner x inner hole, thickness t, as one closed surface."""
    o, i0, i1 = outer, (outer - inner) / 2, (outer + inner) / 2
    out_sq = [(0, 0), (o, 0), (o, o), (0, o)]
    in_sq = [(i0, i0), (i1, i0), (i1, i1), (i0, i1)]
    tris = []
    for k in range(4):
        a, b = out_sq[k], out_sq[(k + 1) % 4]
        c, d = in_sq[k], in_sq[(k + 1) % 4]
        # top (z = t) seen from above counterclockwise; bottom reversed
        tris += [[(*a, t), (*b, t), (*d, t)], [(*a, t), (*d, t), (*c, t)]]
        tris += [[(*a, 0), (*d, 0), (*b, 0)], [(*a, 0), (*c, 0), (*d, 0)]]
        # outer wall faces outward, inner wall faces the hole
        tris += [[(*a, 0), (*b, 0), (*b, t)], [(*a, 0), (*b, t), (*a, t)]]
        tris += [[(*c, 0), (*d, t), (*d, 0)], [(*c, 0), (*c, t), (*d, t)]]
    return tris


@pytest.mark.parametrize("make,pattern", [
    (lambda: stl_text(box(1, 2, 3)[:-1]), r"facet \d+: its edge .* belongs to 1 triangle, not 2: the mesh is "
                                          r"not a closed \(watertight\) solid"),
    (lambda: stl_text([t[::-1] if k == 3 else t for k, t in enumerate(box(1, 2, 3))]),
     r"facets \d+ and \d+: are turned opposite ways"),
    (lambda: stl_text(box(1, 1, 1) + [[tuple(np.add(p, (5, 0, 0))) for p in t] for t in box(1, 1, 1)]),
     r"\(solid\): the file holds 2 separate solids"),
    (lambda: "", r"\(file\): the file is empty"),
    (lambda: "solid nothing\nendsolid nothing\n", r"\(file\): no triangles"),
])
def test_bad_stl(tmp_path, make, pattern):
    with pytest.raises(PartError, match=pattern):
        imported(write(tmp_path / "bad.stl", make()))


def test_inside_out_stl_is_the_same_solid(tmp_path):
    flipped = [t[::-1] for t in box(4, 3, 2)]
    r = imported(write(tmp_path / "inside-out.stl", stl_text(flipped)))
    assert r.document["radius_of_gyration"] ** 2 == pytest.approx((16 + 9) / 12)


# ---------------------------------------------------------------- the written file, the CLI

def test_written_file_validates_loads_and_names_its_source(tmp_path, capsys):
    out = tmp_path / "plate.json"
    src = dxf_plate(tmp_path / "plate.dxf")
    assert main(["part", "import", str(src), "-o", str(out), "--layer", "0", "--tolerance", "0.1"]) == 0
    stdout = capsys.readouterr().out
    assert "holes: LWPOLYLINE" in stdout and f"wrote {out}" in stdout
    data = json.loads(out.read_text())
    jsonschema.Draft202012Validator(load_schema("part.schema.json")).validate(data)
    part = load_part(out)
    assert len(part.holes) == 3 and part.geometry.n == 4
    assert "plate.dxf" in data["description"] and "tolerance of 0.1 mm" in data["description"]
    assert "Uniform density" in data["description"]
    assert data["center_of_mass"] == pytest.approx(list(part.geometry.cg))
    # collinear points merged: each circle hole far fewer points than at a fine tolerance
    fine = imported(src, layers=("0",), tolerance_mm=0.001)
    assert sum(map(len, data["holes"])) < sum(map(len, fine.document["holes"])) / 5


@pytest.mark.parametrize("kind", ["dxf", "svg"])
def test_round_trip_import_analyze_gives_the_house_edges(tmp_path, capsys, kind):
    src = dxf_house(tmp_path / "house.dxf") if kind == "dxf" else write(tmp_path / "house.svg", svg_text(SVG_HOUSE))
    out = tmp_path / "house.json"
    assert main(["part", "import", str(src), "-o", str(out)]) == 0
    capsys.readouterr()
    reports = []
    for part in (HOUSE, out):
        assert main(["analyze", str(part), "--json"]) == 0
        reports.append(json.loads(capsys.readouterr().out))
    want, got = reports
    assert [e["name"] for e in got["edges"]] == [e["name"] for e in want["edges"]] == list("abcde")
    for key in ("edges", "rest_states", "frictionally_unstable", "transitions", "critical_openings",
                "symmetry_order", "orientable", "orientable_at_mu_max"):
        assert_same(got[key], want[key], key)


def assert_same(a, b, where):
    """Equal JSON values, numbers to 1e-9 (the imported CG is written to 12 digits)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), where
        for k in a:
            assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{k}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert a == pytest.approx(b, abs=1e-9), where
    else:
        assert a == b, where


def test_draw_part_shows_the_holes(tmp_path):
    import matplotlib
    from matplotlib.patches import Polygon

    from plancc.draw.part import part_figure

    matplotlib.use("Agg")
    r = imported(dxf_plate(tmp_path / "plate.dxf"), layers=("0",))
    fig = part_figure(r.part.geometry, r.part.vertices, r.part.name, r.part.units, r.part.holes)
    polys = [p for p in fig.axes[0].patches if isinstance(p, Polygon)]
    white = [p for p in polys if p.get_facecolor()[:3] == (1.0, 1.0, 1.0)]
    assert len(white) == 3
    assert sorted(len(p.get_xy()) for p in white) == sorted(len(h) + 1 for h in r.part.holes)
    out = tmp_path / "plate.svg"
    assert main(["draw", "part", str(_saved(r, tmp_path)), "-o", str(out)]) == 0
    assert "holes (3)" in out.read_text()


def _saved(result, tmp_path):
    from plancc.formats.cad.importer import part_json

    path = tmp_path / f"{result.document['name']}.json"
    path.write_text(part_json(result.document))
    return path


def test_options_that_do_not_fit_the_format(tmp_path, capsys):
    stl = write(tmp_path / "box.stl", stl_text(box(1, 1, 1)))
    with pytest.raises(ArgumentError, match=r"--layer: is for DXF files, not STL"):
        imported(stl, layers=("0",))
    with pytest.raises(ArgumentError, match=r"--face: is for STL files, not DXF"):
        imported(dxf_house(tmp_path / "h.dxf"), face=0)
    with pytest.raises(PartError, match=r"x.step: \(file\): unknown CAD format '.step'"):
        imported(tmp_path / "x.step")
    assert main(["part", "import", str(stl), "-o", str(tmp_path / "o.json"), "--tolerance", "-1"]) == 2
    assert "--tolerance" in capsys.readouterr().err
    assert main(["part", "import", str(stl), "-o", str(tmp_path / "o.json"), "--tolerance", "0.002in"]) == 0
    assert "0.0508 mm" in json.loads((tmp_path / "o.json").read_text())["description"]


# ---------------------------------------------------------------- part.json holes, examples

def test_part_file_holes_give_the_laminas_defaults():
    outer = [[0, 0], [2, 0], [2, 2], [0, 2]]
    hole = [[0.5, 0.5], [1, 0.5], [1, 1], [0.5, 1]]
    part = part_from_dict({"name": "p", "units": "mm", "vertices": outer, "holes": [hole]}, "p.json")
    area, cg, rho = combine([(1, rect(0, 0, 2, 2)), (-1, rect(0.5, 0.5, 0.5, 0.5))])
    assert part.geometry.cg == pytest.approx(cg) and part.geometry.rho == pytest.approx(rho)
    # a given CG: rho is the holed lamina's about it (parallel axes)
    part = part_from_dict({"name": "p", "units": "mm", "vertices": outer, "holes": [hole],
                           "center_of_mass": [1, 1]}, "p.json")
    assert part.geometry.rho ** 2 == pytest.approx(rho ** 2 + float(np.sum((cg - 1) ** 2)))
    plain = part_from_dict({"name": "p", "units": "mm", "vertices": outer}, "p.json")
    empty = part_from_dict({"name": "p", "units": "mm", "vertices": outer, "holes": []}, "p.json")
    assert plain.holes == empty.holes == ()
    assert empty.geometry.cg == pytest.approx([1, 1]) and empty.geometry.rho == plain.geometry.rho


@pytest.mark.parametrize("holes,pattern", [
    ([[[1, 1], [3, 1], [1, 1.5]]], r"holes\[0\]: is not strictly inside the outline"),
    ([[[0, 0], [1, 0.5], [1, 1]]], r"holes\[0\]: is not strictly inside the outline"),
    ([[[0.2, 0.2], [1, 0.2], [1, 1]], [[0.5, 0.3], [1.5, 0.3], [1.5, 1]]], r"holes\[1\]: overlaps or touches holes\[0\]"),
    ([[[0.5, 0.5], [1, 0.5], [0.5, 1], [1, 1]]], r"holes\[0\]: the hole touches or crosses itself: the side "
                                                 r"holes\[0\]\[1\]-holes\[0\]\[2\]"),
    ([[[0.5, 0.5], [1, 0.5]]], r"holes\[0\]: must be a hole of at least 3 \[x, y\] points"),
    ([[[0.5, 0.5], [1, "a"], [1, 1]]], r"holes\[0\]\[1\]\[1\]: expected a number"),
])
def test_part_file_bad_holes(holes, pattern):
    with pytest.raises(PartError, match=pattern):
        part_from_dict({"name": "p", "units": "mm", "vertices": [[0, 0], [2, 0], [2, 2], [0, 2]], "holes": holes},
                       "p.json")


def test_parts_without_holes_load_as_before():
    for path in sorted((ROOT / "parts").glob("*.json")):
        part = load_part(path)
        data = json.loads(path.read_text())
        assert part.holes == () and "holes" not in data
        # the geometry is part_geometry's of the file's own values, as it always was
        from plancc.model.geometry import part_geometry

        g = part_geometry(np.array(data["vertices"], float), data.get("center_of_mass"),
                          data.get("radius_of_gyration"))
        assert np.array_equal(part.geometry.hull, g.hull) and np.array_equal(part.geometry.cg, g.cg)
        assert part.geometry.rho == g.rho


@pytest.mark.parametrize("path", sorted((ROOT / "parts" / "cad").glob("*.*")), ids=lambda p: p.name)
def test_example_cad_files_import(tmp_path, path, capsys):
    out = tmp_path / "part.json"
    assert main(["part", "import", str(path), "-o", str(out)]) == 0, capsys.readouterr().err
    part = load_part(out)
    assert part.geometry.n >= 3 and path.name in part.name + json.loads(out.read_text())["description"]


def test_there_are_two_example_cad_files():
    assert len(list((ROOT / "parts" / "cad").glob("*.*"))) >= 2
