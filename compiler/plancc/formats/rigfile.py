"""Reading a rig file (docs/rig-format.md).

plancc/formats/schemas/rig.schema.json defines the format; every key is optional
and a missing one takes the thesis rig's value, converted to the file's
units. Rig.limits_problem() then judges whether the limits can work. The
measured keys (mu_range, restitution_range, calib_error_deg, slip_deg:
plancc rig calibrate, docs/rig-setup.md) are checked here too but are not
part of the Rig. Every problem becomes one RigError "FILE: PLACE: problem".
"""

from __future__ import annotations

import math
from dataclasses import replace

from plancc.errors import RigError
from plancc.formats.partfile import TOP, check_schema, read_json
from plancc.model.rig import THESIS_RIG, Rig

# File key -> Rig field, for values taken over as they are.
_SCALARS = {
    "palm_length": "palm_length",
    "hinge_gap": "hinge_gap",
    "phi_min_rad": "phi_min",
    "omega_max_rad_s": "omega_max",
    "gravity": "gravity",
}
# File key (degrees) -> Rig field (radians).
_RANGES = {"left_palm_deg": "left_range", "right_palm_deg": "right_range"}


def _limits_place(problem: str) -> tuple[str, str]:
    """Split a Rig.limits_problem() text into (file key, rest) when it starts
    with a file key, so the message points at the line to fix."""
    for key in (*_SCALARS, *_RANGES):
        if problem.startswith(key):
            return key, problem[len(key):].lstrip(": ")
    return TOP, problem


# The measured keys: (low bound, high bound) of each value.
_MEASURED = {"mu_range": (0.0, math.inf), "restitution_range": (0.0, 1.0)}
MAX_CALIB_ERROR_DEG = 45.0


def _check_measured(data: dict, source: str) -> None:
    """The measured keys: finite, in range, low end not above high end."""
    for key, (lo, hi) in _MEASURED.items():
        if key not in data:
            continue
        a, b = (float(x) for x in data[key])
        if not (math.isfinite(a) and math.isfinite(b) and lo <= a <= b <= hi):
            rng = f"{lo:g} <= low <= high" + ("" if math.isinf(hi) else f" <= {hi:g}")
            raise RigError(source, key, f"must be a [low, high] pair with {rng}, got [{a:g}, {b:g}]")
    if "calib_error_deg" in data:
        v = float(data["calib_error_deg"])
        if not (math.isfinite(v) and 0 <= v <= MAX_CALIB_ERROR_DEG):
            raise RigError(source, "calib_error_deg", f"must be 0 ... {MAX_CALIB_ERROR_DEG:g} degrees, got {v:g}")
    for palm, angles in data.get("slip_deg", {}).items():
        for i, a in enumerate(angles):
            if not (math.isfinite(float(a)) and 0 < float(a) < 90):
                raise RigError(source, f"slip_deg.{palm}[{i}]", f"must be a tilt in (0, 90) degrees, got {a:g}")


def rig_from_dict(data: dict, source: str) -> Rig:
    """Validate the parsed contents of a rig file and build the Rig."""
    check_schema(data, "rig.schema.json", source, RigError)
    _check_measured(data, source)
    # Defaults are the thesis rig's physical values, whatever the file's units.
    rig = THESIS_RIG.in_units(data.get("units", THESIS_RIG.units))
    changes: dict = {field: float(data[key]) for key, field in _SCALARS.items() if key in data}
    changes.update({field: tuple(math.radians(float(d)) for d in data[key])
                    for key, field in _RANGES.items() if key in data})
    if "sliding_transfer" in data:
        changes["sliding_transfer"] = data["sliding_transfer"]
    rig = replace(rig, **changes)
    problem = rig.limits_problem()
    if problem:
        place, rest = _limits_place(problem)
        raise RigError(source, place, f"a rig with impossible limits: {rest}")
    return rig


def load_rig(path) -> Rig:
    """Read and validate a rig file; raises RigError (exit code 2)."""
    return rig_from_dict(read_json(path, RigError), str(path))


def read_rig_dict(path) -> dict:
    """The contents of a rig file as they are (every key kept, for
    updating the file), after the same checks as load_rig."""
    data = read_json(path, RigError)
    rig_from_dict(data, str(path))
    return data


def updated_rig_text(data: dict, changes: dict, source: str) -> str:
    """The rig file `data` with `changes` merged in (its other keys kept,
    in their order), checked as load_rig would, as JSON text."""
    import json

    merged = {**data, **changes}
    rig_from_dict(merged, source)
    return json.dumps(merged, indent=2) + "\n"
