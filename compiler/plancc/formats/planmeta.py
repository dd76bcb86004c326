"""What a plan.bin version 2 says it is (docs/plan-format.md, "Version 2"):
its planning model, the uncertainty it was made for and the certificate of
a whole-plan certification, as stored in header bytes 26 … 55.

planfile.py reads and writes the rest of the file; this module holds the
v2 fields: their dataclasses, their quantisation (the rules of
docs/plan-format.md: 10⁻⁴ for friction, restitution and the Wilson bound,
10⁻² degree for the servo error) and their checks on the stored integers.

    >>> c = Certificate(trials=1000, successes=998, wilson_lower=0.9927, engine="native", seed=1)
    >>> decode_certificate(*encode_certificate(c)) == c
    True
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import NamedTuple

from plancc.formats.quantise import quantise

# model byte (offset 26); 0: not recorded (then no uncertainty either)
MODEL_CODES = {"thesis": 1, "robust": 2, "calibrated": 3}
MODEL_NAMES = {code: name for name, code in MODEL_CODES.items()}
# engine byte of the certificate (offset 50): the trial engine that certified
# the plan; a reader shows an id it does not know as "engine N"
ENGINE_CODES = {"pymunk": 1, "native": 2}
ENGINE_NAMES = {code: name for name, code in ENGINE_CODES.items()}

RATIO_SCALE = 10_000     # 1e-4: friction, restitution, the Wilson bound
SERVO_SCALE = 100        # 1e-2 degree
MAX_SERVO_ERROR = 4500   # 45 deg
MAX_RATIO = 0xFFFF

# bytes 26 … 55: model, reserved, mu lo/hi, e lo/hi, servo error left/right,
# trials, successes, wilson, engine, reserved, seed
EXT = struct.Struct("<BB6HIIHBBI")
EXT_OFFSET = 26
assert EXT.size == 30


@dataclass(frozen=True)
class PlanUncertainty:
    """The uncertainty a plan was made for: friction and restitution ranges
    (lo, hi) and each servo's constant angle error bound (left, right), deg."""

    mu: tuple[float, float]
    restitution: tuple[float, float]
    servo_error_deg: tuple[float, float]

    def __post_init__(self):
        for name in ("mu", "restitution", "servo_error_deg"):
            object.__setattr__(self, name, tuple(float(x) for x in getattr(self, name)))

    def as_json(self) -> dict:
        return {"mu": list(self.mu), "restitution": list(self.restitution),
                "servo_error_deg": list(self.servo_error_deg)}


@dataclass(frozen=True)
class Certificate:
    """A whole-plan certification: `successes` of `trials` simulated runs
    reached the goal; `wilson_lower` the Wilson 95 % lower bound of the
    success rate; `engine` the trial engine ("native", "pymunk" or an id the
    reader does not know, as an int); `seed` the trials' seed."""

    trials: int
    successes: int
    wilson_lower: float
    engine: str | int
    seed: int

    def as_json(self) -> dict:
        return {"trials": self.trials, "successes": self.successes, "wilson_lower": self.wilson_lower,
                "engine": self.engine, "seed": self.seed}


class Ext(NamedTuple):
    """The stored integers of bytes 26 … 55 (reserved bytes included)."""

    model: int = 0
    reserved1: int = 0
    mu_lo: int = 0
    mu_hi: int = 0
    e_lo: int = 0
    e_hi: int = 0
    servo_left: int = 0
    servo_right: int = 0
    trials: int = 0
    successes: int = 0
    wilson: int = 0
    engine: int = 0
    reserved2: int = 0
    seed: int = 0


def _uint(x, bits: int, what: str) -> int:
    if not isinstance(x, int) or isinstance(x, bool) or not 0 <= x < 1 << bits:
        raise ValueError(f"{what} must be an unsigned {bits}-bit integer, not {x!r}")
    return x


def encode_certificate(cert: Certificate | None) -> tuple[int, int, int, int, int]:
    """(trials, successes, wilson, engine, seed) as stored; all 0 for None
    (not certified). ValueError when a field cannot be stored."""
    if cert is None:
        return 0, 0, 0, 0, 0
    trials = _uint(cert.trials, 32, "certificate: trials")
    successes = _uint(cert.successes, 32, "certificate: successes")
    if isinstance(cert.engine, str):
        if cert.engine not in ENGINE_CODES:
            raise ValueError(f"certificate: unknown engine {cert.engine!r} (one of {', '.join(ENGINE_CODES)})")
        engine = ENGINE_CODES[cert.engine]
    else:
        engine = _uint(cert.engine, 8, "certificate: engine")
    wilson = quantise(cert.wilson_lower, RATIO_SCALE)
    return trials, successes, wilson, engine, _uint(cert.seed, 32, "certificate: seed")


def decode_certificate(trials: int, successes: int, wilson: int, engine: int, seed: int) -> Certificate | None:
    if trials == 0:
        return None
    return Certificate(trials, successes, wilson / RATIO_SCALE, ENGINE_NAMES.get(engine, engine), seed)


def to_ext(model: str | None, unc: PlanUncertainty | None, cert: Certificate | None) -> Ext:
    """The stored integers; ValueError when a field cannot be stored."""
    if model is not None and model not in MODEL_CODES:
        raise ValueError(f"unknown planning model {model!r} (one of {', '.join(MODEL_CODES)})")
    if model is None and unc is not None:
        raise ValueError("a plan that does not record its model records no uncertainty either")
    if model is not None and unc is None:
        raise ValueError(f"a version 2 plan of the {model} model records the uncertainty it was made for")
    q = [0] * 6
    if unc is not None:
        vals = (*unc.mu, *unc.restitution, *unc.servo_error_deg)
        names = ("mu lo", "mu hi", "restitution lo", "restitution hi", "left servo error", "right servo error")
        scales = (RATIO_SCALE,) * 4 + (SERVO_SCALE,) * 2
        for i, (x, s, name) in enumerate(zip(vals, scales, names)):
            q[i] = quantise(x, s)
            if not 0 <= q[i] <= MAX_RATIO:
                raise ValueError(f"uncertainty: {name} = {x!r} does not fit the format "
                                 f"(stored {q[i]}, allowed 0 … {MAX_RATIO} in units of 1/{s})")
    trials, successes, wilson, engine, seed = encode_certificate(cert)
    return Ext(MODEL_CODES.get(model, 0), 0, *q, trials, successes, wilson, engine, 0, seed)


def from_ext(v: Ext) -> tuple[str | None, PlanUncertainty | None, Certificate | None]:
    model = MODEL_NAMES.get(v.model)
    unc = None
    if model is not None:
        r = RATIO_SCALE
        unc = PlanUncertainty((v.mu_lo / r, v.mu_hi / r), (v.e_lo / r, v.e_hi / r),
                              (v.servo_left / SERVO_SCALE, v.servo_right / SERVO_SCALE))
    return model, unc, decode_certificate(v.trials, v.successes, v.wilson, v.engine, v.seed)


def ext_problem(v: Ext, thesis_flag: bool) -> tuple[str, str] | None:
    """(place, problem) of the first v2 field that breaks the format, in the
    order of docs/plan-format.md "Errors", or None."""
    if v.model not in MODEL_NAMES and v.model != 0:
        return "header", f"unknown model {v.model} (0 not recorded, 1 thesis, 2 robust, 3 calibrated)"
    if thesis_flag != (v.model == MODEL_CODES["thesis"]):
        name = MODEL_NAMES.get(v.model, "not recorded")
        return "header", (f"flag bit 1 (thesis model) is {'set' if thesis_flag else 'clear'} "
                          f"but the model is {name}")
    ranges = (v.mu_lo, v.mu_hi, v.e_lo, v.e_hi, v.servo_left, v.servo_right)
    if v.model == 0 and any(ranges):
        return "header", "the model is not recorded (0) but the uncertainty is not zero"
    if v.mu_lo > v.mu_hi:
        return "header", f"mu range {v.mu_lo}..{v.mu_hi}: lo above hi"
    if v.e_lo > v.e_hi or v.e_hi > RATIO_SCALE:
        return "header", f"restitution range {v.e_lo}..{v.e_hi}: must be lo <= hi <= {RATIO_SCALE}"
    for name, x in (("left", v.servo_left), ("right", v.servo_right)):
        if x > MAX_SERVO_ERROR:
            return "header", f"{name} servo error {x} is over {MAX_SERVO_ERROR} (45 deg)"
    if v.trials == 0:
        if v.successes or v.wilson or v.engine or v.seed:
            return "certificate", "trials 0 (not certified) but the other certificate fields are not zero"
        return None
    if v.successes > v.trials:
        return "certificate", f"successes {v.successes} over trials {v.trials}"
    if v.wilson > RATIO_SCALE:
        return "certificate", f"Wilson lower bound {v.wilson} is over {RATIO_SCALE} (1)"
    if v.engine == 0:
        return "certificate", "engine 0 in a certificate (0 only when not certified)"
    return None
