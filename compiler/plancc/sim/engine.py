"""Which engine runs the trials (docs/simulation.md, "The native trial
engine", "The Box2D engine"): "native", the C++ trial engine
(plancc.sim.native), the default when it is built; "pymunk", the reference
(plancc.sim.runner); "box2d", an independent engine for `plancc verify`
only (plancc.sim.box2d_engine; the calibration runs on Chipmunk:
CALIBRATION_ENGINES).

    from plancc.sim.engine import engine_named, available_engines
    eng = engine_named(None)          # the default: native if built, else pymunk
    out = eng.simulate(geom, rig, samples, start, eng.Physics(mu=0.2, restitution=0.1))

An engine is an object with the attributes `name`, `simulate` and
`Physics` (what `plancc verify` calls a backend). The native simulate
function carries `engine_id`, the engine of the calibration cache key
(plancc.calibration.cache.cache_key); pymunk's has none, and keeps its key.
Asking for "native" where it is not built gives pymunk, with one line on
standard error saying so (once per process); asking for "box2d" without the
Box2D package is a ValueError naming the package to install.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Callable

from plancc.sim import box2d_engine, native
from plancc.sim.model import Physics
from plancc.sim.runner import simulate as pymunk_simulate

NATIVE, PYMUNK, BOX2D = "native", "pymunk", "box2d"
ENGINES = (NATIVE, PYMUNK, BOX2D)
CALIBRATION_ENGINES = (NATIVE, PYMUNK)   # the plans are calibrated on Chipmunk

_warned: list = []


@dataclass(frozen=True)
class Engine:
    name: str
    simulate: Callable
    Physics: type = Physics


def available_engines() -> tuple[str, ...]:
    """The engines this installation can run, the default first."""
    names = (NATIVE, PYMUNK) if native.available() else (PYMUNK,)
    return names + ((BOX2D,) if box2d_engine.available() else ())


def default_engine() -> str:
    return available_engines()[0]


def fallback_message() -> str:
    return (f"plancc: the native trial engine is not built ({native.MISSING}); "
            f"running the trials on pymunk (tools/setup.sh builds it)")


def box2d_missing_message() -> str:
    return (f"the box2d engine needs the Python package Box2D ({box2d_engine.missing()}): "
            f"pip install Box2D==2.3.10 (tools/setup.sh installs it)")


def engine_named(name: str | None = None) -> Engine:
    """The engine `name` ("native", "pymunk", "box2d"; None: the default)."""
    if name is None:
        name = NATIVE
    if name not in ENGINES:
        raise ValueError(f"unknown engine {name!r} (one of: {', '.join(ENGINES)})")
    if name == BOX2D:
        if not box2d_engine.available():
            raise ValueError(box2d_missing_message())
        return Engine(BOX2D, box2d_engine.simulate)
    if name == NATIVE and native.available():
        return Engine(NATIVE, native.simulate)
    if name == NATIVE and not _warned:
        sys.stderr.write(fallback_message() + "\n")
        _warned.append(True)
    return Engine(PYMUNK, pymunk_simulate)


def calibration_engine(name: str | None = None) -> Engine:
    """engine_named(name) for a calibration: a ValueError for an engine
    that is not one of CALIBRATION_ENGINES (box2d checks plans, it does not make them)."""
    if name is not None and name not in CALIBRATION_ENGINES:
        raise ValueError(f"the calibration runs on {' or '.join(CALIBRATION_ENGINES)}; "
                         f"{name} is for plancc verify only")
    return engine_named(name)


def simulate_with(name: str | None = None) -> Callable:
    """The simulate function of engine `name` (see engine_named)."""
    return engine_named(name).simulate
