"""plan.bin version 2's own fields (docs/plan-format.md, "Layout, version 2"):
the worked example, one test per validation error of the model, the
uncertainty and the certificate, what a v1 file gives, and `certify`.

Bad files are built with a packer written from the doc's table (`pack2`)
and a recomputed CRC, so that the check under test fires and not the CRC."""

import re
import struct
import zlib
from dataclasses import replace
from pathlib import Path

import pytest

from plancc.errors import EXIT_BAD_INPUT, InputError, PlanError
from plancc.formats.planfile import Plan, Step, certify, decode_plan, encode_plan, plan_id, with_certificate
from plancc.formats.planmeta import Certificate, PlanUncertainty
from plancc.model.states import State

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "plan-format.md"

HEAD = struct.Struct("<4sBBBBBBHHHhHIH" "BB6HIIHBBI")
STEP = struct.Struct("<BBHhH")
UNC = PlanUncertainty((0.1, 0.2), (0.0, 0.3), (5.0, 5.0))
CERT = Certificate(1000, 998, 0.9927, "native", 1)


def section(title: str) -> str:
    return DOC.read_text(encoding="utf-8").split(title, 1)[1].split("\n## ", 1)[0]


def dump(title: str) -> bytes:
    block = re.search(r"```text\n(.*?)```", section(title), re.S).group(1)
    out = bytearray()
    for line in block.strip().splitlines():
        offset, *hexes = line.split()
        assert int(offset, 16) == len(out)
        out += bytes(int(h, 16) for h in hexes)
    return bytes(out)


def example(**kw) -> Plan:
    """The doc's worked example, version 2."""
    args = dict(steps=[Step("TILT_CW", 0.9599, -1.0908, 0.5, 0.5),
                       Step("SQUEEZE_HOLD_RIGHT", 1.4, -0.8708, 0.5, 0.2),
                       Step("TILT_CCW", 1.4, 0.8708, 0.5, 0.5)],
                load_phi=0.9599, load_beta=0.0, accel=2.0, start=State(3, "left"), goal=State(4, "left"),
                edge_count=5, mu_max=0.2, restitution=0.1, fingerprint=0xF2D81769, margin_min_deg=26.47,
                model="calibrated", uncertainty=UNC, certificate=CERT)
    args.update(kw)
    return Plan(**args)


def pack2(steps=((1, 25, 9599, -10908, 500),), **h):
    """A v2 file from raw integer fields (the doc's table), CRC recomputed.
    Defaults: a valid one-step calibrated plan, not certified."""
    f = dict(flags=0, model=3, r1=0, mu=(1000, 2000), e=(0, 3000), servo=(500, 500), trials=0, successes=0,
             wilson=0, engine=0, r2=0, seed=0)
    f.update(h)
    body = HEAD.pack(b"PALM", 2, f["flags"], len(steps), 6, 8, 5, 2000, 1000, 9599, 0, 2000, 0xF2D81769, 2647,
                     f["model"], f["r1"], *f["mu"], *f["e"], *f["servo"], f["trials"], f["successes"],
                     f["wilson"], f["engine"], f["r2"], f["seed"])
    body += b"".join(STEP.pack(*s) for s in steps)
    return body + struct.pack("<I", zlib.crc32(body))


def test_the_packer_makes_a_valid_file():
    p = decode_plan(pack2(), "x")
    assert (p.version, p.model, p.uncertainty, p.certificate) == (2, "calibrated", UNC, None)
    assert len(pack2()) == 68 and HEAD.size == 56


def test_doc_worked_example_v2_decodes_and_encodes_to_itself():
    data = dump("## Worked example, version 2")
    assert len(data) == 84
    plan = decode_plan(data, "doc")
    assert (plan.version, plan.model, plan.uncertainty, plan.certificate) == (2, "calibrated", UNC, CERT)
    assert plan_id(data) == 0x3287B1FD and encode_plan(plan) == data
    assert encode_plan(example()) == data
    # the same steps as the v1 example, 28 bytes later
    v1 = dump("## Worked example\n")
    assert data[56:80] == v1[28:52] and data[:4] + data[5:26] == v1[:4] + v1[5:26]


def test_doc_v2_field_table_matches_the_dump():
    data = dump("## Worked example, version 2")
    rows = re.findall(r"^\| (\d+) \| `([0-9A-F ]+)` \| ([^|]+) \|", section("## Worked example, version 2"), re.M)
    assert len(rows) >= 18
    for offset, raw, field in rows:
        raw = bytes.fromhex(raw)
        assert data[int(offset):int(offset) + len(raw)] == raw, field


ERRORS = {
    "reserved byte 27": (pack2(r1=1), "header", "reserved bytes 27 and 51"),
    "reserved byte 51": (pack2(r2=1), "header", "reserved bytes 27 and 51"),
    "unknown model": (pack2(model=4), "header", "unknown model 4"),
    "thesis flag without the model": (pack2(flags=2), "header", "flag bit 1 (thesis model) is set"),
    "thesis model without the flag": (pack2(model=1), "header", "flag bit 1 (thesis model) is clear"),
    "uncertainty without a model": (pack2(model=0), "header", "not recorded (0) but the uncertainty"),
    "mu range reversed": (pack2(mu=(2001, 2000)), "header", "mu range 2001..2000"),
    "restitution range reversed": (pack2(e=(3001, 3000)), "header", "restitution range 3001..3000"),
    "restitution over 1": (pack2(e=(0, 10001)), "header", "restitution range 0..10001"),
    "left servo error over 45": (pack2(servo=(4501, 0)), "header", "left servo error 4501"),
    "right servo error over 45": (pack2(servo=(0, 4501)), "header", "right servo error 4501"),
    "not certified but a seed": (pack2(seed=5), "certificate", "trials 0 (not certified)"),
    "successes over trials": (pack2(trials=10, successes=11, engine=2), "certificate", "successes 11 over trials 10"),
    "wilson over 1": (pack2(trials=10, successes=10, wilson=10001, engine=2), "certificate", "Wilson lower bound 10001"),
    "engine 0": (pack2(trials=10, successes=10, wilson=7000), "certificate", "engine 0"),
}


@pytest.mark.parametrize("name", list(ERRORS))
def test_each_v2_error_has_its_own_check(name):
    data, place, problem = ERRORS[name]
    with pytest.raises(PlanError) as err:
        decode_plan(data, "p.bin")
    e = err.value
    assert isinstance(e, InputError) and e.exit_code == EXIT_BAD_INPUT
    assert e.place == place and problem in e.problem, str(e)
    assert "\n" not in str(e) and str(e).startswith(f"p.bin: {place}: ")


def test_the_limits_themselves_are_allowed():
    for h in (dict(mu=(2000, 2000)), dict(e=(10000, 10000)), dict(servo=(4500, 4500)), dict(model=2),
              dict(model=1, flags=2), dict(model=0, mu=(0, 0), e=(0, 0), servo=(0, 0)),
              dict(trials=2**32 - 1, successes=2**32 - 1, wilson=10000, engine=255, seed=2**32 - 1),
              dict(trials=1, successes=0, wilson=0, engine=1)):
        decode_plan(pack2(**h), "x")


def test_a_certificate_with_an_engine_this_reader_does_not_know_is_kept_by_number():
    c = decode_plan(pack2(trials=10, successes=9, wilson=5958, engine=9, seed=3), "x").certificate
    assert c == Certificate(10, 9, 0.5958, 9, 3)


def test_a_v1_file_gives_the_model_only_from_its_flag():
    v1 = encode_plan(example(version=1, model=None, uncertainty=None, certificate=None))
    p = decode_plan(v1, "x")
    assert (p.version, p.model, p.uncertainty, p.certificate) == (1, None, None, None)
    t = decode_plan(encode_plan(replace(p, thesis_model=True)), "x")
    assert (t.model, t.thesis_model, t.version) == ("thesis", True, 1)


@pytest.mark.parametrize("bad", [
    dict(version=1),                                  # v1 cannot record the model, the uncertainty or a certificate
    dict(version=1, certificate=None, uncertainty=None),
    dict(uncertainty=None),                           # a model with no uncertainty
    dict(model=None),                                 # an uncertainty with no model
    dict(model="quantum"),
    dict(version=3),
    dict(uncertainty=PlanUncertainty((0.2, 0.1), (0.0, 0.3), (5.0, 5.0))),
    dict(uncertainty=PlanUncertainty((0.1, 0.2), (0.0, 1.2), (5.0, 5.0))),
    dict(uncertainty=PlanUncertainty((0.1, 0.2), (0.0, 0.3), (46.0, 5.0))),
    dict(uncertainty=PlanUncertainty((-0.1, 0.2), (0.0, 0.3), (5.0, 5.0))),
    dict(certificate=Certificate(2**32, 1, 0.5, "native", 0)),
    dict(certificate=Certificate(10, 11, 0.5, "native", 0)),
    dict(certificate=Certificate(10, 5, 0.5, "box9", 0)),
    dict(certificate=Certificate(10, 5, 0.5, 0, 0)),
    dict(certificate=Certificate(10, 5, 0.5, "native", -1)),
])
def test_unencodable_v2_plans_raise_value_error(bad):
    with pytest.raises(ValueError):
        encode_plan(example(**bad))


def test_thesis_flag_and_model_must_agree():
    with pytest.raises(ValueError):
        example(thesis_model=True)   # the model is calibrated
    assert example(model="thesis").thesis_model and example(thesis_model=True, model=None).model == "thesis"


def test_certify_sets_the_certificate_and_changes_the_id():
    plain = encode_plan(example(certificate=None))
    assert decode_plan(plain, "x").certificate is None and plain[40:56] == bytes(16)
    done = certify(plain, CERT)
    assert decode_plan(done, "x").certificate == CERT and plan_id(done) != plan_id(plain)
    assert done[:40] == plain[:40] and done[56:-4] == plain[56:-4]
    assert certify(done, None) == plain
    with pytest.raises(ValueError, match="version 1"):
        with_certificate(example(version=1, model=None, uncertainty=None, certificate=None), CERT)
    with pytest.raises(PlanError):
        certify(plain[:-1], CERT)


def test_the_planners_caps_fit_the_v2_step_limit():
    from plancc.formats.planfile import MAX_STEPS_OF
    from plancc.planning.models import MODELS

    assert MAX_STEPS_OF == {1: 52, 2: 48}
    # thesis/robust: a squeeze and a tilt per motion, one step less, one more for the settle: 2n;
    # calibrated: release, squeeze, tilt per motion: 3n (docs/planning.md)
    assert MODELS["thesis"].max_motions == MODELS["robust"].max_motions == 24
    assert MODELS["calibrated"].max_motions == 16
    assert 2 * 24 <= 48 and 3 * 16 <= 48 and 3 * 17 > 48 and 2 * 25 > 48
