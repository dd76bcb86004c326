"""plan.bin versions 1 and 2: encoding, decoding and validation (docs/plan-format.md).

docs/plan-format.md is the definition; this module implements it exactly.
All checks are done on the integers stored in the file, so the encoder
(which quantises a Plan and then runs the decoder's checks on the result)
and the decoder accept exactly the same files, and the firmware can repeat
the checks without floating point.

Longer than 400 lines: one format, one module. The encoder, the decoder and
the checks of every field stay side by side, so the byte layout is written
in one place only (the v2 header's model, uncertainty and certificate
fields are in plancc.formats.planmeta).

Version 2 (written by default) adds the planning model, the uncertainty
the plan was made for and a certificate block; version 1 is still read
(and written when a Plan says version=1, as for the v1 test vectors).

Quantisation: a value x is stored as the integer nearest to x * scale,
halves rounded away from zero (`quantise`), with scale 10**4 for angles,
friction and restitution, 10**3 for palm speeds and the acceleration,
10**2 for the margin in degrees and 50 for the dwell (20 ms units). A
decoded value is q / scale. decode(encode(p)) is therefore a fixed point:
encoding it again gives the same bytes (`quantise_plan` gives that plan
without going through bytes).
"""

from __future__ import annotations

import json
import os
import struct
import zlib
from dataclasses import dataclass, replace
from typing import NamedTuple

from plancc.errors import PlanError
from plancc.formats import planmeta
from plancc.formats.planmeta import Certificate, PlanUncertainty
from plancc.formats.quantise import quantise
from plancc.model.states import LEFT, PALMS, RIGHT, State

MAGIC = b"PALM"
VERSION = 2          # what encode_plan writes by default
VERSIONS = (1, 2)    # what decode_plan reads
HEADER_SIZES = {1: 28, 2: 56}
STEP_SIZE = 8
CRC_SIZE = 4
MAX_SIZE = 448       # one EEPROM plan slot (firmware/store.h)
# the most steps that fit MAX_SIZE: 52 (v1: 32 + 8n), 48 (v2: 60 + 8n)
MAX_STEPS_OF = {v: (MAX_SIZE - h - CRC_SIZE) // STEP_SIZE for v, h in HEADER_SIZES.items()}
MAX_STEPS = MAX_STEPS_OF[VERSION]
HEADER_SIZE = HEADER_SIZES[VERSION]
MIN_SIZE = min(HEADER_SIZES.values()) + STEP_SIZE + CRC_SIZE  # 36 (a v1 plan of one step)
MIN_EDGES, MAX_EDGES = 3, 127
UNKNOWN_STATE = 0xFF

FLAG_UNKNOWN_START = 0x01
FLAG_THESIS_MODEL = 0x02
FLAG_SLIDING_TRANSFER = 0x04
FLAGS_RESERVED = 0xF8

# Scales: stored integer = value * scale.
ANGLE_SCALE = 10_000  # 1e-4 rad
SPEED_SCALE = 1_000  # 1e-3 rad/s (omega) and 1e-3 rad/s^2 (accel)
RATIO_SCALE = 10_000  # 1e-4 (mu_max, restitution)
MARGIN_SCALE = 100  # 1e-2 degree
DWELL_SCALE = 50  # 20 ms units

# pi and beta_max in angle units: PHI_MAX = round(pi * 1e4); see beta_max_units.
PHI_MAX = 31416

KIND_CODES = {
    "TILT_CW": 1,
    "TILT_CCW": 2,
    "SQUEEZE_HOLD_LEFT": 3,
    "SQUEEZE_HOLD_RIGHT": 4,
    "MOVE": 5,
}
KIND_NAMES = {code: name for name, code in KIND_CODES.items()}
KINDS = tuple(KIND_CODES)

_COMMON = struct.Struct("<4s6BHHHhHIH")   # bytes 0 … 25, the same in both versions
_V1_RESERVED = struct.Struct("<H")          # v1: bytes 26-27
_STEP = struct.Struct("<BBHhH")
_CRC = struct.Struct("<I")
assert _COMMON.size == planmeta.EXT_OFFSET and _STEP.size == STEP_SIZE
assert _COMMON.size + _V1_RESERVED.size == HEADER_SIZES[1]
assert _COMMON.size + planmeta.EXT.size == HEADER_SIZES[2]


@dataclass(frozen=True)
class Step:
    """One step: a straight segment in (phi, beta) to (phi, beta), the speed
    limit `omega` of the faster palm (rad/s) and the settling `dwell` (s)."""

    kind: str
    phi: float
    beta: float
    omega: float
    dwell: float


@dataclass(frozen=True)
class Plan:
    """A decoded (or to-be-encoded) plan. Angles in radians, accel in rad/s^2.

    `start` is None for an unknown start (a homing plan, flag bit 0).
    `fingerprint` identifies the part and rig the plan was made for
    (`fingerprint()`); `margin_min_deg` is the plan's smallest phi margin.
    `model` is the planning model ("thesis", "robust", "calibrated"; None:
    not recorded, as in a v1 file without flag bit 1), `uncertainty` what
    the plan was made for (None: not recorded), `certificate` its
    whole-plan certification (None: not certified; `with_certificate`).
    `version` is the file version it is (or is to be) stored in.
    """

    steps: tuple[Step, ...]
    load_phi: float
    load_beta: float
    accel: float
    start: State | None
    goal: State
    edge_count: int
    mu_max: float
    restitution: float
    fingerprint: int
    margin_min_deg: float
    thesis_model: bool = False
    sliding_transfer: bool = False
    model: str | None = None
    uncertainty: PlanUncertainty | None = None
    certificate: Certificate | None = None
    version: int = VERSION

    def __post_init__(self):
        object.__setattr__(self, "steps", tuple(self.steps))
        # flag bit 1 and the model say the same: either may be given
        if self.model is None and self.thesis_model:
            object.__setattr__(self, "model", "thesis")
        elif self.model == "thesis":
            object.__setattr__(self, "thesis_model", True)
        elif self.thesis_model:
            raise ValueError(f"thesis_model is set but the model is {self.model!r}")
        if self.start is not None and not isinstance(self.start, State):
            object.__setattr__(self, "start", State(*self.start))
        if not isinstance(self.goal, State):
            object.__setattr__(self, "goal", State(*self.goal))

    @property
    def unknown_start(self) -> bool:
        return self.start is None


def with_certificate(plan: Plan, certificate: Certificate | None) -> Plan:
    """`plan` with its certificate set (None: not certified); a v2 plan."""
    if plan.version != 2:
        raise ValueError(f"a version {plan.version} plan has no certificate (version 2 has)")
    return replace(plan, certificate=certificate)


def certify(data: bytes, certificate: Certificate | None, source: str = "plan") -> bytes:
    """The bytes of the v2 plan `data` with its certificate block set (its
    id, the CRC, changes with it). PlanError if `data` is not a valid plan,
    ValueError if it is v1 or the certificate cannot be stored."""
    return encode_plan(with_certificate(decode_plan(data, source), certificate))


# ------------------------------------------------------------- quantisation

def beta_max_units(phi_units: int) -> int:
    """round(beta_max(phi) * 1e4) for phi = phi_units * 1e-4, in integers.

    beta_max = (pi - phi)/2; (pi * 1e4 - phi_units)/2 has a fractional part of
    0.963 (phi_units even) or 0.463 (odd), never near a half, so the rounded
    value is 15708 - ceil(phi_units / 2) exactly.
    """
    return 15708 - (phi_units + 1) // 2


class _Ints(NamedTuple):
    """The integer fields of a plan, as stored (steps: kind, dwell, phi, beta, omega)."""

    flags: int
    start: int
    goal: int
    edge_count: int
    mu_max: int
    restitution: int
    load_phi: int
    load_beta: int
    accel: int
    fingerprint: int
    margin_min: int
    steps: tuple[tuple[int, int, int, int, int], ...]
    version: int = VERSION
    ext: planmeta.Ext = planmeta.Ext()   # v2 bytes 26 … 55 (all 0 in v1)
    reserved: int = 0                    # v1 bytes 26-27


def _state_byte(s: State, n: int, what: str) -> int:
    if not isinstance(s, tuple) or len(s) != 2:
        raise ValueError(f"{what}: not a State(edge, palm): {s!r}")
    edge, palm = s
    if palm not in PALMS:
        raise ValueError(f"{what}: palm must be {LEFT!r} or {RIGHT!r}, not {palm!r}")
    if not isinstance(edge, int) or isinstance(edge, bool) or not 0 <= edge < n:
        raise ValueError(f"{what}: edge must be an integer 0 … {n - 1}, not {edge!r}")
    return edge * 2 + PALMS.index(palm)


def _fit(x: float, scale: int, lo: int, hi: int, what: str) -> int:
    q = quantise(x, scale)
    if not lo <= q <= hi:
        raise ValueError(f"{what} = {x!r} does not fit the format "
                         f"(stored {q}, allowed {lo} … {hi} in units of 1/{scale})")
    return q


def _to_ints(plan: Plan) -> _Ints:
    """Quantise `plan` field by field; ValueError if a field cannot be stored."""
    n = plan.edge_count
    if plan.version not in VERSIONS:
        raise ValueError(f"plan.bin version {plan.version!r} is not one of {VERSIONS}")
    if not isinstance(n, int) or isinstance(n, bool) or not MIN_EDGES <= n <= MAX_EDGES:
        raise ValueError(f"edge_count must be an integer {MIN_EDGES} … {MAX_EDGES}, not {n!r}")
    most = MAX_STEPS_OF[plan.version]
    if not 1 <= len(plan.steps) <= most:
        raise ValueError(f"a version {plan.version} plan has 1 … {most} steps, not {len(plan.steps)}")
    if plan.version == 1:
        if plan.model not in (None, "thesis") or plan.uncertainty is not None or plan.certificate is not None:
            raise ValueError("a version 1 plan records no model (but the thesis flag), uncertainty "
                             "or certificate: write version 2")
        ext = planmeta.Ext()
    else:
        ext = planmeta.to_ext(plan.model, plan.uncertainty, plan.certificate)
    flags = ((FLAG_UNKNOWN_START if plan.start is None else 0)
             | (FLAG_THESIS_MODEL if plan.thesis_model else 0)
             | (FLAG_SLIDING_TRANSFER if plan.sliding_transfer else 0))
    start = UNKNOWN_STATE if plan.start is None else _state_byte(plan.start, n, "start")
    goal = _state_byte(plan.goal, n, "goal")
    fp = plan.fingerprint
    if not isinstance(fp, int) or isinstance(fp, bool) or not 0 <= fp <= 0xFFFFFFFF:
        raise ValueError(f"fingerprint must be an unsigned 32-bit integer, not {fp!r}")
    steps = []
    for i, s in enumerate(plan.steps, 1):
        if s.kind not in KIND_CODES:
            raise ValueError(f"step {i}: unknown kind {s.kind!r} (one of {', '.join(KINDS)})")
        steps.append((
            KIND_CODES[s.kind],
            _fit(s.dwell, DWELL_SCALE, 0, 255, f"step {i}: dwell"),
            _fit(s.phi, ANGLE_SCALE, 0, 0xFFFF, f"step {i}: phi"),
            _fit(s.beta, ANGLE_SCALE, -0x8000, 0x7FFF, f"step {i}: beta"),
            _fit(s.omega, SPEED_SCALE, 0, 0xFFFF, f"step {i}: omega"),
        ))
    return _Ints(
        flags=flags, start=start, goal=goal, edge_count=n,
        mu_max=_fit(plan.mu_max, RATIO_SCALE, 0, 0xFFFF, "mu_max"),
        restitution=_fit(plan.restitution, RATIO_SCALE, 0, 0xFFFF, "restitution"),
        load_phi=_fit(plan.load_phi, ANGLE_SCALE, 0, 0xFFFF, "load_phi"),
        load_beta=_fit(plan.load_beta, ANGLE_SCALE, -0x8000, 0x7FFF, "load_beta"),
        accel=_fit(plan.accel, SPEED_SCALE, 0, 0xFFFF, "accel"),
        fingerprint=fp,
        margin_min=_fit(plan.margin_min_deg, MARGIN_SCALE, 0, 0xFFFF, "margin_min_deg"),
        steps=tuple(steps), version=plan.version, ext=ext,
    )


def _from_ints(v: _Ints) -> Plan:
    def state(b: int) -> State:
        return State(b >> 1, PALMS[b & 1])

    if v.version == 1:
        model, unc, cert = ("thesis" if v.flags & FLAG_THESIS_MODEL else None), None, None
    else:
        model, unc, cert = planmeta.from_ext(v.ext)
    return Plan(
        steps=tuple(Step(KIND_NAMES[k], phi / ANGLE_SCALE, beta / ANGLE_SCALE,
                         omega / SPEED_SCALE, dwell / DWELL_SCALE)
                    for k, dwell, phi, beta, omega in v.steps),
        load_phi=v.load_phi / ANGLE_SCALE,
        load_beta=v.load_beta / ANGLE_SCALE,
        accel=v.accel / SPEED_SCALE,
        start=None if v.flags & FLAG_UNKNOWN_START else state(v.start),
        goal=state(v.goal),
        edge_count=v.edge_count,
        mu_max=v.mu_max / RATIO_SCALE,
        restitution=v.restitution / RATIO_SCALE,
        fingerprint=v.fingerprint,
        margin_min_deg=v.margin_min / MARGIN_SCALE,
        thesis_model=bool(v.flags & FLAG_THESIS_MODEL),
        sliding_transfer=bool(v.flags & FLAG_SLIDING_TRANSFER),
        model=model, uncertainty=unc, certificate=cert, version=v.version,
    )


def quantise_plan(plan: Plan) -> Plan:
    """`plan` with every field rounded as the encoder stores it (no validation
    beyond what quantising needs); equals decode_plan(encode_plan(plan))."""
    return _from_ints(_to_ints(plan))


# --------------------------------------------------------------- validation

class _Invalid(Exception):
    def __init__(self, place: str, problem: str):
        super().__init__(f"{place}: {problem}")
        self.place = place
        self.problem = problem


def _point_problem(phi: int, beta: int) -> str | None:
    if not 1 <= phi <= PHI_MAX:
        return f"phi {phi} is outside 1 … {PHI_MAX} (0 < phi <= pi)"
    bmax = beta_max_units(phi)
    if abs(beta) > bmax + 1:
        return (f"beta {beta} is outside ±{bmax + 1} (|beta| <= beta_max(phi) + 1 unit; "
                f"the cone's mouth must stay open)")
    return None


def _check(v: _Ints) -> None:
    """Every semantic check of docs/plan-format.md "Errors" after the CRC, in
    the order listed there; raises _Invalid(place, problem)."""
    if v.flags & FLAGS_RESERVED:
        raise _Invalid("header", f"flags 0x{v.flags:02X}: reserved bits 3-7 are not zero")
    if v.version == 1 and v.reserved != 0:
        raise _Invalid("header", f"reserved bytes 26-27 are not zero (0x{v.reserved:04X})")
    if v.version == 2 and (v.ext.reserved1 or v.ext.reserved2):
        raise _Invalid("header", f"reserved bytes 27 and 51 are not zero "
                                 f"(0x{v.ext.reserved1:02X}, 0x{v.ext.reserved2:02X})")
    n = v.edge_count
    if not MIN_EDGES <= n <= MAX_EDGES:
        raise _Invalid("header", f"edge count {n} is outside {MIN_EDGES} … {MAX_EDGES}")
    if v.flags & FLAG_UNKNOWN_START:
        if v.start != UNKNOWN_STATE:
            raise _Invalid("header", f"flag bit 0 (unknown start) is set but start is "
                                     f"0x{v.start:02X}, not FF")
    elif v.start >= 2 * n:
        raise _Invalid("header", f"start state byte 0x{v.start:02X} is not a state of a "
                                 f"{n}-edge part (must be < {2 * n}, or FF with flag bit 0)")
    if v.goal >= 2 * n:
        raise _Invalid("header", f"goal state byte 0x{v.goal:02X} is not a state of a "
                                 f"{n}-edge part (must be < {2 * n})")
    if v.accel == 0:
        raise _Invalid("header", "accel is 0 (must be > 0)")
    why = _point_problem(v.load_phi, v.load_beta)
    if why:
        raise _Invalid("header", f"loading pose: {why}")
    if v.version == 2:
        bad = planmeta.ext_problem(v.ext, bool(v.flags & FLAG_THESIS_MODEL))
        if bad:
            raise _Invalid(*bad)
    phi0, beta0 = v.load_phi, v.load_beta
    for i, (kind, _dwell, phi, beta, omega) in enumerate(v.steps, 1):
        place = f"step {i}"
        name = KIND_NAMES.get(kind)
        if name is None:
            raise _Invalid(place, f"unknown step kind {kind} (1 … 5)")
        if omega == 0:
            raise _Invalid(place, "omega is 0 (must be > 0)")
        why = _point_problem(phi, beta)
        if why:
            raise _Invalid(place, f"end point: {why}")
        why = _kind_problem(name, phi0, beta0, phi, beta)
        if why:
            raise _Invalid(place, f"{name}: {why}")
        phi0, beta0 = phi, beta


def _kind_problem(name: str, phi0: int, beta0: int, phi: int, beta: int) -> str | None:
    if name in ("TILT_CW", "TILT_CCW"):
        if phi != phi0:
            return f"a tilt keeps phi, but phi goes from {phi0} to {phi}"
        want = beta_max_units(phi) * (-1 if name == "TILT_CW" else 1)
        palm = "right" if name == "TILT_CW" else "left"
        if abs(beta - want) > 1:
            return f"must end with the {palm} palm horizontal (beta {want} ± 1), not beta {beta}"
    elif name in ("SQUEEZE_HOLD_LEFT", "SQUEEZE_HOLD_RIGHT"):
        # Holding the left palm: d(beta) = -d(phi)/2; the right: +d(phi)/2; +-2 units.
        dphi, dbeta = phi - phi0, beta - beta0
        if name == "SQUEEZE_HOLD_LEFT":
            err, palm, sign = 2 * dbeta + dphi, "left", "-"
        else:
            err, palm, sign = 2 * dbeta - dphi, "right", "+"
        if abs(err) > 4:
            return (f"the {palm} palm must keep its angle (d beta = {sign}d phi / 2 within 2 units), "
                    f"but d phi = {dphi}, d beta = {dbeta}")
    return None


# ----------------------------------------------------------- encode/decode

def _pack(v: _Ints) -> bytes:
    head = _COMMON.pack(MAGIC, v.version, v.flags, len(v.steps), v.start, v.goal, v.edge_count,
                        v.mu_max, v.restitution, v.load_phi, v.load_beta, v.accel,
                        v.fingerprint, v.margin_min)
    head += _V1_RESERVED.pack(0) if v.version == 1 else planmeta.EXT.pack(*v.ext)
    body = head + b"".join(_STEP.pack(*s) for s in v.steps)
    return body + _CRC.pack(zlib.crc32(body))


def encode_plan(plan: Plan) -> bytes:
    """plan.bin bytes of `plan` in its `version` (quantised as `quantise`).
    Raises ValueError if the plan cannot be encoded (a field out of range,
    over 48 steps in v2, 52 in v1) or if the quantised plan fails a check of
    the decoder."""
    v = _to_ints(plan)
    try:
        _check(v)
    except _Invalid as e:
        raise ValueError(f"invalid plan: {e}") from None
    return _pack(v)


def decode_plan(data: bytes, source: str = "plan") -> Plan:
    """Decode and validate plan.bin bytes of version 1 or 2; every problem
    raises PlanError(source, place, problem) with place "(file)", "header",
    "crc", "certificate" or "step K" (steps numbered from 1)."""
    data = bytes(data)
    size = len(data)
    if size < MIN_SIZE:
        raise PlanError(source, "(file)", f"too short: {size} bytes (a plan has at least {MIN_SIZE})")
    if size > MAX_SIZE:
        raise PlanError(source, "(file)", f"too long: {size} bytes (a plan has at most {MAX_SIZE})")
    (magic, version, flags, count, start, goal, edges, mu, e, lphi, lbeta, accel, fp,
     margin) = _COMMON.unpack_from(data, 0)
    if magic != MAGIC:
        raise PlanError(source, "header", f"bad magic {magic.hex(' ').upper()} "
                                          f"(a plan file starts with 'PALM', 50 41 4C 4D)")
    if version not in VERSIONS:
        raise PlanError(source, "header", f"unknown version {version} (this reader knows versions "
                                          f"{' and '.join(map(str, VERSIONS))})")
    most, head = MAX_STEPS_OF[version], HEADER_SIZES[version]
    if count == 0:
        raise PlanError(source, "header", f"step count is 0 (a plan has 1 … {most} steps)")
    if count > most:
        raise PlanError(source, "header", f"step count {count} is over {most} (version {version})")
    want = head + STEP_SIZE * count + CRC_SIZE
    if size != want:
        raise PlanError(source, "header", f"step count {count} does not match the file length "
                                          f"{size} bytes ({count} steps make {want} in version {version})")
    stored = _CRC.unpack_from(data, size - CRC_SIZE)[0]
    computed = zlib.crc32(data[:size - CRC_SIZE])
    if stored != computed:
        raise PlanError(source, "crc", f"CRC mismatch: stored 0x{stored:08X}, computed "
                                       f"0x{computed:08X} (the file is damaged)")
    steps = tuple(_STEP.unpack_from(data, head + STEP_SIZE * i) for i in range(count))
    if version == 1:
        ext, reserved = planmeta.Ext(), _V1_RESERVED.unpack_from(data, planmeta.EXT_OFFSET)[0]
    else:
        ext, reserved = planmeta.Ext(*planmeta.EXT.unpack_from(data, planmeta.EXT_OFFSET)), 0
    v = _Ints(flags, start, goal, edges, mu, e, lphi, lbeta, accel, fp, margin, steps, version, ext, reserved)
    try:
        _check(v)
    except _Invalid as err:
        raise PlanError(source, err.place, err.problem) from None
    return _from_ints(v)


def plan_id(data: bytes) -> int:
    """The plan's id: its stored CRC (the last four bytes, little-endian).
    Does not validate; ValueError if `data` is too short to be a plan."""
    if len(data) < MIN_SIZE:
        raise ValueError(f"not a plan: {len(data)} bytes")
    return _CRC.unpack_from(bytes(data), len(data) - CRC_SIZE)[0]


def read_plan_bytes(path) -> bytes:
    """The bytes of the file at `path`; any failure to read it raises PlanError."""
    source = str(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_SIZE + 1)  # a longer file is not a plan: do not read it all
            if len(data) > MAX_SIZE:
                size = os.fstat(f.fileno()).st_size
                raise PlanError(source, "(file)", f"too long: {max(size, len(data))} bytes "
                                                  f"(a plan has at most {MAX_SIZE})")
            return data
    except FileNotFoundError:
        raise PlanError(source, "(file)", "no such file") from None
    except IsADirectoryError:
        raise PlanError(source, "(file)", "is a directory, not a file") from None
    except PermissionError:
        raise PlanError(source, "(file)", "permission denied") from None
    except OSError as e:
        raise PlanError(source, "(file)", f"cannot read: {e.strerror or e}") from None


def read_plan(path) -> Plan:
    """Read and decode the plan file at `path`; every problem raises PlanError."""
    return decode_plan(read_plan_bytes(path), str(path))


# ------------------------------------------------------------- fingerprint

def _num(x) -> str:
    s = f"{float(x):.9f}"
    return "0.000000000" if s == "-0.000000000" else s


def canonical_description(part_geometry, rig) -> str:
    """The canonical text that `fingerprint` hashes (see there)."""
    hull = "[" + ",".join(f"[{_num(x)},{_num(y)}]" for x, y in part_geometry.hull) + "]"
    cg = f"[{_num(part_geometry.cg[0])},{_num(part_geometry.cg[1])}]"
    r = {
        "gravity": _num(rig.gravity),
        "hinge_gap": _num(rig.hinge_gap),
        "left_range": f"[{_num(rig.left_range[0])},{_num(rig.left_range[1])}]",
        "omega_max": _num(rig.omega_max),
        "palm_length": _num(rig.palm_length),
        "phi_min": _num(rig.phi_min),
        "right_range": f"[{_num(rig.right_range[0])},{_num(rig.right_range[1])}]",
        "sliding_transfer": "true" if rig.sliding_transfer else "false",
        "units": json.dumps(str(rig.units), ensure_ascii=True),
    }
    rig_text = "{" + ",".join(f'"{k}":{v}' for k, v in sorted(r.items())) + "}"
    return f'{{"cg":{cg},"hull":{hull},"rho":{_num(part_geometry.rho)},"rig":{rig_text}}}'


def fingerprint(part_geometry, rig) -> int:
    """CRC-32 (zlib.crc32) of the canonical description of a part and a rig.

    The canonical description is one line of ASCII JSON, no whitespace, keys
    in alphabetical order at every level::

        {"cg":[X,Y],"hull":[[X0,Y0],[X1,Y1],...],"rho":R,
         "rig":{"gravity":G,"hinge_gap":H,"left_range":[LO,HI],"omega_max":W,
                "palm_length":L,"phi_min":P,"right_range":[LO,HI],
                "sliding_transfer":true|false,"units":"cm"}}

    - hull: the convex hull vertices v_0 … v_{N-1} in plancc's order
      (counterclockwise, v_0 the left end of e_0, docs/mechanics.md), in the
      part's coordinates and units; cg the centre of gravity; rho the radius
      of gyration;
    - rig: every field of plancc.model.rig.Rig as given (angles in radians); pass the
      rig already converted to the part's units (Rig.in_units), as the CLI
      does, so that one physical set-up has one fingerprint;
    - every number is written in fixed point with exactly 9 decimals
      (printf "%.9f", i.e. rounded to 1e-9), "-0.000000000" written as
      "0.000000000"; booleans as true/false; the units as a JSON string.
    """
    return zlib.crc32(canonical_description(part_geometry, rig).encode("ascii"))
