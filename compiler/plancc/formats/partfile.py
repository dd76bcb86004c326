"""Reading part.json (docs/part-format.md).

The JSON Schema in plancc/formats/schemas/part.schema.json defines the format; this
module checks a file against it and then checks what a schema cannot say
(a simple outline of nonzero area, a CG inside the hull, one name per hull
edge, a goal that names a real edge, holes inside the outline and apart). Every problem becomes one PartError
"FILE: PLACE: problem", never a traceback.

The JSON helpers here (read_json, check_schema) are shared with rigfile.
"""

from __future__ import annotations

import difflib
import functools
import json
import math
from dataclasses import dataclass, replace
from importlib import resources
from typing import Any

import jsonschema
import numpy as np
import shapely

from plancc.errors import InputError, PartError
from plancc.formats.cad.lamina import lamina_properties
from plancc.model.geometry import PartGeometry, part_geometry
from plancc.model.states import PALMS, State

TOP = "(top level)"
FILE = "(file)"


# ---------------------------------------------------------------- JSON reading

class NonFinite:
    """What a NaN / Infinity / -Infinity literal (or 1e400) parses to.

    Python's json accepts these literals (they are not JSON). Rather than fail
    at parse time, where we know no position, we keep a marker that no schema
    type accepts, so the schema check reports it with its exact JSON path.
    """

    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return self.text


class _DuplicateKey(Exception):
    pass


def _no_duplicate_keys(pairs):
    # json keeps the last of two equal keys silently; a typo'd file should fail.
    out = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def read_json(path, error: type[InputError]) -> Any:
    """Parse the JSON file at `path`; any failure raises `error` (one line)."""
    source = str(path)
    try:
        with open(path, encoding="utf-8-sig") as f:
            text = f.read()
    except FileNotFoundError:
        raise error(source, FILE, "no such file") from None
    except IsADirectoryError:
        raise error(source, FILE, "is a directory, not a file") from None
    except PermissionError:
        raise error(source, FILE, "permission denied") from None
    except UnicodeDecodeError as e:
        raise error(source, FILE, f"not UTF-8 text (bad byte at offset {e.start})") from None
    except OSError as e:
        raise error(source, FILE, f"cannot read: {e.strerror or e}") from None
    if not text.strip():
        raise error(source, FILE, "the file is empty; expected a JSON object")
    try:
        return json.loads(text, parse_constant=NonFinite, parse_float=_parse_float,
                          object_pairs_hook=_no_duplicate_keys)
    except json.JSONDecodeError as e:
        raise error(source, f"line {e.lineno}:{e.colno}", f"not valid JSON: {e.msg}") from None
    except _DuplicateKey as e:
        raise error(source, str(e.args[0]), "this key appears twice in one object") from None


# ---------------------------------------------------------------- schema check

def _nonfinite(instance) -> bool:
    """NaN, an infinity, or a number too large for a float."""
    if isinstance(instance, NonFinite):
        return True
    if isinstance(instance, bool) or not isinstance(instance, (int, float)):
        return False
    try:
        return not math.isfinite(instance)
    except OverflowError:  # an int too large for a float
        return True


def _finite_number(checker, instance) -> bool:
    """JSON Schema "number", minus booleans (an int subclass) and NaN/inf."""
    return (isinstance(instance, (int, float)) and not isinstance(instance, bool)
            and not _nonfinite(instance))


def _parse_float(text: str):
    # 1e400 would silently become inf; keep the text so the message shows it.
    value = float(text)
    return value if math.isfinite(value) else NonFinite(text)


_Validator = jsonschema.validators.extend(
    jsonschema.Draft202012Validator,
    type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine("number", _finite_number),
)


@functools.cache
def load_schema(name: str) -> dict:
    """The schema file `name` from plancc/formats/schemas (e.g. "part.schema.json")."""
    text = (resources.files("plancc.formats") / "schemas" / name).read_text(encoding="utf-8")
    return json.loads(text)


def json_place(path) -> str:
    """A JSON path as the user would write it: vertices[3][0]."""
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or TOP


def _show(value) -> str:
    """A short rendering of a JSON value for a message (NaN/Infinity as written)."""
    text = value.text if isinstance(value, NonFinite) else json.dumps(value, default=repr)
    return text if len(text) <= 40 else text[:37] + "..."


_TYPE_NAMES = [(NonFinite, "a non-finite number"), (bool, "a boolean"), ((int, float), "a number"), (str, "a string"),
               (list, "an array"), (dict, "an object"), (type(None), "null")]


def _kind(value) -> str:
    for t, name in _TYPE_NAMES:
        if isinstance(value, t):
            return name
    return type(value).__name__


def _schema_problem(err: jsonschema.ValidationError) -> str:
    """One-line problem text for a jsonschema error (the place is its path)."""
    v, inst, title = err.validator, err.instance, err.schema.get("title")
    if v == "type":
        want = err.validator_value
        if want == "number" and _nonfinite(inst):
            return f"{_show(inst)} is not a finite number"
        article = "an" if want[0] in "aeiou" else "a"
        return f"expected {article} {want}, got {_kind(inst)} ({_show(inst)})"
    if v in ("minItems", "maxItems"):
        what = f"must be {title}" if title else "wrong number of items"
        if err.schema.get("minItems") == err.schema.get("maxItems"):
            return f"{what}: exactly {err.validator_value} items, got {len(inst)}"
        bound = "at least" if v == "minItems" else "at most"
        return f"{what}: {bound} {err.validator_value} items, got {len(inst)}"
    if v == "enum":
        return f"must be one of {', '.join(map(json.dumps, err.validator_value))}; got {_show(inst)}"
    if v == "minLength":
        return "must not be empty"
    if v == "uniqueItems":
        dupes = sorted({json.dumps(x) for x in inst if inst.count(x) > 1})
        return f"repeats {', '.join(dupes)}; every item must be different"
    bounds = {"minimum": ">=", "maximum": "<=", "exclusiveMinimum": ">", "exclusiveMaximum": "<"}
    if v in bounds:
        return f"must be {bounds[v]} {err.validator_value}, got {_show(inst)}"
    if v == "pattern":
        return f"must be {title or 'of the form ' + err.validator_value}; got {_show(inst)}"
    return err.message


def check_schema(data, schema_name: str, source: str, error: type[InputError]) -> None:
    """Raise `error` for the most useful violation of the schema, if any.

    Unknown keys and missing keys are reported first and all at once (the
    commonest mistakes, and best_match would name only one); otherwise
    jsonschema's best_match picks the error to show.
    """
    schema = load_schema(schema_name)
    if not isinstance(data, dict):
        raise error(source, TOP, f"expected a JSON object {{...}}, got {_kind(data)}")
    allowed = schema["properties"]
    unknown = sorted(str(k) for k in data if k not in allowed)
    if unknown:
        hints = [f"{k!r} (did you mean {m[0]!r}?)" if (m := difflib.get_close_matches(k, allowed, 1))
                 else repr(k) for k in unknown]
        s = "s" if len(unknown) > 1 else ""
        raise error(source, TOP, f"unknown key{s} {', '.join(hints)}")
    missing = [k for k in schema.get("required", []) if k not in data]
    if missing:
        s = "s" if len(missing) > 1 else ""
        raise error(source, TOP, f"missing required key{s} {', '.join(map(repr, missing))}")
    best = jsonschema.exceptions.best_match(_Validator(schema).iter_errors(data))
    if best is not None:
        raise error(source, json_place(best.absolute_path), _schema_problem(best))


# ---------------------------------------------------------------- part checks

@dataclass(frozen=True, eq=False)  # eq=False: numpy fields make == ambiguous
class Part:
    """A part as read from part.json. Fields other than `geometry` and
    `source` are the file's values as given (None where absent)."""

    name: str
    units: str
    vertices: np.ndarray
    center_of_mass: np.ndarray | None
    radius_of_gyration: float | None
    edge_names: tuple[str, ...] | None
    mu_max: float | None
    restitution: float | None
    goal: str | None
    source: str
    geometry: PartGeometry
    holes: tuple[np.ndarray, ...] = ()   # the optional `holes`, each an M x 2 array


def _frozen(a) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.flags.writeable = False
    return arr


def _collapse_repeats(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop points equal to their predecessor (cyclically); also return the
    original index of every kept point, to name vertices in messages."""
    keep = np.flatnonzero(np.any(v != np.roll(v, 1, axis=0), axis=1))
    if len(keep) == 0:
        keep = np.array([0])
    return v[keep], keep


def _crossing(points: np.ndarray) -> tuple[int, int] | None:
    """Indices (i, j) of two outline segments that cross or touch, if any.

    Segment k runs from point k to point k+1. Neighbouring segments may share
    their common point, nothing more (an overlap is a fold back)."""
    m = len(points)
    segs = shapely.linestrings(np.stack([points, np.roll(points, -1, axis=0)], axis=1))
    for i in range(m - 1):
        inter = shapely.intersection(segs[i], segs[i + 1:])
        for j, g in zip(range(i + 1, m), inter):
            if g.is_empty:
                continue
            neighbours = j == i + 1 or (i == 0 and j == m - 1)
            if neighbours and g.geom_type == "Point":
                continue
            return i, j
    return None


def outline_problem(v: np.ndarray, place: str = "vertices", what: str = "outline") -> str | None:
    """Why `v` (N x 2) is not a simple polygon of nonzero area, or None.

    `place` names the points in the message (vertices, holes[2]), `what` the ring."""
    pts, orig = _collapse_repeats(v)
    if len(np.unique(pts, axis=0)) < 3:
        return f"needs at least 3 distinct points, got {len(np.unique(pts, axis=0))}"
    span = float(np.max(np.ptp(pts, axis=0)))
    hull_area = shapely.MultiPoint(pts).convex_hull.area
    if hull_area <= 1e-9 * span * span:
        return f"all points lie on one line: the {what} has zero area"
    if not shapely.LinearRing(pts).is_simple:
        hit = _crossing(pts)
        if hit is None:
            return f"the {what} touches or crosses itself"
        m = len(pts)
        (a, b), (c, d) = ((orig[k], orig[(k + 1) % m]) for k in hit)
        return (f"the {what} touches or crosses itself: the side {place}[{a}]-{place}[{b}] "
                f"meets the side {place}[{c}]-{place}[{d}]")
    return None


def _cg_outside(geom: PartGeometry) -> bool:
    """True unless the CG is strictly inside the hull (by more than geom.tol)."""
    a = geom.hull
    d = np.roll(a, -1, axis=0) - a
    rel = geom.cg - a
    # Distance of the CG to the left of every counterclockwise hull edge.
    dist = (d[:, 0] * rel[:, 1] - d[:, 1] * rel[:, 0]) / np.hypot(d[:, 0], d[:, 1])
    return bool(np.any(dist <= geom.tol))


def parse_state(geometry: PartGeometry, text: str, source: str, place: str,
                error: type[InputError] = PartError) -> State:
    """The State named by "EDGE:PALM": EDGE an edge name or index, PALM left|right.

    Raises `error` (PartError for the goal key; the CLI may pass ArgumentError)."""
    names = geometry.edge_names
    edge_text, colon, palm = str(text).partition(":")
    edge_text, palm = edge_text.strip(), palm.strip()
    if not colon or not edge_text:
        raise error(source, place, f"expected EDGE:PALM (e.g. '{names[0]}:left'), got {text!r}")
    if palm not in PALMS:
        raise error(source, place, f"{text!r} names no palm: after ':' comes left or right, not {palm!r}")
    if edge_text in names:
        return State(names.index(edge_text), palm)
    if edge_text.isascii() and edge_text.isdigit() and int(edge_text) < geometry.n:
        return State(int(edge_text), palm)
    raise error(source, place, f"{text!r} names no edge: {edge_text!r} is neither an edge name "
                f"({', '.join(names)}) nor an edge index 0..{geometry.n - 1}")


def _check_holes(outline: np.ndarray, holes: list, source: str) -> tuple[np.ndarray, ...]:
    """Each hole a simple polygon strictly inside the outline, touching
    neither the outline nor another hole; returns them as frozen arrays."""
    out = tuple(_frozen(h) for h in holes)
    shell = shapely.Polygon(outline)
    rings = []
    for i, h in enumerate(out):
        problem = outline_problem(h, f"holes[{i}]", "hole")
        if problem:
            raise PartError(source, f"holes[{i}]", problem)
        ring = shapely.Polygon(h)
        if not shell.contains_properly(ring):
            raise PartError(source, f"holes[{i}]",
                            "is not strictly inside the outline (it crosses, touches or lies outside `vertices`)")
        for j, other in enumerate(rings):
            if ring.intersects(other):
                raise PartError(source, f"holes[{i}]", f"overlaps or touches holes[{j}]")
        rings.append(ring)
    return out


def part_from_dict(data: dict, source: str) -> Part:
    """Validate the parsed contents of a part file and build the Part."""
    check_schema(data, "part.schema.json", source, PartError)
    vertices = _frozen(data["vertices"])
    problem = outline_problem(vertices)
    if problem:
        raise PartError(source, "vertices", problem)
    cg = None if data.get("center_of_mass") is None else _frozen(data["center_of_mass"])
    rho = data.get("radius_of_gyration")
    holes = _check_holes(vertices, data["holes"], source) if data.get("holes") else ()
    if holes:
        # the defaults become the uniform lamina's with its holes (thesis §2.1);
        # a part without holes takes part_geometry's defaults as before
        lam = lamina_properties(vertices, holes)
        if rho is None and cg is None:
            rho_used = lam.rho
        elif rho is None:   # the lamina's about the given CG (parallel axes)
            rho_used = float(np.sqrt(lam.rho ** 2 + np.sum((lam.cg - cg) ** 2)))
        else:
            rho_used = rho
        # the part's area is the lamina's: the outline's less its holes
        geom = replace(part_geometry(vertices, lam.cg if cg is None else cg, rho_used), area=lam.area)
    else:
        geom = part_geometry(vertices, cg, rho)
    if cg is not None and _cg_outside(geom):
        raise PartError(source, "center_of_mass",
                        f"({cg[0]:g}, {cg[1]:g}) is not strictly inside the convex hull of the vertices")
    names = data.get("edge_names")
    if names is not None:
        if len(names) != geom.n:
            raise PartError(source, "edge_names",
                            f"has {len(names)} names but the convex hull has {geom.n} edges "
                            "(one name per hull edge, counterclockwise from e_0)")
        geom = replace(geom, edge_names=tuple(names))
    goal = data.get("goal")
    if goal is not None:
        parse_state(geom, goal, source, "goal")
    return Part(
        name=data["name"],
        units=data["units"],
        vertices=vertices,
        center_of_mass=cg,
        radius_of_gyration=None if rho is None else float(rho),
        edge_names=None if names is None else tuple(names),
        mu_max=None if data.get("mu_max") is None else float(data["mu_max"]),
        restitution=None if data.get("restitution") is None else float(data["restitution"]),
        goal=goal,
        source=source,
        geometry=geom,
        holes=holes,
    )


def load_part(path) -> Part:
    """Read and validate a part file; raises PartError (exit code 2)."""
    return part_from_dict(read_json(path, PartError), str(path))
