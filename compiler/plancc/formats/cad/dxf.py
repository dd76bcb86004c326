"""Reading a DXF drawing (ezdxf) into flattened pieces (plancc part import).

Read from the model space: LWPOLYLINE and 2-D or 3-D POLYLINE (bulges are
arcs), LINE, ARC, CIRCLE, ELLIPSE and SPLINE; every other entity is an
error naming it (TEXT, DIMENSION, HATCH, INSERT, ...), unless `--layer`
leaves its layer out. Arcs and circles are flattened here, ellipses and
splines by ezdxf, every chord within the flattening tolerance of its curve.
Entities are in the drawing's xy plane: an arc's or polyline's object
coordinate system may be mirrored (extrusion (0, 0, -1)) but not tilted.

Units come from the header's $INSUNITS (mm, cm, m, in as they are; feet,
yards, mils, micro-inches as inches; micrometres, nanometres as mm;
decimetres as cm; kilometres as m) or, when it is 0 (unitless) or absent,
from `units`; both given and different is an error.
"""

from __future__ import annotations

import math

import numpy as np

from plancc.errors import PartError
from plancc.formats.cad.contours import MM_PER_UNIT, Drawing, Piece, arc_points, bulge_points, read_bytes

# $INSUNITS code: (its name, the part-file unit it becomes, that unit per drawing unit)
INSUNITS = {
    1: ("in", "in", 1.0), 2: ("ft", "in", 12.0), 4: ("mm", "mm", 1.0), 5: ("cm", "cm", 1.0),
    6: ("m", "m", 1.0), 7: ("km", "m", 1000.0), 8: ("micro-inches", "in", 1e-6), 9: ("mils", "in", 1e-3),
    10: ("yd", "in", 36.0), 12: ("nm", "mm", 1e-6), 13: ("um", "mm", 1e-3), 14: ("dm", "cm", 10.0),
}
CONTOUR_TYPES = ("LWPOLYLINE", "POLYLINE", "LINE", "ARC", "CIRCLE", "ELLIPSE", "SPLINE")


def _label(e) -> str:
    return f"{e.dxftype()} #{e.dxf.handle} (layer {e.dxf.layer})"


def _units(doc, units: str | None, source: str) -> tuple[str, float, str]:
    """(part unit, part units per drawing unit, note for the description)."""
    code = int(doc.header.get("$INSUNITS", 0) or 0)
    if code == 0:
        if units is None:
            raise PartError(source, "$INSUNITS", "the drawing has no units ($INSUNITS 0, unitless): "
                                                 "say which with --units mm|cm|m|in")
        return units, 1.0, f"{units} from --units (the drawing has none)"
    if code not in INSUNITS:
        raise PartError(source, "$INSUNITS", f"unit code {code} is not supported (mm, cm, m, in and the "
                                             "units convertible to them are); change the drawing's units")
    name, unit, factor = INSUNITS[code]
    if units is not None and units != name:
        raise PartError(source, "$INSUNITS", f"the drawing is in {name} ($INSUNITS {code}) but --units says "
                                             f"{units}: leave out --units, or fix the drawing's units")
    note = f"{name} from $INSUNITS" + (f", converted to {unit}" if factor != 1.0 else "")
    return unit, factor, note


def _planar_ocs(e, label: str, source: str):
    ext = np.asarray(tuple(e.dxf.extrusion), dtype=float)
    ext = ext / np.linalg.norm(ext)
    if abs(abs(ext[2]) - 1.0) > 1e-9:
        raise PartError(source, label, f"lies in a plane tilted out of the drawing's xy plane "
                                       f"(extrusion ({ext[0]:g}, {ext[1]:g}, {ext[2]:g}))")
    return e.ocs()


def _to_wcs(e, label, source, pts2d: np.ndarray, z: float = 0.0) -> np.ndarray:
    """OCS points (n x 2) at elevation z, as WCS xy."""
    ocs = _planar_ocs(e, label, source)
    return np.array([(v.x, v.y) for v in ocs.points_to_wcs([(x, y, z) for x, y in pts2d])])


def _flat_wcs(points, label: str, source: str, tol: float) -> np.ndarray:
    pts = np.array([(v[0], v[1], v[2]) for v in points], dtype=float)
    if len(pts) and np.ptp(pts[:, 2]) > tol:
        raise PartError(source, label, f"is not flat in the xy plane (z from {pts[:, 2].min():g} to "
                                       f"{pts[:, 2].max():g})")
    return pts[:, :2]


def _polyline(points_bulges, closed: bool, tol: float) -> np.ndarray:
    """Vertices with bulges (x, y, bulge) as one flattened point list."""
    n = len(points_bulges)
    segs = []
    for i in range(n if closed else n - 1):
        x0, y0, b = points_bulges[i]
        x1, y1, _ = points_bulges[(i + 1) % n]
        seg = bulge_points((x0, y0), (x1, y1), b, tol)
        segs.append(seg if not segs else seg[1:])
    return np.vstack(segs) if segs else np.array([points_bulges[0][:2]], dtype=float)


def _piece(e, tol: float, source: str) -> Piece:
    """One entity, flattened (in drawing units)."""
    kind, label = e.dxftype(), _label(e)
    if kind == "LWPOLYLINE":
        pts = [(x, y, b) for x, y, b in e.get_points("xyb")]
        if len(pts) < 2:
            raise PartError(source, label, "has fewer than 2 points")
        flat = _polyline(pts, e.closed, tol)
        return Piece(_to_wcs(e, label, source, flat, e.dxf.elevation), bool(e.closed), label)
    if kind == "POLYLINE":
        if e.is_2d_polyline:
            pts = [(v.dxf.location.x, v.dxf.location.y, v.dxf.bulge) for v in e.vertices]
            if len(pts) < 2:
                raise PartError(source, label, "has fewer than 2 points")
            flat = _polyline(pts, e.is_closed, tol)
            return Piece(_to_wcs(e, label, source, flat, e.dxf.elevation.z), bool(e.is_closed), label)
        if e.is_3d_polyline:
            pts = _flat_wcs([v.dxf.location for v in e.vertices], label, source, tol)
            if e.is_closed:
                pts = np.vstack([pts, pts[:1]])
            return Piece(pts, bool(e.is_closed), label)
        raise PartError(source, label, "is a polygon mesh or polyface, not a contour")
    if kind == "LINE":
        return Piece(_flat_wcs([e.dxf.start, e.dxf.end], label, source, tol), False, label)
    if kind in ("ARC", "CIRCLE"):
        c, r = e.dxf.center, float(e.dxf.radius)
        if r <= 0:
            raise PartError(source, label, f"has radius {r:g}")
        if kind == "CIRCLE":
            start, sweep = 0.0, 2.0 * math.pi
        else:
            start = math.radians(e.dxf.start_angle)
            sweep = math.radians((e.dxf.end_angle - e.dxf.start_angle) % 360.0) or 2.0 * math.pi
        flat = arc_points((c.x, c.y), r, start, sweep, tol)
        return Piece(_to_wcs(e, label, source, flat, c.z), kind == "CIRCLE", label)
    if kind in ("ELLIPSE", "SPLINE"):
        try:
            pts = _flat_wcs(list(e.flattening(tol)), label, source, tol)
        except PartError:
            raise
        except Exception as err:   # ezdxf's construction errors: a broken curve
            raise PartError(source, label, f"cannot be flattened: {err}") from None
        closed = kind == "ELLIPSE" and abs((e.dxf.end_param - e.dxf.start_param) % (2 * math.pi)) < 1e-9
        return Piece(pts, closed or bool(kind == "SPLINE" and e.closed), label)
    hint = " (a block reference: explode it in your CAD program)" if kind == "INSERT" else ""
    raise PartError(source, label, f"a {kind} is not a contour{hint}; plancc reads {', '.join(CONTOUR_TYPES)}: "
                                   "leave its layer out with --layer")


def read_dxf(path, source: str, *, units: str | None, tolerance_mm: float,
             layers: list[str] | None = None) -> Drawing:
    """The drawing's contour entities as pieces in part-file units, every
    curve flattened to half the tolerance (the other half is for merging
    collinear points)."""
    import ezdxf

    read_bytes(path, source)   # a missing or empty file, said as everywhere
    try:
        doc = ezdxf.readfile(str(path))
    except ezdxf.DXFStructureError as e:
        raise PartError(source, "(file)", f"not a readable DXF file: {e}") from None
    except (IOError, UnicodeDecodeError, ValueError):
        raise PartError(source, "(file)", "not a DXF file") from None
    unit, factor, note = _units(doc, units, source)
    tol = 0.5 * tolerance_mm / MM_PER_UNIT[unit] / factor   # in drawing units
    entities = list(doc.modelspace())
    if not entities:
        raise PartError(source, "(drawing)", "the drawing is empty: nothing in its model space")
    notes = [note]
    if layers:
        wanted = {name.casefold() for name in layers}   # DXF layer names ignore case
        found = sorted({e.dxf.layer for e in entities})
        entities = [e for e in entities if e.dxf.layer.casefold() in wanted]
        if not entities:
            raise PartError(source, "--layer", f"no entity on layer {', '.join(layers)} "
                                               f"(the drawing's layers: {', '.join(found)})")
        notes.append(f"layer{'s' if len(layers) > 1 else ''} {', '.join(layers)}")
    pieces = []
    for e in entities:
        p = _piece(e, tol, source)
        pieces.append(Piece(p.points * factor, p.closed, p.label))
    return Drawing(pieces, unit, tol * factor, tuple(notes))
