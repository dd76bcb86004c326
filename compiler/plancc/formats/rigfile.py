"""Reading a rig file (docs/rig-format.md).

plancc/formats/schemas/rig.schema.json defines the format; every key is optional
and a missing one takes the thesis rig's value, converted to the file's
units. Rig.limits_problem() then judges whether the limits can work. Every
problem becomes one RigError "FILE: PLACE: problem".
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


def rig_from_dict(data: dict, source: str) -> Rig:
    """Validate the parsed contents of a rig file and build the Rig."""
    check_schema(data, "rig.schema.json", source, RigError)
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
