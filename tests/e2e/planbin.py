"""A small, independent plan.bin v1 encoder (and a reader of v1 and v2 steps) and a model of the documented
motion profile, written from docs/plan-format.md for the firmware's tests
(the project's own encoder is compiler/plancc/planfile.py; the tests use it
too when it exists). Angles in 1e-4 rad, speeds in 1e-3 rad/s, as in the
file; the model works in radians and seconds."""

from __future__ import annotations

import math
import struct
import zlib

TILT_CW, TILT_CCW, SQUEEZE_HOLD_LEFT, SQUEEZE_HOLD_RIGHT, MOVE = 1, 2, 3, 4, 5


def encode(load_phi, load_beta, accel, steps, *, flags=0, start=0, goal=4, edges=5,
           mu_max=2000, restitution=5000, fingerprint=0x12345678, margin_min=150) -> bytes:
    """steps: (kind, dwell, phi, beta, omega) tuples."""
    head = b"PALM" + struct.pack("<BBBBBBHHHhHIHH", 1, flags, len(steps), start, goal, edges,
                                 mu_max, restitution, load_phi, load_beta, accel, fingerprint,
                                 margin_min, 0)
    body = b"".join(struct.pack("<BBHhH", *s) for s in steps)
    data = head + body
    return data + struct.pack("<I", zlib.crc32(data))


def sample_plan(variant: int = 150) -> bytes:
    """The same plan as tests/firmware/test_support.c pb_sample()."""
    return encode(15708, 0, 2000, [
        (MOVE, 10, 10472, 0, 500),
        (TILT_CW, 25, 10472, -10472, 500),
        (TILT_CCW, 25, 10472, 10472, 400),
        (SQUEEZE_HOLD_LEFT, 5, 8000, 11708, 300),
        (SQUEEZE_HOLD_RIGHT, 0, 7000, 11208, 300),
        (MOVE, 3, 7000, 11208, 300),
        (MOVE, 0, 7100, 11150, 1000),
        (MOVE, 0, 15708, 0, 1000),
    ], margin_min=variant)


def decode_steps(plan: bytes):
    load_phi, load_beta, accel = struct.unpack_from("<HhH", plan, 14)
    n = plan[6]
    base = 28 if plan[4] == 1 else 56   # the steps follow the header of the plan's version
    steps = [struct.unpack_from("<BBHhH", plan, base + 8 * i) for i in range(n)]
    return load_phi * 1e-4, load_beta * 1e-4, accel * 1e-3, [
        (k, d * 0.020, p * 1e-4, b * 1e-4, w * 1e-3) for k, d, p, b, w in steps]


def _seg(d, v, a):
    if d <= 0:
        return 0.0, 0.0
    if d >= v * v / a:
        return d / v + v / a, v / a
    t = 2 * math.sqrt(d / a)
    return t, t / 2


def _s(d, v, a, t):
    total, ta = _seg(d, v, a)
    if t >= total:
        return d
    if t < ta:
        return a * t * t / 2
    if t < total - ta:
        return a * ta * ta / 2 + v * (t - ta)
    return d - a * (total - t) ** 2 / 2


def duration(plan: bytes) -> float:
    phi, beta, a, steps = decode_steps(plan)
    t = 0.0
    for _k, dwell, p1, b1, w in steps:
        d = max(abs((p1 - phi) / 2 + (b1 - beta)), abs(-(p1 - phi) / 2 + (b1 - beta)))
        t += _seg(d, w, a)[0] + dwell
        phi, beta = p1, b1
    return t


def point(plan: bytes, t: float):
    phi, beta, a, steps = decode_steps(plan)
    for _k, dwell, p1, b1, w in steps:
        dp, db = p1 - phi, b1 - beta
        d = max(abs(dp / 2 + db), abs(-dp / 2 + db))
        total = _seg(d, w, a)[0]
        if t < total + dwell:
            u = 1.0 if t >= total or d == 0 else _s(d, w, a, t) / d
            return phi + u * dp, beta + u * db
        t -= total + dwell
        phi, beta = p1, b1
    return phi, beta


def trajectory(plan: bytes, rate_hz: int):
    """Rows (t, phi, beta, psi_left, psi_right) at t = k / rate, up to the end
    of the last dwell rounded up to a sample (docs/plan-format.md)."""
    end = math.ceil(duration(plan) * rate_hz - 1e-9)
    rows = []
    for k in range(end + 1):
        t = k / rate_hz
        phi, beta = point(plan, t)
        rows.append((t, phi, beta, (math.pi + phi) / 2 + beta, (math.pi - phi) / 2 + beta))
    return rows


# The thesis' nominal servo table (the firmware's default calibration).
THESIS_CAL = {"left": ((90.0, 1450.0), (180.0, 2250.0)), "right": ((0.0, 1025.0), (90.0, 1825.0))}


def pulse_us(psi_rad: float, cal) -> float:
    (a0, p0), (a1, p1) = cal
    a0, a1 = math.radians(a0), math.radians(a1)
    return p0 + (psi_rad - a0) * (p1 - p0) / (a1 - a0)
