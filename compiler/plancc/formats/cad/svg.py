"""Reading an SVG drawing (svgelements) into flattened pieces (plancc part import).

Every shape is read (path, rect, circle, ellipse, polygon, polyline, line),
with its transforms and the root's viewBox applied by svgelements; a
<text> or <image> is an error naming it. Each subpath is one piece, closed
by Z or by ending where it began; arcs are sampled and Bézier curves
subdivided until every chord is within the flattening tolerance.

Units and axes: the part keeps the drawing's user coordinates (the
viewBox's). SVG's y points down, a part's up, so y is mirrored about the
bottom of the drawing (the viewBox's, else the height's; else y -> -y). A
root width or height given in mm, cm or in (or pt, pc, converted to mm)
is a physical size: the coordinates are scaled to it, and --units, if
given, must agree. A size in px, without unit or absent is none: --units
names the unit of the user coordinates, and is then required.
"""

from __future__ import annotations

import io
import math
import re
import xml.etree.ElementTree as ET

import numpy as np

from plancc.errors import PartError
from plancc.formats.cad.contours import MM_PER_UNIT, Drawing, Piece, read_bytes

PHYSICAL = {"in": 25.4, "cm": 10.0, "mm": 1.0, "pt": 25.4 / 72.0, "pc": 25.4 / 6.0}   # mm per unit
_LENGTH = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z%]*)\s*$")


def _size_unit(text) -> tuple[str, float] | None:
    """The physical unit and number of a root width/height ('mm', 100.0), or
    None (px, no unit, %, absent)."""
    if text is None:
        return None
    m = _LENGTH.match(str(text))
    unit = m.group(2).lower() if m else ""
    if unit not in PHYSICAL or float(m.group(1)) <= 0:
        return None
    return unit, float(m.group(1))


def _frame(svg, units: str | None, source: str):
    """(part unit, the svgelements Matrix from px to part units with y up, note).

    The part keeps the drawing's own (user, viewBox) coordinates, scaled to the
    part unit and mirrored about the drawing's bottom edge."""
    import svgelements as se

    width, height = svg.values.get("width"), svg.values.get("height")
    to_user = se.Matrix()
    px_per_user = (1.0, 1.0)
    if svg.viewbox is not None:
        m = se.Matrix(svg.viewbox.transform(svg))
        to_user, px_per_user = ~m, (float(m.a), float(m.d))
        bottom = float(svg.viewbox.y) + float(svg.viewbox.height)
    elif height is not None:
        bottom = float(svg.height)
    else:
        bottom = 0.0
    size = _size_unit(width)
    px_per_phys = float(svg.width) / size[1] if size else None
    if size is None and (size := _size_unit(height)):
        px_per_phys = float(svg.height) / size[1]
    if size is not None:
        phys = size[0]
        unit = phys if phys in MM_PER_UNIT else "mm"
        if units is not None and units != phys:
            raise PartError(source, "<svg>", f"the drawing is in {phys} (width {width}, height {height}) but "
                                             f"--units says {units}: leave out --units, or fix the drawing's size")
        # px per part unit, from svgelements' own conversion of the size (so it cancels)
        px_per_unit = px_per_phys * MM_PER_UNIT[unit] / PHYSICAL[phys]
        kx, ky = (k / px_per_unit for k in px_per_user)
        note = f"{phys} from the drawing's size" + (f", converted to {unit}" if unit != phys else "")
    else:
        if units is None:
            raise PartError(source, "<svg>", f"the drawing has no physical size (width {width or 'none'}, "
                                             f"height {height or 'none'}): say the unit of its coordinates with "
                                             "--units mm|cm|m|in")
        unit, kx, ky = units, 1.0, 1.0
        note = f"{units} from --units (the drawing has none)"
    return unit, to_user * se.Matrix(kx, 0.0, 0.0, -ky, 0.0, ky * bottom), note


def _bezier(ctrl: np.ndarray, tol: float) -> list[np.ndarray]:
    """Points (after the first) of a Bézier curve of any degree, subdivided
    until its inner control points, hence the curve, are within tol of the chord."""
    out, stack = [], [(ctrl, 0)]
    while stack:
        c, depth = stack.pop()
        a, b = c[0], c[-1]
        d = b - a
        L = math.hypot(*d)
        inner = c[1:-1]
        if L > 0:
            off = np.abs(d[0] * (inner[:, 1] - a[1]) - d[1] * (inner[:, 0] - a[0])) / L
            # a control point beyond an end could hide a loop: test distances to the ends too
            t = ((inner - a) @ d) / (L * L)
            off = np.where((t < 0) | (t > 1), np.hypot(*(inner - np.where(t[:, None] < 0, a, b)).T), off)
        else:
            off = np.hypot(*(inner - a).T)
        if depth >= 24 or off.max() <= tol:
            out.append(b)
            continue
        left, right = [c[0]], [c[-1]]
        cur = c
        while len(cur) > 1:   # de Casteljau at t = 1/2
            cur = 0.5 * (cur[:-1] + cur[1:])
            left.append(cur[0])
            right.append(cur[-1])
        stack.append((np.array(right[::-1]), depth + 1))
        stack.append((np.array(left), depth + 1))
    return out


def _arc(seg, tol: float) -> list[np.ndarray]:
    c = np.array([seg.center.x, seg.center.y])
    rmax = max(math.hypot(seg.prx.x - c[0], seg.prx.y - c[1]), math.hypot(seg.pry.x - c[0], seg.pry.y - c[1]))
    if rmax == 0.0:
        return [np.array([seg.end.x, seg.end.y])]
    # parametric steps of angle δ: the chord is within rmax (1 - cos δ/2) of an
    # ellipse arc (an affine image of a circle, stretched at most rmax)
    step = 2.0 * math.acos(1.0 - tol / rmax) if tol < rmax else math.pi / 2
    n = max(1, math.ceil(abs(seg.sweep) / step - 1e-9))
    pts = np.asarray(seg.npoint(np.linspace(0.0, 1.0, n + 1)), dtype=float)
    pts[-1] = (seg.end.x, seg.end.y)
    return list(pts[1:])


def _subpaths(path, tol: float):
    """(points, closed) of each subpath of an svgelements Path in part units."""
    import svgelements as se

    pts: list[np.ndarray] = []
    closed = False
    for seg in path:
        if isinstance(seg, se.Move):
            if len(pts) > 1:
                yield np.array(pts), closed
            pts, closed = [np.array([seg.end.x, seg.end.y])], False
            continue
        if not pts or closed:      # a segment right after Z starts a new subpath
            if len(pts) > 1:
                yield np.array(pts), closed
            pts, closed = [np.array([seg.start.x, seg.start.y])], False
        if isinstance(seg, se.Close):
            if math.hypot(*(pts[-1] - pts[0])) > 0:
                pts.append(pts[0].copy())
            closed = True
        elif isinstance(seg, (se.Line,)):
            pts.append(np.array([seg.end.x, seg.end.y]))
        elif isinstance(seg, (se.QuadraticBezier, se.CubicBezier)):
            ctrl = [seg.start] + ([seg.control] if isinstance(seg, se.QuadraticBezier)
                                  else [seg.control1, seg.control2]) + [seg.end]
            pts += _bezier(np.array([(p.x, p.y) for p in ctrl], dtype=float), tol)
        elif isinstance(seg, se.Arc):
            pts += _arc(seg, tol)
    if len(pts) > 1:
        yield np.array(pts), closed


def read_svg(path, source: str, *, units: str | None, tolerance_mm: float) -> Drawing:
    """The drawing's shapes as pieces in part-file units, flattened to half the
    tolerance (the other half is for merging collinear points)."""
    import svgelements as se

    data = read_bytes(path, source)
    try:
        svg = se.SVG.parse(io.BytesIO(data), reify=True)
    except ET.ParseError as e:
        raise PartError(source, "(file)", f"not a readable SVG file: {e}") from None
    except Exception as e:   # svgelements' own failures on broken attributes
        raise PartError(source, "(file)", f"not a readable SVG file: {type(e).__name__}: {e}") from None
    if not isinstance(svg, se.SVG):
        raise PartError(source, "(file)", "not an SVG file: no <svg> root element")
    unit, to_part, note = _frame(svg, units, source)
    tol = 0.5 * tolerance_mm / MM_PER_UNIT[unit]
    pieces = []
    count = 0
    for el in svg.elements():
        if isinstance(el, (se.Text, se.Image)):
            tag = "text" if isinstance(el, se.Text) else "image"
            ident = f' id="{el.id}"' if el.id else ""
            raise PartError(source, f"<{tag}{ident}>", f"a <{tag}> is not a contour: delete it, or convert it "
                                                       "to a path in your drawing program")
        if not isinstance(el, se.Shape):
            continue
        count += 1
        tag = el.values.get("tag", type(el).__name__.lower())
        label = f'<{tag} id="{el.id}">' if el.id else f"<{tag}> #{count}"
        shape = se.Path(el) * to_part
        shape.reify()
        for points, closed in _subpaths(shape, tol):
            pieces.append(Piece(points, closed, label))
    if not pieces:
        raise PartError(source, "(drawing)", "the drawing is empty: no shape in it")
    return Drawing(pieces, unit, tol, (note,))
