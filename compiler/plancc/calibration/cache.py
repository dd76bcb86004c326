"""Calibration tables on disk: where, under which key, and reading them back
(docs/calibration.md, "The cache")."""

from __future__ import annotations

import hashlib
import json
import os
import sys
from dataclasses import replace
from typing import Callable, Iterable

from plancc.calibration.build import Progress, build_table
from plancc.calibration.table import FORMAT, CalibrationTable
from plancc.calibration.uncertainty import Uncertainty
from plancc.formats.planfile import canonical_description
from plancc.model.rig import Rig
from plancc.model.states import State


def cache_dir() -> str:
    base = os.environ.get("PLANCC_CACHE_DIR")
    if base:
        return base
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(xdg, "plancc")


def cache_key(geom, rig: Rig, rests: Iterable[State], unc: Uncertainty, engine: str | None = None) -> str:
    """Fingerprint of everything the table depends on. `engine`: the engine
    that simulates the trials (the native engine's `simulate.engine_id`);
    None: pymunk's, "pymunk <version>"."""
    from plancc.sim.model import MODEL_VERSION

    if engine is None:
        import pymunk

        engine = f"pymunk {pymunk.version}"

    text = json.dumps({
        "format": FORMAT, "part_rig": canonical_description(geom, rig),
        "rests": [[s.edge, s.palm] for s in sorted(rests)], "uncertainty": unc.as_json(),
        "engine": engine, "sim": MODEL_VERSION,
    }, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def cache_path(geom, rig: Rig, rests, unc: Uncertainty, engine: str | None = None) -> str:
    return os.path.join(cache_dir(), f"calib-{cache_key(geom, rig, sorted(rests), unc, engine)}.json")


def engine_of(simulate: Callable | None) -> str | None:
    """The engine of a simulate function, for the cache key: its `engine_id`
    (the native engine's), else None (pymunk, and the tests' fakes)."""
    return getattr(simulate, "engine_id", None)


def cached_table(geom, rig: Rig, rests, unc: Uncertainty, *, jobs: int | None = None,
                 progress: Progress | None = None, use_cache: bool = True,
                 simulate: Callable | None = None, scheduler=None) -> tuple[CalibrationTable, bool]:
    """(table, from_cache): the cached table for these inputs, else build and
    store it (`cache_path` names the file). A table with a slower speed
    starts from the cached one without it, when there is one.

    A cache file that cannot be read is rebuilt (and overwritten), never trusted.
    """
    rests = sorted(rests)
    engine = engine_of(simulate)
    path = cache_path(geom, rig, rests, unc, engine)
    if use_cache and os.path.exists(path):
        try:
            with open(path, encoding="utf-8") as f:
                return CalibrationTable.from_json(json.load(f)), True
        except (OSError, ValueError, KeyError, TypeError) as exc:
            sys.stderr.write(f"plancc: {path}: unreadable calibration cache ({exc}); rebuilding\n")
    base = None
    if use_cache and unc.slow_omega:
        # the same calibration without the slower speed, if cached, is the first pass of this one
        base_path = cache_path(geom, rig, rests, replace(unc, slow_omega=0.0), engine)
        try:
            with open(base_path, encoding="utf-8") as f:
                base = CalibrationTable.from_json(json.load(f))
        except (OSError, ValueError, KeyError, TypeError):
            base = None
    table = build_table(geom, rig, rests, unc, simulate=simulate, jobs=jobs, progress=progress, base=base,
                        scheduler=scheduler)
    if use_cache:
        try:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            tmp = f"{path}.{os.getpid()}.tmp"
            with open(tmp, "w", encoding="utf-8") as f:
                json.dump(table.as_json(), f)
            os.replace(tmp, path)
        except OSError as exc:
            sys.stderr.write(f"plancc: {path}: cannot store the calibration ({exc}); continuing\n")
    return table, False


def _engine_ids() -> list:
    """The cache-key engines a stored table may have: the native engine's
    (when built) and pymunk's (None)."""
    from plancc.sim import native

    ids = [None]
    if native.available():
        ids.insert(0, engine_of(native.simulate))
    return ids


def _matches(unc: Uncertainty, mu, restitution, servo_error_deg) -> bool:
    """Does the table's uncertainty round to what a plan header records (1e-4, 1e-2 deg)?"""
    def same(a, b, scale):
        return all(round(x * scale) == round(y * scale) for x, y in zip(a, b))

    return (same(unc.mu, mu, 1e4) and same(unc.restitution, restitution, 1e4)
            and same((unc.calib_error_deg,) * 2, servo_error_deg, 1e2))


def find_tables(geom, rig: Rig, rests, mu, restitution, servo_error_deg) -> list[tuple[str, CalibrationTable]]:
    """The cached tables made for this part and rig over this uncertainty
    (as a plan.bin v2 header records it: plancc verify and show find a
    calibrated plan's table so), newest first. A file counts when its name
    is the cache key of its own uncertainty with this part, rig and rest
    states (so it was built for them) and that uncertainty rounds to the
    header's; unreadable files are skipped."""
    import glob

    rests = sorted(rests)
    found = []
    for path in glob.glob(os.path.join(cache_dir(), "calib-*.json")):
        try:
            with open(path, encoding="utf-8") as f:
                table = CalibrationTable.from_json(json.load(f))
            mtime = os.path.getmtime(path)
        except (OSError, ValueError, KeyError, TypeError):
            continue
        unc = table.uncertainty
        if not _matches(unc, mu, restitution, servo_error_deg):
            continue
        name = os.path.basename(path)
        if any(os.path.basename(cache_path(geom, rig, rests, unc, e)) == name for e in _engine_ids()):
            found.append((mtime, path, table))
    return [(p, t) for _m, p, t in sorted(found, key=lambda x: (-x[0], x[1]))]
