"""`plancc show` and `plancc trajectory` (compiler/plancc/cli/show.py), run
through a small argparse parser built the way plancc.cli.main builds its own."""

import csv
import io
import json
import math

import numpy as np
import pytest

from plancc.plan import trajectory as tr
from plancc.cli.main import Parser
from plancc.cli.show import add_show_parser, add_trajectory_parser
from plancc.plan.describe import show_rows
from plancc.errors import EXIT_BAD_INPUT, ArgumentError, PlanccError, PlanError
from plancc.formats.planfile import Plan, Step, certify, decode_plan, encode_plan, plan_id, read_plan
from plancc.formats.planmeta import Certificate, PlanUncertainty
from plancc.model.states import State

PI = math.pi


def bmax(phi):
    return (PI - phi) / 2.0


def make_plan(**kw):
    args = dict(
        steps=[Step("TILT_CW", 0.9599, -bmax(0.9599), 0.5, 0.5),
               Step("SQUEEZE_HOLD_RIGHT", 1.4, -bmax(1.4), 0.5, 0.2),
               Step("TILT_CCW", 1.4, bmax(1.4), 0.8, 0.5),
               Step("MOVE", 0.9599, 0.0, 1.0, 0.0)],
        load_phi=0.9599, load_beta=0.0, accel=2.0, start=State(3, "left"), goal=State(4, "left"),
        edge_count=5, mu_max=0.2, restitution=0.1, fingerprint=0xF2D81769, margin_min_deg=26.47)
    args.update(kw)
    return Plan(**args)


@pytest.fixture
def plan_file(tmp_path):
    f = tmp_path / "plan.bin"
    f.write_bytes(encode_plan(make_plan()))
    return f


def parser():
    p = Parser(prog="plancc")
    sub = p.add_subparsers(dest="command", parser_class=Parser, metavar="COMMAND")
    add_show_parser(sub)
    add_trajectory_parser(sub)
    return p


def run(capsys, *argv):
    args = parser().parse_args([str(a) for a in argv])
    code = args.run(args)
    out, err = capsys.readouterr()
    return code, out, err


# -------------------------------------------------------------------- show

def test_show_table(capsys, plan_file):
    code, out, err = run(capsys, "show", plan_file)
    assert code == 0 and err == ""
    data = plan_file.read_bytes()
    assert f"0x{plan_id(data):08X}" in out and "0xF2D81769" in out
    assert "start 3:left, goal 4:left" in out and "edge names are not stored" in out
    assert "mu_max 0.2" in out and "restitution e 0.1" in out and "26.47 deg" in out
    for kind in ("TILT_CW", "SQUEEZE_HOLD_RIGHT", "TILT_CCW", "MOVE"):
        assert kind in out
    assert f"cycle time {tr.duration(read_plan(plan_file)):.3f} s" in out
    lines = [ln for ln in out.splitlines() if ln.strip().startswith(("1 ", "2 ", "3 ", "4 "))]
    assert len(lines) == 4
    # step 1: phi 55.00, beta -62.50, psi_L 55.00, psi_R 0.00 deg, omega 0.5
    assert lines[0].split()[1:7] == ["TILT_CW", "55.00", "-62.50", "55.00", "0.00", "0.500"]


def test_show_json(capsys, plan_file):
    code, out, _ = run(capsys, "show", plan_file, "--json")
    assert code == 0
    doc = json.loads(out)
    plan = read_plan(plan_file)
    assert doc["version"] == 2 and doc["start"] == "3:left" and doc["goal"] == "4:left"
    assert (doc["model"], doc["uncertainty"], doc["certificate"]) == (None, None, None)
    assert doc["flags"] == {"value": 0, "unknown_start": False, "thesis_model": False, "sliding_transfer": False}
    assert doc["plan_id"] == f"0x{plan_id(plan_file.read_bytes()):08X}"
    assert doc["fingerprint"] == "0xF2D81769" and doc["edge_count"] == 5
    assert (doc["mu_max"], doc["restitution"], doc["accel"], doc["margin_min_deg"]) == (0.2, 0.1, 2.0, 26.47)
    assert doc["loading_pose"]["phi"] == 0.9599 and doc["loading_pose"]["beta"] == 0.0
    assert doc["cycle_time"] == pytest.approx(tr.duration(plan))
    assert doc["steps"] == json.loads(json.dumps(show_rows(plan)))
    assert [s["kind"] for s in doc["steps"]] == ["TILT_CW", "SQUEEZE_HOLD_RIGHT", "TILT_CCW", "MOVE"]


def test_show_unknown_start_and_flags(capsys, tmp_path):
    f = tmp_path / "h.bin"
    f.write_bytes(encode_plan(make_plan(start=None, thesis_model=True, sliding_transfer=True,
                                        uncertainty=PlanUncertainty((0.0, 0.2), (0.1, 0.1), (0.0, 0.0)))))
    code, out, _ = run(capsys, "show", f)
    assert code == 0 and "start unknown" in out and "flags 0x07" in out
    code, out, _ = run(capsys, "show", f, "--json")
    doc = json.loads(out)
    assert doc["start"] is None and doc["flags"]["value"] == 7 and doc["flags"]["thesis_model"]
    assert doc["model"] == "thesis"


def test_show_prints_the_model_the_ranges_and_the_certificate(capsys, tmp_path):
    f = tmp_path / "c.bin"
    plan = make_plan(model="calibrated", uncertainty=PlanUncertainty((0.1, 0.2), (0.0, 0.3), (5.0, 4.5)))
    f.write_bytes(encode_plan(plan))
    code, out, _ = run(capsys, "show", f)
    assert code == 0
    assert "model calibrated; made for: mu 0.1..0.2, restitution 0..0.3, servo error left ±5 deg, right ±4.5 deg" in out
    assert "certificate: not certified" in out
    f.write_bytes(certify(f.read_bytes(), Certificate(2000, 1990, 0.9908, "native", 7)))
    code, out, _ = run(capsys, "show", f)
    assert "certificate: 1990 of 2000 trials reached the goal, Wilson 95 % lower bound 0.9908; engine native, seed 7" in out
    doc = json.loads(run(capsys, "show", f, "--json")[1])
    assert doc["certificate"] == {"trials": 2000, "successes": 1990, "wilson_lower": 0.9908, "engine": "native",
                                  "seed": 7}
    assert doc["uncertainty"] == {"mu": [0.1, 0.2], "restitution": [0.0, 0.3], "servo_error_deg": [5.0, 4.5]}


def test_show_of_a_v1_plan_says_what_v1_knows(capsys, tmp_path):
    f = tmp_path / "v1.bin"
    f.write_bytes(encode_plan(make_plan(version=1, thesis_model=True)))
    code, out, _ = run(capsys, "show", f)
    assert code == 0 and out.startswith("plan.bin version 1,")
    assert "model thesis; made for: not recorded (a version 1 plan: mu_max 0.2, restitution e 0.1)" in out
    assert "certificate: none (a version 1 plan)" in out


def test_show_rows():
    plan = read_plan_of(make_plan())
    rows = show_rows(plan)
    segs = tr.segments(plan)
    assert [r["step"] for r in rows] == [1, 2, 3, 4]
    for r, s, seg in zip(rows, plan.steps, segs):
        assert r["kind"] == s.kind and r["phi"] == s.phi and r["beta"] == s.beta
        assert r["phi_deg"] == pytest.approx(math.degrees(s.phi))
        psi_l, psi_r = tr.palm_angles(s.phi, s.beta)
        assert r["psi_left_deg"] == pytest.approx(math.degrees(psi_l))
        assert r["psi_right_deg"] == pytest.approx(math.degrees(psi_r))
        assert (r["omega"], r["dwell"]) == (s.omega, s.dwell)
        assert r["duration"] == seg.duration and r["t_start"] == seg.t_start
    assert rows[0]["psi_right_deg"] == pytest.approx(0.0, abs=0.01)  # right palm horizontal after TILT_CW
    assert rows[2]["psi_left_deg"] == pytest.approx(180.0, abs=0.01)  # left palm horizontal after TILT_CCW


def read_plan_of(plan):
    return decode_plan(encode_plan(plan), "x")


# -------------------------------------------------------------- trajectory

def test_trajectory_csv(capsys, plan_file):
    code, out, err = run(capsys, "trajectory", plan_file, "--csv")
    assert code == 0 and err == ""
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[0] == ["t", "phi", "beta", "psi_left", "psi_right"]
    values = np.array(rows[1:], dtype=float)
    plan = read_plan(plan_file)
    ref = tr.sample(plan, 50)
    assert values.shape == ref.shape == (tr.sample_count(plan, 50), 5)
    assert np.allclose(values, ref, rtol=1e-8, atol=1e-9)
    assert values[-1, 0] >= tr.duration(plan)
    # 9 significant digits at most
    for cell in (c for r in rows[1:] for c in r):
        assert len(cell.lstrip("-").replace(".", "").split("e")[0].lstrip("0")) <= 9


def test_trajectory_rate_and_output_file(capsys, plan_file, tmp_path):
    out_file = tmp_path / "t.csv"
    code, out, _ = run(capsys, "trajectory", plan_file, "--csv", "--rate", "200", "-o", out_file)
    assert code == 0 and out == ""
    lines = out_file.read_text().splitlines()
    plan = read_plan(plan_file)
    assert lines[0] == "t,phi,beta,psi_left,psi_right"
    assert len(lines) - 1 == tr.sample_count(plan, 200)
    assert float(lines[2].split(",")[0]) == pytest.approx(1 / 200)


def test_trajectory_summary(capsys, plan_file):
    code, out, _ = run(capsys, "trajectory", plan_file)
    plan = read_plan(plan_file)
    assert code == 0
    assert f"cycle time {tr.duration(plan):.3f} s" in out
    assert f"{tr.sample_count(plan, 50)} samples at 50 Hz" in out
    assert "left palm" in out and "right palm" in out and "180.00" in out


@pytest.mark.parametrize("rate", ["0", "-5", "nan", "inf", "10000.5", "abc", "1e9"])
def test_bad_rate_is_an_argument_error(plan_file, rate):
    with pytest.raises(ArgumentError) as err:
        parser().parse_args(["trajectory", str(plan_file), "--rate", rate])
    assert err.value.exit_code == EXIT_BAD_INPUT and "\n" not in str(err.value)


def test_top_rate_is_accepted(capsys, plan_file):
    code, out, _ = run(capsys, "trajectory", plan_file, "--rate", "10000")
    assert code == 0 and "samples at 10000 Hz" in out


# ------------------------------------------------------------------ errors

@pytest.mark.parametrize("command", [["show"], ["show", "--json"], ["trajectory"], ["trajectory", "--csv"]])
def test_bad_files_are_one_line_plan_errors(tmp_path, command, plan_file):
    bad = tmp_path / "bad.bin"
    data = bytearray(plan_file.read_bytes())
    data[40] ^= 0x10
    bad.write_bytes(bytes(data))
    for path, where in ((bad, "crc"), (tmp_path / "missing.bin", "(file)"), (tmp_path, "(file)")):
        args = parser().parse_args([command[0], str(path)] + command[1:])
        with pytest.raises(PlanError) as err:
            args.run(args)
        e = err.value
        assert isinstance(e, PlanccError) and e.exit_code == EXIT_BAD_INPUT
        assert e.place == where and "\n" not in str(e) and str(e).startswith(str(path))


def test_unwritable_output_is_an_argument_error(plan_file, tmp_path):
    args = parser().parse_args(["trajectory", str(plan_file), "--csv", "-o", str(tmp_path)])
    with pytest.raises(ArgumentError) as err:
        args.run(args)
    assert err.value.exit_code == EXIT_BAD_INPUT


def test_usage_errors_are_argument_errors():
    with pytest.raises(ArgumentError):
        parser().parse_args(["show"])
    with pytest.raises(ArgumentError):
        parser().parse_args(["trajectory", "x.bin", "--bogus"])
