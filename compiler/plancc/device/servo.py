"""Palm angle to servo pulse, as the firmware computes it: a straight line
through two calibration points per servo (the thesis' two-point method,
docs/console.md "cal"). `NOMINAL_CAL` is the firmware's default table
(firmware/settings.c; tests/e2e checks that the two agree)."""

from __future__ import annotations

import math

# palm -> ((angle deg, pulse us), (angle deg, pulse us))
NOMINAL_CAL = {"left": ((90.0, 1450.0), (180.0, 2250.0)), "right": ((0.0, 1025.0), (90.0, 1825.0))}


def pulse_us(psi_rad: float, palm: str, cal=None) -> float:
    """The pulse (us) that puts `palm` at psi (rad) under calibration `cal`."""
    (a0, p0), (a1, p1) = (cal or NOMINAL_CAL)[palm]
    deg = math.degrees(psi_rad)
    return p0 + (deg - a0) * (p1 - p0) / (a1 - a0)


def parse_points(text: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """'DEG:US,DEG:US' -> ((deg, us), (deg, us)); ValueError naming the problem."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 2:
        raise ValueError(f"expected two points DEG:US,DEG:US, got {text!r}")
    pts = []
    for p in parts:
        a, sep, b = p.partition(":")
        try:
            pt = (float(a), float(b)) if sep else None
        except ValueError:
            pt = None
        if pt is None or not all(math.isfinite(x) for x in pt):
            raise ValueError(f"expected DEG:US, got {p!r}")
        pts.append(pt)
    if pts[0][0] == pts[1][0]:
        raise ValueError(f"the two points need different angles: {text!r}")
    return pts[0], pts[1]
