"""plan.bin v1 and v2 (docs/plan-format.md): round trips, sizes, the worked
examples of the doc, CRC and truncation, and one test per validation error
(v2's own fields in test_planfile_v2.py).

Bad files are built with an independent packer (`pack` below, written from
the doc's layout tables) and a recomputed CRC, so that the check under test
fires and not the CRC check.
"""

import json
import math
import re
import struct
import zlib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from plancc.errors import EXIT_BAD_INPUT, InputError, PlanError
from plancc.formats.partfile import load_part
from plancc.formats.planfile import (MAX_SIZE, Plan, Step, beta_max_units, canonical_description, decode_plan,
                             encode_plan, fingerprint, plan_id, quantise, quantise_plan, read_plan)
from plancc.formats.planmeta import Certificate, PlanUncertainty
from plancc.model.rig import THESIS_RIG
from plancc.model.states import State

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "plan-format.md"
PI = math.pi


# ------------------------------------------------------------------ helpers

def bmax(phi):
    return (PI - phi) / 2.0


def example_plan(n_extra_moves=0, **kw):
    """The doc's worked example, version 1 (optionally padded with MOVE steps)."""
    steps = [Step("TILT_CW", 0.9599, -bmax(0.9599), 0.5, 0.5),
             Step("SQUEEZE_HOLD_RIGHT", 1.4, -bmax(1.4), 0.5, 0.2),
             Step("TILT_CCW", 1.4, bmax(1.4), 0.5, 0.5)]
    steps += [Step("MOVE", 1.2 + 0.001 * (i % 2), 0.1, 0.4, 0.0) for i in range(n_extra_moves)]
    args = dict(steps=steps, load_phi=0.9599, load_beta=0.0, accel=2.0, start=State(3, "left"),
                goal=State(4, "left"), edge_count=5, mu_max=0.2, restitution=0.1,
                fingerprint=0xF2D81769, margin_min_deg=26.47, version=1)
    args.update(kw)
    return Plan(**args)


HEADER = struct.Struct("<4sBBBBBBHHHhHIHH")
STEP = struct.Struct("<BBHhH")


def pack(steps=((1, 25, 9599, -10908, 500),), crc=None, **h):
    """Bytes of a plan from raw integer fields (doc layout), CRC recomputed
    unless given. Defaults: a valid one-step plan (a TILT_CW)."""
    f = dict(magic=b"PALM", version=1, flags=0, count=None, start=6, goal=8, edges=5, mu=2000,
             e=1000, lphi=9599, lbeta=0, accel=2000, fp=0xF2D81769, margin=2647, reserved=0)
    f.update(h)
    count = len(steps) if f["count"] is None else f["count"]
    body = HEADER.pack(f["magic"], f["version"], f["flags"], count, f["start"], f["goal"], f["edges"],
                       f["mu"], f["e"], f["lphi"], f["lbeta"], f["accel"], f["fp"], f["margin"],
                       f["reserved"])
    body += b"".join(STEP.pack(*s) for s in steps)
    return body + struct.pack("<I", zlib.crc32(body) if crc is None else crc)


def with_crc(data: bytes) -> bytes:
    """`data` with its last four bytes replaced by the CRC of the rest."""
    return data[:-4] + struct.pack("<I", zlib.crc32(data[:-4]))


def doc_example_bytes() -> bytes:
    """The hex dump of the worked example in docs/plan-format.md."""
    text = DOC.read_text(encoding="utf-8")
    section = text.split("## Worked example", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```text\n(.*?)```", section, re.S).group(1)
    out = bytearray()
    for line in block.strip().splitlines():
        offset, *hexes = line.split()
        assert int(offset, 16) == len(out), f"dump offset {offset} out of step"
        out += bytes(int(h, 16) for h in hexes)
    return bytes(out)


def doc_example_fields():
    """(offset, bytes, field) rows of the worked example's field table."""
    section = DOC.read_text(encoding="utf-8").split("## Worked example", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| (\d+) \| `([0-9A-F ]+)` \| ([^|]+) \|", section, re.M)
    return [(int(o), bytes.fromhex(b), f.strip()) for o, b, f in rows]


# --------------------------------------------------- random valid plans

unit = st.floats(0.0, 1.0, allow_nan=False)


@st.composite
def valid_plans(draw):
    version = draw(st.sampled_from([1, 2]))
    max_steps = 52 if version == 1 else 48
    n_edges = draw(st.integers(3, 127))
    phi = 0.001 + draw(unit) * (PI - 0.001)
    beta = (2 * draw(unit) - 1) * bmax(phi)
    load = (phi, beta)
    steps = []
    for _ in range(draw(st.integers(1, max_steps))):
        kind = draw(st.sampled_from(["TILT_CW", "TILT_CCW", "SQUEEZE_HOLD_LEFT", "SQUEEZE_HOLD_RIGHT", "MOVE"]))
        if kind == "TILT_CW":
            beta = -bmax(phi)
        elif kind == "TILT_CCW":
            beta = bmax(phi)
        elif kind == "SQUEEZE_HOLD_LEFT":
            psi_l = (PI + phi) / 2 + beta
            hi = min(PI, psi_l)
            new = 0.001 + draw(unit) * max(0.0, hi - 0.001)
            beta, phi = beta - (new - phi) / 2, new
        elif kind == "SQUEEZE_HOLD_RIGHT":
            psi_r = (PI - phi) / 2 + beta
            hi = min(PI, PI - psi_r)
            new = 0.001 + draw(unit) * max(0.0, hi - 0.001)
            beta, phi = beta + (new - phi) / 2, new
        else:
            phi = 0.001 + draw(unit) * (PI - 0.001)
            beta = (2 * draw(unit) - 1) * bmax(phi)
        steps.append(Step(kind, phi, beta, draw(st.floats(0.001, 65.5)), draw(st.floats(0.0, 5.1))))
    start = draw(st.none() | st.builds(State, st.integers(0, n_edges - 1), st.sampled_from(["left", "right"])))
    model = draw(st.sampled_from([None, "thesis"] + (["robust", "calibrated"] if version == 2 else [])))
    unc = cert = None
    if version == 2 and model is not None:
        def rng(hi):
            a, b = draw(st.floats(0.0, hi)), draw(st.floats(0.0, hi))
            return (min(a, b), max(a, b))
        unc = PlanUncertainty(rng(6.5), rng(1.0), (draw(st.floats(0.0, 45.0)), draw(st.floats(0.0, 45.0))))
    if version == 2 and draw(st.booleans()):
        n = draw(st.integers(1, 2**32 - 1))
        cert = Certificate(n, draw(st.integers(0, n)), draw(unit), draw(st.sampled_from(["native", "pymunk", 9])),
                           draw(st.integers(0, 2**32 - 1)))
    return Plan(steps=steps, load_phi=load[0], load_beta=load[1], accel=draw(st.floats(0.001, 65.5)),
                start=start,
                goal=State(draw(st.integers(0, n_edges - 1)), draw(st.sampled_from(["left", "right"]))),
                edge_count=n_edges, mu_max=draw(st.floats(0.0, 6.5)), restitution=draw(unit),
                fingerprint=draw(st.integers(0, 2**32 - 1)), margin_min_deg=draw(st.floats(0.0, 655.0)),
                sliding_transfer=draw(st.booleans()), model=model, uncertainty=unc, certificate=cert,
                version=version)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(valid_plans())
def test_round_trip_is_a_fixed_point_after_one_round(plan):
    data = encode_plan(plan)
    assert len(data) == (32 if plan.version == 1 else 60) + 8 * len(plan.steps) and data[4] == plan.version
    back = decode_plan(data, "x")
    assert back == quantise_plan(plan)
    assert encode_plan(back) == data
    assert decode_plan(encode_plan(back), "x") == back
    assert plan_id(data) == zlib.crc32(data[:-4])
    # quantisation error is at most half a unit of each field
    assert abs(back.load_phi - plan.load_phi) <= 0.5e-4 + 1e-12
    assert abs(back.load_beta - plan.load_beta) <= 0.5e-4 + 1e-12
    assert abs(back.accel - plan.accel) <= 0.5e-3 + 1e-12
    for s, b in zip(plan.steps, back.steps):
        assert b.kind == s.kind
        assert abs(b.phi - s.phi) <= 0.5e-4 + 1e-12 and abs(b.beta - s.beta) <= 0.5e-4 + 1e-12
        assert abs(b.omega - s.omega) <= 0.5e-3 + 1e-12 and abs(b.dwell - s.dwell) <= 0.01 + 1e-12
    assert (back.start, back.goal, back.edge_count, back.fingerprint) == \
        (plan.start, plan.goal, plan.edge_count, plan.fingerprint)
    assert (back.thesis_model, back.sliding_transfer) == (plan.thesis_model, plan.sliding_transfer)
    assert (back.model, back.version) == (plan.model, plan.version)
    assert (back.uncertainty is None) == (plan.uncertainty is None)
    assert (back.certificate is None) == (plan.certificate is None)
    if plan.certificate is not None:
        c, b = plan.certificate, back.certificate
        assert (b.trials, b.successes, b.engine, b.seed) == (c.trials, c.successes, c.engine, c.seed)
        assert abs(b.wilson_lower - c.wilson_lower) <= 0.5e-4 + 1e-12


# ------------------------------------------------------------ the doc's example

def test_doc_worked_example_decodes_to_what_the_doc_says():
    data = doc_example_bytes()
    assert len(data) == 56
    plan = decode_plan(data, "doc")
    assert plan.start == State(3, "left") and plan.goal == State(4, "left") and plan.edge_count == 5
    assert (plan.load_phi, plan.load_beta, plan.accel) == (0.9599, 0.0, 2.0)
    assert (plan.mu_max, plan.restitution, plan.margin_min_deg) == (0.2, 0.1, 26.47)
    assert plan.fingerprint == 0xF2D81769 and plan_id(data) == 0xFFDE1422
    assert not (plan.unknown_start or plan.thesis_model or plan.sliding_transfer)
    assert plan.steps == (Step("TILT_CW", 0.9599, -1.0908, 0.5, 0.5),
                          Step("SQUEEZE_HOLD_RIGHT", 1.4, -0.8708, 0.5, 0.2),
                          Step("TILT_CCW", 1.4, 0.8708, 0.5, 0.5))
    # it is what the encoder writes for the plan the doc describes, and re-encodes to itself
    assert encode_plan(example_plan()) == data
    assert encode_plan(plan) == data


def test_doc_field_table_matches_the_dump():
    data = doc_example_bytes()
    rows = doc_example_fields()
    assert len(rows) >= 21
    for offset, raw, field in rows:
        assert data[offset:offset + len(raw)] == raw, field


def test_doc_example_fingerprint_is_the_house_on_the_thesis_rig():
    part = load_part(ROOT / "parts" / "house.json")
    assert fingerprint(part.geometry, THESIS_RIG.in_units(part.units)) == 0xF2D81769


# --------------------------------------------------------------------- sizes

@pytest.mark.parametrize("n", [1, 2, 3, 10, 51, 52])
def test_size_is_32_plus_8n_in_v1(n):
    plan = replace(example_plan(), steps=example_plan(n_extra_moves=49).steps[:n])
    assert len(encode_plan(plan)) == 32 + 8 * n


@pytest.mark.parametrize("n", [1, 2, 3, 10, 47, 48])
def test_size_is_60_plus_8n_in_v2(n):
    plan = replace(example_plan(), steps=example_plan(n_extra_moves=49).steps[:n], version=2)
    assert len(encode_plan(plan)) == 60 + 8 * n


def test_48_steps_make_444_bytes_in_v2_and_49_cannot_be_encoded():
    full = replace(example_plan(n_extra_moves=45), version=2)
    assert len(full.steps) == 48 and len(encode_plan(full)) == 444 <= MAX_SIZE
    with pytest.raises(ValueError, match="1 … 48 steps"):
        encode_plan(replace(example_plan(n_extra_moves=46), version=2))


def test_52_steps_make_448_bytes_and_53_cannot_be_encoded():
    full = example_plan(n_extra_moves=49)
    assert len(full.steps) == 52
    data = encode_plan(full)
    assert len(data) == 448 == MAX_SIZE
    assert len(decode_plan(data, "x").steps) == 52
    with pytest.raises(ValueError, match="52"):
        encode_plan(example_plan(n_extra_moves=50))


def test_no_steps_cannot_be_encoded():
    with pytest.raises(ValueError):
        encode_plan(example_plan(steps=[]))


@pytest.mark.parametrize("bad", [
    dict(steps=[Step("TILT_CW", 0.9, -bmax(0.95), 0.5, 0.0)]),  # tilt changes phi
    dict(steps=[Step("JUMP", 0.9599, 0.0, 0.5, 0.0)]),  # unknown kind
    dict(steps=[Step("MOVE", 0.9599, 0.0, 0.0004, 0.0)]),  # omega rounds to 0
    dict(steps=[Step("MOVE", 0.9599, 0.0, 0.5, 5.2)]),  # dwell too long
    dict(steps=[Step("MOVE", 0.9599, 0.0, 0.5, -0.1)]),  # negative dwell
    dict(steps=[Step("MOVE", 0.9599, 0.0, float("nan"), 0.0)]),
    dict(steps=[Step("MOVE", PI + 0.001, 0.0, 0.5, 0.0)]),  # phi over pi
    dict(steps=[Step("MOVE", 1.0, bmax(1.0) + 0.001, 0.5, 0.0)]),  # mouth closed
    dict(accel=0.0), dict(accel=-1.0), dict(edge_count=2), dict(edge_count=128),
    dict(goal=State(5, "left")), dict(goal=State(0, "up")), dict(start=State(-1, "left")),
    dict(fingerprint=2**32), dict(margin_min_deg=-1.0), dict(mu_max=7.0), dict(load_phi=0.0),
])
def test_unencodable_plans_raise_value_error(bad):
    with pytest.raises(ValueError):
        encode_plan(example_plan(**bad))


# -------------------------------------------------------- damage is detected

V2 = dict(version=2, model="calibrated", uncertainty=PlanUncertainty((0.1, 0.2), (0.0, 0.3), (5.0, 5.0)))


@pytest.mark.parametrize("n_moves,v2", [(0, False), (49, False), (0, True), (45, True)])
def test_every_single_bit_flip_is_rejected(n_moves, v2):
    kw = dict(V2, certificate=Certificate(100, 99, 0.9455, "native", 3)) if v2 else {}
    data = encode_plan(example_plan(n_extra_moves=n_moves, **kw))
    for i in range(len(data)):
        for bit in range(8):
            bad = bytearray(data)
            bad[i] ^= 1 << bit
            with pytest.raises(PlanError):
                decode_plan(bytes(bad), "x")


def test_truncation_at_every_length_is_rejected():
    for data in (encode_plan(example_plan()), encode_plan(example_plan(n_extra_moves=49)),
                 encode_plan(example_plan(**V2)), encode_plan(example_plan(n_extra_moves=45, **V2))):
        for n in range(len(data)):
            with pytest.raises(PlanError):
                decode_plan(data[:n], "x")
        with pytest.raises(PlanError):
            decode_plan(data + b"\x00", "x")


def test_the_packer_of_these_tests_makes_a_valid_file():
    plan = decode_plan(pack(), "x")
    assert plan.steps == (Step("TILT_CW", 0.9599, -1.0908, 0.5, 0.5),)


# ---------------------------------------------- each validation error, one by one

def _tilt(phi, beta, kind=1):
    return (kind, 0, phi, beta, 500)


B9599 = beta_max_units(9599)  # 10908

ERRORS = {
    "too short": (pack()[:35], "(file)", "too short"),
    "too long": (pack()[:-4] + bytes(449 - len(pack())) + pack()[-4:], "(file)", "too long"),
    "bad magic": (pack(magic=b"PALN"), "header", "bad magic"),
    "unknown version": (pack(version=3), "header", "unknown version 3"),
    "step count 0": (pack(count=0), "header", "step count is 0"),
    "step count over 52": (pack(count=53), "header", "step count 53 is over 52"),
    "step count vs length": (pack(count=2), "header", "does not match the file length"),
    "bad crc": (pack(crc=0x12345678), "crc", "CRC mismatch"),
    "reserved flag bits": (pack(flags=0x08), "header", "reserved bits"),
    "reserved bytes": (pack(reserved=0x0100), "header", "reserved bytes"),
    "edge count too small": (pack(edges=2), "header", "edge count 2 is outside"),
    "edge count too large": (pack(edges=128, start=0, goal=0), "header", "edge count 128 is outside"),
    "unknown start not FF": (pack(flags=0x01, start=6), "header", "flag bit 0"),
    "start not a state": (pack(start=10), "header", "start state byte 0x0A"),
    "goal not a state": (pack(goal=10), "header", "goal state byte 0x0A"),
    "accel 0": (pack(accel=0), "header", "accel is 0"),
    "loading pose outside": (pack(lphi=0), "header", "loading pose: phi 0 is outside"),
    "unknown kind": (pack(steps=[_tilt(9599, -B9599, kind=6)]), "step 1", "unknown step kind 6"),
    "omega 0": (pack(steps=[(5, 0, 9599, 0, 0)]), "step 1", "omega is 0"),
    "point outside": (pack(steps=[(5, 0, 9599, B9599 + 2, 500)]), "step 1", "end point: beta"),
    "step does not fit its kind": (pack(steps=[_tilt(9600, -beta_max_units(9600))]), "step 1",
                                   "a tilt keeps phi"),
}


@pytest.mark.parametrize("name", list(ERRORS))
def test_each_error_has_its_own_check(name):
    data, place, problem = ERRORS[name]
    with pytest.raises(PlanError) as err:
        decode_plan(data, "p.bin")
    e = err.value
    assert isinstance(e, InputError) and e.exit_code == EXIT_BAD_INPUT
    assert e.source == "p.bin" and e.place == place, str(e)
    assert problem in e.problem, str(e)
    assert "\n" not in str(e) and str(e).startswith(f"p.bin: {place}: ")


def test_every_error_has_its_own_message():
    messages = set()
    for data, _place, _problem in ERRORS.values():
        with pytest.raises(PlanError) as err:
            decode_plan(data, "p.bin")
        messages.add(str(err.value))
    assert len(messages) == len(ERRORS)


@pytest.mark.parametrize("bit", [0x08, 0x10, 0x20, 0x40, 0x80])
def test_each_reserved_flag_bit_is_rejected(bit):
    with pytest.raises(PlanError, match="reserved bits"):
        decode_plan(pack(flags=bit), "x")


@pytest.mark.parametrize("reserved", [0x0001, 0x0100, 0xFFFF])
def test_each_reserved_byte_is_rejected(reserved):
    with pytest.raises(PlanError, match="reserved bytes"):
        decode_plan(pack(reserved=reserved), "x")


def test_flags_that_are_allowed():
    for flags in (0x02, 0x04, 0x06):
        plan = decode_plan(pack(flags=flags), "x")
        assert (plan.thesis_model, plan.sliding_transfer) == (bool(flags & 2), bool(flags & 4))
    plan = decode_plan(pack(flags=0x01, start=0xFF), "x")
    assert plan.start is None and plan.unknown_start


def test_state_bytes():
    # the largest state byte of an N-edge part is 2N - 1; FF only as an unknown start
    assert decode_plan(pack(edges=5, start=9, goal=9), "x").goal == State(4, "right")
    assert decode_plan(pack(edges=127, start=253, goal=0), "x").start == State(126, "right")
    for h in (dict(start=0xFF), dict(goal=0xFF), dict(flags=1, start=0xFF, goal=0xFF), dict(edges=3, goal=6)):
        with pytest.raises(PlanError, match="state byte"):
            decode_plan(pack(**h), "x")


def test_edge_count_limits():
    decode_plan(pack(edges=3, start=0, goal=0), "x")
    decode_plan(pack(edges=127), "x")


@pytest.mark.parametrize("kind", [0, 6, 7, 255])
def test_unknown_kinds(kind):
    with pytest.raises(PlanError, match=f"unknown step kind {kind}"):
        decode_plan(pack(steps=[(kind, 0, 9599, 0, 500)]), "x")


def test_the_second_step_is_named_in_the_message():
    steps = [_tilt(9599, -B9599), (5, 0, 12000, 0, 0)]
    with pytest.raises(PlanError) as err:
        decode_plan(pack(steps=steps), "x")
    assert err.value.place == "step 2"


@pytest.mark.parametrize("phi,beta,ok", [
    (1, 0, True), (0, 0, False), (31416, 0, True), (31416, 1, True), (31416, -1, True),
    (31416, 2, False), (31417, 0, False), (65535, 0, False),
    (9599, B9599 + 1, True), (9599, -B9599 - 1, True), (9599, B9599 + 2, False), (9599, -B9599 - 2, False),
    (1, 15707 + 1, True), (1, 15707 + 2, False),
])
def test_point_range(phi, beta, ok):
    for data in (pack(lphi=phi, lbeta=beta, steps=[(5, 0, 9599, 0, 500)]),  # the loading pose
                 pack(steps=[(5, 0, phi, beta, 500)])):  # a step's end point
        if ok:
            decode_plan(data, "x")
        else:
            with pytest.raises(PlanError, match="outside"):
                decode_plan(data, "x")


def test_beta_max_units_is_the_rounded_beta_max():
    q = np.arange(1, 31417)
    assert np.array_equal([beta_max_units(int(x)) for x in q], np.round((PI - q * 1e-4) / 2 * 1e4).astype(int))
    assert beta_max_units(31416) == 0 and beta_max_units(9599) == 10908 and beta_max_units(14000) == 8708


@pytest.mark.parametrize("kind,sign", [(1, -1), (2, 1)])
@pytest.mark.parametrize("off,ok", [(0, True), (1, True), (-1, True), (2, False), (-2, False)])
def test_tilts_end_with_a_palm_horizontal(kind, sign, off, ok):
    data = pack(steps=[_tilt(9599, sign * B9599 + off, kind)])
    if ok:
        decode_plan(data, "x")
    else:
        # past horizontal by 2 leaves the cone's range (checked first); short of it does not fit the kind
        with pytest.raises(PlanError, match="outside" if off * sign > 0 else "palm horizontal"):
            decode_plan(data, "x")


@pytest.mark.parametrize("kind", [1, 2])
def test_tilts_keep_phi(kind):
    sign = -1 if kind == 1 else 1
    with pytest.raises(PlanError, match="a tilt keeps phi"):
        decode_plan(pack(steps=[_tilt(9598, sign * beta_max_units(9598), kind)]), "x")


def test_a_tilt_in_the_wrong_direction_does_not_fit():
    with pytest.raises(PlanError, match="left palm horizontal"):
        decode_plan(pack(steps=[_tilt(9599, -B9599, kind=2)]), "x")


@pytest.mark.parametrize("kind,sign", [(3, -1), (4, 1)])
@pytest.mark.parametrize("err,ok", [(0, True), (4, True), (-4, True), (5, False), (-5, False)])
def test_squeezes_keep_the_held_palm(kind, sign, err, ok):
    # from (12000, 0): phi moves by +-2000, 2*dbeta = sign*dphi + err
    dphi = 2000
    for direction in (1, -1):
        d = direction * dphi
        two_dbeta = sign * d + err  # 2*dbeta - sign*dphi = err
        if two_dbeta % 2:
            continue
        data = pack(lphi=12000, lbeta=0, steps=[(kind, 0, 12000 + d, two_dbeta // 2, 500)])
        if ok:
            decode_plan(data, "x")
        else:
            with pytest.raises(PlanError, match="must keep its angle"):
                decode_plan(data, "x")


def test_squeeze_odd_tolerance_exactly():
    # holding the left palm: |2 dbeta + dphi| <= 4
    for dphi in range(-9, 10):
        for dbeta in range(-12, 13):
            data = pack(lphi=12000, lbeta=0, steps=[(3, 0, 12000 + dphi, dbeta, 500)])
            if abs(2 * dbeta + dphi) <= 4:
                decode_plan(data, "x")
            else:
                with pytest.raises(PlanError):
                    decode_plan(data, "x")
            data = pack(lphi=12000, lbeta=0, steps=[(4, 0, 12000 + dphi, dbeta, 500)])
            if abs(2 * dbeta - dphi) <= 4:
                decode_plan(data, "x")
            else:
                with pytest.raises(PlanError):
                    decode_plan(data, "x")


def test_move_may_go_anywhere_in_range():
    decode_plan(pack(steps=[(5, 0, 30000, -700, 500), (5, 255, 100, 15000, 65535)]), "x")


def test_a_later_step_is_checked_against_the_previous_one_not_the_loading_pose():
    ok = [_tilt(9599, -B9599), (4, 0, 14000, -B9599 + 2200, 500), (2, 0, 14000, 8708, 500)]
    decode_plan(pack(steps=ok), "x")
    bad = [_tilt(9599, -B9599), (4, 0, 14000, -B9599 + 2200, 500), (1, 0, 14000, -8708, 500)]
    decode_plan(pack(steps=bad), "x")  # TILT_CW back is fine too
    bad = [_tilt(9599, -B9599), (4, 0, 14000, -B9599 + 2200, 500), (2, 0, 9599, B9599, 500)]
    with pytest.raises(PlanError, match="step 3"):
        decode_plan(pack(steps=bad), "x")


# ----------------------------------------------------- quantisation, reading

def test_quantise_rounds_halves_away_from_zero():
    assert [quantise(x, 1) for x in (0.5, 1.5, 2.5, -0.5, -2.5, 0.49999999999999994, -0.49999999999999994)] == \
        [1, 2, 3, -1, -3, 0, 0]
    assert quantise(0.9599, 10_000) == 9599 and quantise(-1.0908, 10_000) == -10908
    assert quantise(0.01, 50) == 1 and quantise(0.0099, 50) == 0
    with pytest.raises(ValueError):
        quantise(float("inf"), 1)


def test_read_plan(tmp_path):
    f = tmp_path / "p.bin"
    f.write_bytes(encode_plan(example_plan()))
    assert read_plan(f) == quantise_plan(example_plan())
    with pytest.raises(PlanError, match="no such file"):
        read_plan(tmp_path / "missing.bin")
    with pytest.raises(PlanError, match="directory"):
        read_plan(tmp_path)
    big = tmp_path / "big.bin"
    big.write_bytes(bytes(10_000))
    with pytest.raises(PlanError, match="too long: 10000 bytes"):
        read_plan(big)


# ---------------------------------------------------------------- fingerprint

def test_fingerprint_canonical_form():
    part = load_part(ROOT / "parts" / "house.json")
    text = canonical_description(part.geometry, THESIS_RIG)
    doc = json.loads(text)
    assert list(doc) == sorted(doc) and list(doc["rig"]) == sorted(doc["rig"])
    assert " " not in text and text.isascii()
    assert '"hull":[[-2.000000000,0.000000000],[2.000000000,0.000000000]' in text
    assert '"cg":[0.000000000,2.533333333]' in text
    assert fingerprint(part.geometry, THESIS_RIG) == zlib.crc32(text.encode())


def test_fingerprint_sees_every_field_and_ignores_noise_below_1e9():
    part = load_part(ROOT / "parts" / "house.json")
    g = part.geometry
    base = fingerprint(g, THESIS_RIG)
    assert fingerprint(g, THESIS_RIG) == base
    for change in (dict(phi_min=0.51), dict(sliding_transfer=True), dict(units="mm"), dict(palm_length=31.0),
                   dict(hinge_gap=0.2), dict(omega_max=0.6), dict(gravity=981.0),
                   dict(left_range=(0.6, PI)), dict(right_range=(0.0, 2.0))):
        assert fingerprint(g, replace(THESIS_RIG, **change)) != base, change
    assert fingerprint(replace(g, rho=g.rho + 1e-6), THESIS_RIG) != base
    assert fingerprint(replace(g, cg=g.cg + [0, 1e-6]), THESIS_RIG) != base
    assert fingerprint(replace(g, hull=g.hull + 1e-12), THESIS_RIG) == base
    moved = g.hull.copy()
    moved[2, 1] += 1e-6
    assert fingerprint(replace(g, hull=moved), THESIS_RIG) != base
