"""`plancc part import FILE -o PART.json`: a part file from a DXF, SVG or STL
drawing (docs/cli.md, docs/part-format.md "Your own part from CAD")."""

from __future__ import annotations

import argparse
import math
import re

from plancc.cli.args import int_type
from plancc.cli.output import write_file
from plancc.formats.cad.contours import MM_PER_UNIT

_LENGTH = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(mm|cm|m|in)?\s*$")


def tolerance_type(text: str) -> float:
    """argparse type: a length > 0 in mm, or with a unit (0.05, 0.1mm, 0.002in); returns mm."""
    m = _LENGTH.match(text)
    if not m:
        raise argparse.ArgumentTypeError(f"not a length: {text!r} (a number of mm, or e.g. 0.002in)")
    x = float(m.group(1)) * MM_PER_UNIT[m.group(2) or "mm"]
    if not math.isfinite(x) or x <= 0:
        raise argparse.ArgumentTypeError(f"must be a length > 0: {text!r}")
    return x


def add_part_parser(sub):
    from plancc.formats.cad.importer import DEFAULT_TOLERANCE_MM, UNITS

    p = sub.add_parser("part", help="make a part file: import a DXF, SVG or STL drawing",
                       description="Part files from CAD drawings (docs/part-format.md).")
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True, parser_class=type(p))
    i = actions.add_parser(
        "import", help="a part.json from a DXF, SVG or STL file, with its mass properties",
        description="Read the outline (and holes) of a DXF or SVG drawing, or a resting face of an STL solid, "
                    "and write a part.json with explicit centre of mass and radius of gyration "
                    "(uniform density). Check the result with: plancc draw part PART.json -o part.svg")
    i.add_argument("file", metavar="FILE", help="FILE.dxf, FILE.svg or FILE.stl")
    i.add_argument("-o", "--output", metavar="PART.json", required=True, help="the part file to write")
    i.add_argument("--tolerance", type=tolerance_type, default=DEFAULT_TOLERANCE_MM, metavar="LENGTH",
                   help="how far the outline may stray from the drawing's curves: arcs and splines are "
                        "flattened and collinear points merged within it; mm, or with a unit (0.002in) "
                        f"(default: {DEFAULT_TOLERANCE_MM:g} mm)")
    i.add_argument("--units", choices=UNITS, default=None,
                   help="the unit of the drawing's coordinates, when the file has none (DXF $INSUNITS 0, an "
                        "SVG without a physical width, STL: default mm); a file that says otherwise is an error")
    i.add_argument("--layer", action="append", default=None, metavar="NAME",
                   help="DXF: read only this layer (repeatable)")
    i.add_argument("--pick", type=int_type(0, 10 ** 6, "--pick"), default=None, metavar="N",
                   help="DXF/SVG: with several separate outlines, use outline N (0 = the largest)")
    i.add_argument("--face", type=int_type(0, 10 ** 6, "--face"), default=None, metavar="N",
                   help="STL: rest the solid on face N of its convex hull (0 = the largest; default: the stable "
                        "face with the lowest centre of mass)")
    i.add_argument("--name", default=None, help="the part's name (default: the file's name without extension)")
    i.set_defaults(run=run_import)
    return p


def run_import(args) -> int:
    from plancc.formats.cad.importer import ImportOptions, import_part, part_json

    options = ImportOptions(tolerance_mm=args.tolerance, units=args.units, layers=tuple(args.layer or ()),
                            pick=args.pick, face=args.face, name=args.name)
    result = import_part(args.file, options)
    write_file(args.output, part_json(result.document))
    for line in result.summary:
        print(line)
    print(f"wrote {args.output}; look at it before compiling: plancc draw part {args.output} -o part.svg")
    return 0
