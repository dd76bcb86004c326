"""Which engine runs the trials (docs/simulation.md, "The native trial
engine"): "native", the C++ trial engine (plancc.sim.native), the default
when it is built; "pymunk", the reference (plancc.sim.runner).

    from plancc.sim.engine import engine_named, available_engines
    eng = engine_named(None)          # the default: native if built, else pymunk
    out = eng.simulate(geom, rig, samples, start, eng.Physics(mu=0.2, restitution=0.1))

An engine is an object with the attributes `name`, `simulate` and
`Physics` (what `plancc verify` calls a backend). The native simulate
function carries `engine_id`, the engine of the calibration cache key
(plancc.calibration.cache.cache_key); pymunk's has none, and keeps its key.
Asking for "native" where it is not built gives pymunk, with one line on
standard error saying so (once per process).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Callable

from plancc.sim import native
from plancc.sim.model import Physics
from plancc.sim.runner import simulate as pymunk_simulate

NATIVE, PYMUNK = "native", "pymunk"
ENGINES = (NATIVE, PYMUNK)

_warned: list = []


@dataclass(frozen=True)
class Engine:
    name: str
    simulate: Callable
    Physics: type = Physics


def available_engines() -> tuple[str, ...]:
    """The engines this installation can run, the default first."""
    return ENGINES if native.available() else (PYMUNK,)


def default_engine() -> str:
    return available_engines()[0]


def fallback_message() -> str:
    return (f"plancc: the native trial engine is not built ({native.MISSING}); "
            f"running the trials on pymunk (tools/setup.sh builds it)")


def engine_named(name: str | None = None) -> Engine:
    """The engine `name` ("native", "pymunk"; None: the default)."""
    if name is None:
        name = NATIVE
    if name not in ENGINES:
        raise ValueError(f"unknown engine {name!r} (one of: {', '.join(ENGINES)})")
    if name == NATIVE and native.available():
        return Engine(NATIVE, native.simulate)
    if name == NATIVE and not _warned:
        sys.stderr.write(fallback_message() + "\n")
        _warned.append(True)
    return Engine(PYMUNK, pymunk_simulate)


def simulate_with(name: str | None = None) -> Callable:
    """The simulate function of engine `name` (see engine_named)."""
    return engine_named(name).simulate
