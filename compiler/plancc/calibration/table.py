"""The calibration table: per rest state and tilt direction, the outcome
counts at each sampled opening, and what they allow (docs/calibration.md,
"The table")."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

from plancc.calibration.trials import FAILURES, key_state
from plancc.calibration.uncertainty import Uncertainty
from plancc.model.rig import Rig
from plancc.model.states import CCW, CW, LEFT, RIGHT, State

CERTAIN = 0.995          # share of one outcome that makes a cell certain
FORMAT = 2               # of the table files; bump when the table's meaning changes
#                          (2: trials end with the release, classified after it)


@dataclass
class Cell:
    phi: float
    counts: dict

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def action(self) -> frozenset | None:
        """The outcome set this cell allows the state: one state when certain,
        every state seen when uncertain, None when a failure was seen."""
        top, n = max(self.counts.items(), key=lambda kv: (kv[1], kv[0]))
        if top not in FAILURES and n >= CERTAIN * self.total:
            return frozenset([key_state(top)])
        if any(k in FAILURES for k in self.counts):
            return None
        return frozenset(key_state(k) for k in self.counts)

    def certain(self) -> bool:
        a = self.action()
        return a is not None and len(a) == 1 and max(self.counts.values()) >= CERTAIN * self.total


@dataclass
class CalibrationTable:
    """Sampled cells per (state, direction), on a grid phi_j = phi_lo + j * step."""

    phi_lo: float
    step: float
    count: int                      # grid points j = 0 .. count-1
    uncertainty: Uncertainty
    cells: dict = field(default_factory=dict)   # (State, direction) -> {j: Cell}
    simulations: int = 0
    slow: dict = field(default_factory=dict)    # the same at uncertainty.slow_omega (no interpolation)

    def phi(self, j: int) -> float:
        return self.phi_lo + j * self.step

    def cell_at(self, state: State, direction: str, j: int) -> Cell | None:
        """The sampled cell that grid point j takes its result from (itself, or
        the nearer of two sampled neighbours with the same action)."""
        got = self.cells.get((state, direction), {})
        if j in got:
            return got[j]
        below = [i for i in got if i < j]
        above = [i for i in got if i > j]
        if not below or not above:
            return None
        a, b = got[max(below)], got[min(above)]
        return a if j - max(below) <= min(above) - j else b

    def action(self, state: State, direction: str, j: int) -> frozenset | None:
        c = self.cell_at(state, direction, j)
        return None if c is None else c.action()

    def cells_along(self, state: State, direction: str) -> list:
        """cell_at for every grid point j = 0 .. count-1, in one sweep."""
        got = self.cells.get((state, direction), {})
        js = sorted(got)
        out = [None] * self.count
        for a, b in zip(js, js[1:]):
            for j in range(a, b):
                out[j] = got[a] if j - a <= b - j else got[b]
        if js:
            out[js[-1]] = got[js[-1]]
        return out

    def slow_cells_along(self, state: State, direction: str) -> list:
        """What each grid point does at the slower speed: its slow cell where
        one was sampled, else `cells_along` (docs/calibration.md)."""
        out = self.cells_along(state, direction)
        for j, c in self.slow.get((state, direction), {}).items():
            out[j] = c
        return out

    def slow_summary(self) -> dict:
        """The slower speed's effect: grid points sampled at it (`points`), of
        which the calibration speed left `uncertain` and `unusable` ones, and
        how many of each the slower speed made certain."""
        out = {"points": 0, "uncertain": 0, "unusable": 0, "uncertain_to_certain": 0,
               "unusable_to_certain": 0}
        for (s, d), got in self.slow.items():
            base = self.cells_along(s, d)
            for j, c in got.items():
                kind = "unusable" if base[j].action() is None else "uncertain"
                out["points"] += 1
                out[kind] += 1
                out[f"{kind}_to_certain"] += c.certain()
        return out

    def index(self, phi: float) -> int:
        """The grid point nearest phi (within the grid)."""
        return min(max(int(round((phi - self.phi_lo) / self.step)), 0), self.count - 1)

    def outcome_frequencies(self, state: State, direction: str, phi: float, slow: bool = False) -> dict:
        """Outcome -> share of trials at the grid point nearest phi (`slow`:
        what the table says of the slower speed there)."""
        j = self.index(phi)
        c = self.slow.get((state, direction), {}).get(j) if slow else None
        c = c or self.cell_at(state, direction, j)
        if c is None:
            return {}
        return {k: v / c.total for k, v in sorted(c.counts.items())}

    def summary(self) -> dict:
        """Grid points over all states and directions: `points`, of which
        `unsampled` (no result), `certain`, `uncertain` (several outcomes, no
        failure) and `unusable` (a failure seen); `failures`: failure kind ->
        how many unusable points saw it."""
        out = {"points": 0, "unsampled": 0, "certain": 0, "uncertain": 0, "unusable": 0, "failures": {}}
        for (s, d) in self.cells:
            for c in self.cells_along(s, d):
                out["points"] += 1
                if c is None:
                    out["unsampled"] += 1
                elif c.action() is None:
                    out["unusable"] += 1
                    for k in c.counts:
                        if k in FAILURES:
                            out["failures"][k] = out["failures"].get(k, 0) + 1
                else:
                    out["certain" if c.certain() else "uncertain"] += 1
        return out

    def certain_share(self) -> float:
        """Share of grid points (all states) whose result is certain."""
        sm = self.summary()
        return sm["certain"] / sm["points"] if sm["points"] else 0.0

    # --- serialisation
    def as_json(self) -> dict:
        return {
            "format": FORMAT, "phi_lo": self.phi_lo, "step": self.step, "count": self.count,
            "uncertainty": self.uncertainty.as_json(), "simulations": self.simulations,
            "cells": [{"edge": s.edge, "palm": s.palm, "direction": d,
                       "samples": {str(j): c.counts for j, c in sorted(cs.items())},
                       **({"slow": {str(j): c.counts for j, c in sorted(self.slow[(s, d)].items())}}
                          if self.slow.get((s, d)) else {})}
                      for (s, d), cs in sorted(self.cells.items())],
        }

    @staticmethod
    def from_json(doc: dict) -> "CalibrationTable":
        if doc.get("format") != FORMAT:
            raise ValueError(f"calibration format {doc.get('format')!r}, expected {FORMAT}")
        u = dict(doc["uncertainty"])
        u["mu"], u["restitution"] = tuple(u["mu"]), tuple(u["restitution"])
        u["start_pos"] = tuple(u["start_pos"])
        t = CalibrationTable(float(doc["phi_lo"]), float(doc["step"]), int(doc["count"]),
                             Uncertainty(**u), simulations=int(doc.get("simulations", 0)))
        for row in doc["cells"]:
            s = State(int(row["edge"]), row["palm"])
            if s.palm not in (LEFT, RIGHT) or row["direction"] not in (CW, CCW):
                raise ValueError(f"bad cell row {row!r}")
            def cells(samples):
                return {int(j): Cell(t.phi(int(j)), {str(k): int(v) for k, v in counts.items()})
                        for j, counts in samples.items()}

            t.cells[(s, row["direction"])] = cells(row["samples"])
            if row.get("slow"):
                t.slow[(s, row["direction"])] = cells(row["slow"])
        return t


def grid(rig: Rig, unc: Uncertainty) -> tuple[float, float, int]:
    """(phi_lo, step, count): fine-step grid over the rig's tilt openings,
    ending a fine step short of pi (a tilt at pi does not move)."""
    lo, hi = rig.tilt_phi_range()
    step = math.radians(unc.fine_deg)
    count = int(math.floor((hi - step - lo) / step + 1e-9)) + 1
    return lo, step, max(count, 1)


def load_table(path) -> "CalibrationTable":
    """A calibration table from a cache file; ValueError naming the problem."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as exc:
        raise ValueError(f"cannot read: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"not JSON: {exc.msg} at line {exc.lineno}") from None
    try:
        return CalibrationTable.from_json(doc)
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"not a calibration table ({exc!r})") from None
