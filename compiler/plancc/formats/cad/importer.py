"""`plancc part import`: a CAD file (DXF, SVG, STL) as a part.json document
(docs/part-format.md, "Your own part from CAD").

`import_part(path, options)` reads the file by its extension, builds the
document (outline, holes, explicit centre of mass and radius of gyration,
a description naming the file, the units and the tolerance), and checks it
with plancc.formats.partfile exactly as `load_part` would check the written
file: a document that would not load is an error here, before anything is
written. `part_json(document)` is its text.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

import numpy as np

from plancc.errors import ArgumentError, PartError
from plancc.formats.cad.contours import MM_PER_UNIT, closed_contours, entity_list, merge_collinear, outline_and_holes
from plancc.formats.cad.lamina import lamina_properties
from plancc.formats.partfile import Part, part_from_dict

FORMATS = {".dxf": "DXF", ".svg": "SVG", ".stl": "STL"}
DEFAULT_TOLERANCE_MM = 0.05
UNITS = tuple(MM_PER_UNIT)


@dataclass(frozen=True)
class ImportOptions:
    """The choices of `plancc part import` (docs/cli.md)."""

    tolerance_mm: float = DEFAULT_TOLERANCE_MM
    units: str | None = None
    layers: tuple[str, ...] = ()
    pick: int | None = None
    face: int | None = None
    name: str | None = None


@dataclass(frozen=True, eq=False)
class ImportedPart:
    """The part.json document, the Part it loads as, what to tell the user and,
    for an STL file, the solid (its resting faces: plancc.formats.cad.stl.Solid)."""

    document: dict
    part: Part
    summary: tuple[str, ...] = field(default=())
    solid: object | None = None


def _rounder(scale: float):
    """Numbers rounded to 1e-12 of the part's size (rounding noise such as
    -8.9e-16 becomes 0), integers where they are (as hand-written parts)."""
    digits = 12 - int(np.floor(np.log10(scale))) if scale > 0 else 12

    def num(x) -> float | int:
        r = round(float(x), digits) + 0.0
        return int(r) if r.is_integer() and abs(r) < 2 ** 53 else r
    return num


def _points(ring, num) -> list[list[float | int]]:
    return [[num(x), num(y)] for x, y in np.asarray(ring, dtype=float)]


def _tol_text(tolerance_mm: float, unit: str) -> str:
    if unit == "mm":
        return f"{tolerance_mm:g} mm"
    return f"{tolerance_mm:g} mm ({tolerance_mm / MM_PER_UNIT[unit]:.3g} {unit})"


def _check_options(kind: str, options: ImportOptions) -> None:
    only = {"--layer": (bool(options.layers), ("DXF",)), "--pick": (options.pick is not None, ("DXF", "SVG")),
            "--face": (options.face is not None, ("STL",))}
    for option, (given, kinds) in only.items():
        if given and kind not in kinds:
            raise ArgumentError("plancc part import", option, f"is for {' and '.join(kinds)} files, not {kind}")
    if not options.tolerance_mm > 0:
        raise ArgumentError("plancc part import", "--tolerance", f"must be > 0, got {options.tolerance_mm:g}")


def _validated(doc: dict, source: str, place: str) -> Part:
    """The document as partfile reads it; a problem names the CAD file."""
    try:
        return part_from_dict(doc, source)
    except PartError as e:
        raise PartError(source, place, f"the imported part is not valid ({e.place}: {e.problem}); "
                                       "a smaller --tolerance may keep it apart") from None


def _from_drawing(drawing, source: str, options: ImportOptions, kind: str):
    tol = options.tolerance_mm / MM_PER_UNIT[drawing.units]
    contours = closed_contours(drawing.pieces, drawing.flatten_tol, source, drawing.units)
    found = outline_and_holes(contours, options.pick, source)
    merge = tol - drawing.flatten_tol      # what is left of the tolerance after flattening
    outline = merge_collinear(found.outline.ring, merge)
    holes = [merge_collinear(h.ring, merge) for h in found.holes]
    lam = lamina_properties(outline, holes)
    picked = f", outline {found.picked} of {found.outlines} (--pick)" if found.picked is not None else ""
    n_holes = f"{len(holes)} hole{'s' if len(holes) != 1 else ''}" if holes else "no holes"
    description = (f"Imported from {os.path.basename(source)} ({kind}; {'; '.join(drawing.notes)}{picked}) by "
                   f"plancc part import: curves flattened and collinear points merged within a tolerance of "
                   f"{_tol_text(options.tolerance_mm, drawing.units)}; outline {found.outline.name}, {n_holes}. "
                   "Uniform density assumed: center_of_mass and radius_of_gyration are those of the uniform "
                   "lamina with its holes.")
    summary = [f"{source}: {kind}, {'; '.join(drawing.notes)}{picked}, tolerance "
               f"{_tol_text(options.tolerance_mm, drawing.units)}",
               f"outline: {found.outline.name}: {len(found.outline.ring)} points, {len(outline)} after merging "
               f"collinear points",
               f"holes: {entity_list(h.name for h in found.holes) if holes else 'none'}",
               f"area {lam.area:.6g} {drawing.units}^2 (uniform lamina with its holes), "
               f"CG ({lam.cg[0]:.6g}, {lam.cg[1]:.6g}), radius of gyration {lam.rho:.6g} {drawing.units}"]
    return drawing.units, outline, holes, lam.cg, lam.rho, description, summary, found.outline.name, None


def _from_solid(path, source: str, options: ImportOptions):
    from plancc.formats.cad.stl import read_stl, rest_on

    units = options.units or "mm"
    tol = options.tolerance_mm / MM_PER_UNIT[units]
    solid = read_stl(path, source, units=options.units, tolerance=tol)
    index = solid.default_face if options.face is None else options.face
    rest = rest_on(solid, index, tol, source)
    f = rest.face
    how = "--face" if options.face is not None else "the stable face with the lowest centre of mass"
    n = f.normal
    description = (f"Imported from {os.path.basename(source)} (STL, {len(solid.triangles)} triangles; "
                   f"{solid.note}) by plancc part import: resting on face {index} of its convex hull ({how}; "
                   f"area {f.area:.6g} {units}^2, outward normal ({n[0]:.4g}, {n[1]:.4g}, {n[2]:.4g})); the outline "
                   f"is the solid's projection onto that face's plane, seen from above, collinear points merged "
                   f"within {_tol_text(options.tolerance_mm, units)}. Uniform density assumed: center_of_mass "
                   "and radius_of_gyration are the solid's (about the axis normal to the face), not the "
                   "outline's.")
    summary = [f"{source}: STL, {len(solid.triangles)} triangles, closed, volume {solid.volume:.6g} {units}^3, "
               f"CG {tuple(float(f'{c:.6g}') for c in solid.cg)}; {solid.note}",
               "resting faces (the convex hull's facets; stable: the CG projects inside):",
               "  face        area   CG height  stable  outline (w x h)"]
    shown = solid.faces[:20]
    for face in shown:
        mark = "   <- this part" if face.index == index else ""
        summary.append(f"  {face.index:4d} {face.area:11.5g} {face.height:11.5g}  {'yes' if face.stable else 'no ':>6}"
                       f"  {face.extent[0]:.4g} x {face.extent[1]:.4g}{mark}")
    if len(solid.faces) > len(shown):
        summary.append(f"  ... and {len(solid.faces) - len(shown)} smaller faces")
    summary.append(f"face {index} ({how}): outline {len(rest.outline)} vertices, {len(rest.holes)} through-holes, "
                   f"CG ({rest.cg[0]:.6g}, {rest.cg[1]:.6g}), radius of gyration {rest.rho:.6g} {units} "
                   "(of the solid)")
    return units, rest.outline, list(rest.holes), rest.cg, rest.rho, description, summary, f"face {index}", solid


def import_part(path, options: ImportOptions = ImportOptions()) -> ImportedPart:
    """Read a DXF, SVG or STL file (by its extension) as a part; PartError
    (the file, the entity or face, the problem) or ArgumentError if it cannot be."""
    source = str(path)
    ext = os.path.splitext(source)[1].lower()
    if ext not in FORMATS:
        raise PartError(source, "(file)", f"unknown CAD format {ext or '(no extension)'!r}: plancc part import "
                                          f"reads {', '.join(FORMATS)}")
    kind = FORMATS[ext]
    _check_options(kind, options)
    if kind == "DXF":
        from plancc.formats.cad.dxf import read_dxf

        drawing = read_dxf(path, source, units=options.units, tolerance_mm=options.tolerance_mm,
                           layers=list(options.layers))
        result = _from_drawing(drawing, source, options, kind)
    elif kind == "SVG":
        from plancc.formats.cad.svg import read_svg

        drawing = read_svg(path, source, units=options.units, tolerance_mm=options.tolerance_mm)
        result = _from_drawing(drawing, source, options, kind)
    else:
        result = _from_solid(path, source, options)
    units, outline, holes, cg, rho, description, summary, place, solid = result
    name = options.name or os.path.splitext(os.path.basename(source))[0] or "part"
    num = _rounder(float(np.max(np.ptp(outline, axis=0))))
    doc = {"name": name, "description": description, "units": units, "vertices": _points(outline, num)}
    if holes:
        doc["holes"] = [_points(h, num) for h in holes]
    doc["center_of_mass"] = [num(cg[0]), num(cg[1])]
    doc["radius_of_gyration"] = num(rho)
    part = _validated(doc, source, place)
    summary = list(summary) + [f"convex hull: {part.geometry.n} edges ({', '.join(part.geometry.edge_names)})"]
    return ImportedPart(doc, part, tuple(summary), solid)


def part_json(doc: dict) -> str:
    """The document as text: one key per line, one point per line (as parts/*.json)."""
    def points(pts, indent):
        pad = " " * indent
        return "[\n" + ",\n".join(pad + "  " + json.dumps(p) for p in pts) + "\n" + pad + "]"

    lines = []
    for key, value in doc.items():
        if key == "vertices":
            text = points(value, 2)
        elif key == "holes":
            text = "[\n" + ",\n".join("    " + points(h, 4) for h in value) + "\n  ]"
        else:
            text = json.dumps(value, ensure_ascii=False)
        lines.append(f"  {json.dumps(key)}: {text}")
    return "{\n" + ",\n".join(lines) + "\n}\n"
