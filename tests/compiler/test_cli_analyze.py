"""`plancc analyze` end to end: the report for every example part, its
schema, and one-line errors with exit code 2."""

import json
import math
import os
import subprocess
import sys
from importlib import resources
from pathlib import Path

import jsonschema
import pytest

from plancc.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
PARTS = sorted((ROOT / "parts").glob("*.json"))
SCHEMA = json.loads(resources.files("plancc.formats").joinpath("schemas/analysis.schema.json").read_text())


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("part", PARTS, ids=[p.stem for p in PARTS])
def test_every_example_part_reports_valid_json(capsys, part):
    code, out, err = run(capsys, "analyze", str(part), "--json", "--shadows")
    assert code == 0, err
    doc = json.loads(out)
    jsonschema.validate(doc, SCHEMA)
    assert len(doc["edges"]) >= 3
    # every transition leaves a rest state and lands on the other palm
    rest = {(s["edge"], s["palm"]) for s in doc["rest_states"]}
    for t in doc["transitions"]:
        assert (t["from"]["edge"], t["from"]["palm"]) in rest
        assert all(s["palm"] != t["from"]["palm"] for s in t["to"])
        assert doc["rig"]["tilt_phi_range"][0] <= t["phi_lo"] < t["phi_hi"] <= math.pi


@pytest.mark.parametrize("part", PARTS, ids=[p.stem for p in PARTS])
def test_every_example_part_prints_a_table(capsys, part):
    code, out, err = run(capsys, "analyze", str(part))
    assert code == 0, err
    assert "mu_crit L" in out and "orientable" in out


def test_house_report_numbers(capsys):
    code, out, _ = run(capsys, "analyze", str(ROOT / "parts/house.json"), "--json")
    doc = json.loads(out)
    assert [round(e["mu_crit"]["right"], 2) for e in doc["edges"]] == [0.79, 1.27, 0.15, 1.0, 0.73]
    assert {(s["name"], s["palm"]) for s in doc["frictionally_unstable"]} == {("c", "right"), ("d", "left")}
    assert doc["edges"][0]["ends"] == [[-2, 0], [2, 0]]
    assert doc["symmetry_order"] == 1 and doc["orientable"] is True
    a_left = [t for t in doc["transitions"] if t["from"]["name"] == "a" and t["from"]["palm"] == "left"]
    assert [(round(math.degrees(t["phi_lo"]), 1), round(math.degrees(t["phi_hi"]), 1), t["to_frictionless"]["name"])
            for t in sorted(a_left, key=lambda t: t["phi_lo"])] == [(30.0, 53.7, "c"), (53.7, 141.7, "b")]


def test_mu_max_option_overrides_the_part(capsys):
    _, out, _ = run(capsys, "analyze", str(ROOT / "parts/house.json"), "--json", "--mu-max", "0.1")
    assert json.loads(out)["frictionally_unstable"] == []
    _, out, _ = run(capsys, "analyze", str(ROOT / "parts/house.json"), "--json", "--mu-max", "0.74")
    assert len(json.loads(out)["frictionally_unstable"]) == 4


def test_symmetry_and_orientability(capsys):
    def doc(name, *extra):
        return json.loads(run(capsys, "analyze", str(ROOT / f"parts/{name}.json"), "--json", *extra)[1])

    assert doc("hexagon-regular")["symmetry_order"] == 6
    assert doc("rectangle-3x2")["symmetry_order"] == 2
    # thesis §7.3 / Figure 7.7: without sliding transfers an all-stable triangle
    # splits into three pairs of states; with them it is orientable
    assert doc("triangle")["orientable"] is False


def test_rig_file_with_sliding_transfer(capsys, tmp_path):
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"sliding_transfer": True}))
    d = json.loads(run(capsys, "analyze", str(ROOT / "parts/triangle.json"), "--json", "--rig", str(rig))[1])
    assert d["orientable"] is True
    assert any(t["sliding_transfer"] for t in d["transitions"])


def test_output_file(capsys, tmp_path):
    out = tmp_path / "r.json"
    code, stdout, _ = run(capsys, "analyze", str(ROOT / "parts/house.json"), "--json", "-o", str(out))
    assert code == 0 and stdout == ""
    jsonschema.validate(json.loads(out.read_text()), SCHEMA)


@pytest.mark.parametrize("args, needle", [
    (["analyze", "nope.json"], "nope.json"),
    (["analyze", "parts/house.json", "--mu-max", "-1"], "--mu-max"),
    (["analyze", "parts/house.json", "--mu-max", "nan"], "--mu-max"),
    (["analyze", "parts/house.json", "--rig", "missing-rig.json"], "missing-rig.json"),
    (["analyze"], "PART.json"),
    (["frobnicate"], "frobnicate"),
    (["missing-part.json", "-o", "x.bin"], "missing-part.json"),
])
def test_bad_arguments_give_one_line_and_exit_2(capsys, monkeypatch, args, needle):
    monkeypatch.chdir(ROOT)
    code, out, err = run(capsys, *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("plancc: error: ") and needle in lines[0]


def test_impossible_rig_exits_2(capsys, tmp_path):
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"left_palm_deg": [30, 170]}))
    code, _, err = run(capsys, "analyze", str(ROOT / "parts/house.json"), "--rig", str(rig))
    assert code == 2 and str(rig) in err and len(err.strip().splitlines()) == 1


def test_console_script_has_no_traceback(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{ not json")
    exe = Path(sys.executable).with_name("plancc")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "plancc"]
    r = subprocess.run(cmd + ["analyze", str(bad)], capture_output=True, text=True,
                       env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert str(bad) in r.stderr


def test_a_closed_output_pipe_ends_quietly_with_141():
    """`plancc ... | head`: no traceback when the reader goes away."""
    import sys as _sys

    cmd = [_sys.executable, "-m", "plancc", "analyze", str(ROOT / "parts/house.json")]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         env={**__import__("os").environ, "PYTHONPATH": str(ROOT / "compiler")})
    p.stdout.close()           # the reader is gone before plancc writes
    err = p.stderr.read().decode()
    assert p.wait(timeout=60) == 141
    assert "Traceback" not in err
