"""What a new user meets first (plancc compile and the command line): a
symmetric part planned modulo its symmetry by default, goals listed when
there is no plan or none was asked for, a part in the wrong units refused
with both sizes, and mistyped commands named as such."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from plancc.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
HOUSE = ROOT / "parts/house.json"
HEXAGON = ROOT / "parts/hexagon-regular.json"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def in_units(tmp_path, src: Path, units: str) -> Path:
    doc = json.loads(src.read_text())
    doc["units"] = units
    f = tmp_path / f"{src.stem}-{units}.json"
    f.write_text(json.dumps(doc))
    return f


def test_a_symmetric_part_is_planned_modulo_its_symmetry_by_default(capsys, tmp_path):
    code, out, err = run(capsys, HEXAGON, "--model", "thesis", "--goal", "a:left", "-o", tmp_path / "h.bin")
    assert code == 0, err
    code, out, err = run(capsys, HEXAGON, "--model", "thesis", "--goal", "a:left", "--exact-orientation")
    assert code == 3
    assert "symmetry:" in err and "leave out --exact-orientation" in err
    code, _, err = run(capsys, HEXAGON, "--model", "thesis", "--exact-orientation", "--modulo-symmetry")
    assert code == 2 and err.count("\n") == 1


def test_no_plan_lists_the_goals_that_have_one(capsys):
    # the house in the thesis' model: 4 of its 10 goals have a plan (docs/results.md); b:left has none
    code, out, err = run(capsys, HOUSE, "--model", "thesis", "--goal", "b:left")
    assert code == 3 and err.count("\n") == 1
    assert "goals with a plan: " in err
    listed = err.split("goals with a plan: ")[1]
    assert listed.count(" motions, cycle ") == 4 and "b:left" not in listed


def test_a_goal_chosen_for_the_user_is_said(capsys, tmp_path):
    doc = json.loads(HOUSE.read_text())
    doc.pop("goal", None)
    f = tmp_path / "house-nogoal.json"
    f.write_text(json.dumps(doc))
    code, out, err = run(capsys, f, "--model", "thesis")
    assert code == 0
    assert "no goal given" in err and "the reachable state with the deepest well" in err
    assert "the other goals with a plan: " in err


def test_a_goal_that_is_no_rest_state_is_refused_before_calibrating(capsys, tmp_path, monkeypatch):
    from plancc.calibration import cache

    monkeypatch.setenv("PLANCC_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(cache, "build_table", lambda *a, **k: pytest.fail("calibrated first"))
    # the L bracket cannot stay on its edge b (its CG is outside it)
    code, _, err = run(capsys, ROOT / "parts/bracket-L.json", "--goal", "b:left")
    assert code == 2 and err.count("\n") == 1
    assert "b:left is not a rest state" in err and "its rest states: a:left" in err


@pytest.mark.parametrize("units,what", [("m", "larger than half the palm"),
                                        ("mm", "less than five hinge gaps")])
def test_a_part_in_the_wrong_units_is_refused_with_both_sizes(capsys, tmp_path, units, what):
    f = in_units(tmp_path, HOUSE, units)
    code, out, err = run(capsys, f, "--model", "thesis")
    assert code == 2 and err.count("\n") == 1
    assert what in err and f" {units} across" in err and f"{f}: size:" in err
    code, out, err = run(capsys, f, "--model", "thesis", "--force-size", "--all-goals")
    assert code == 0


def test_a_mistyped_command_is_an_unknown_command(capsys):
    code, out, err = run(capsys, "verfy", "x.json", "y.bin")
    assert code == 2
    assert err.strip() == ("plancc: error: plancc: unknown command 'verfy' (commands: analyze, compile, show, "
                           "trajectory, flash, draw, verify, part, rig; or plancc PART.json -o PLAN.bin); did you mean 'verify'?")


def test_an_argument_error_names_the_command_once(capsys):
    code, out, err = run(capsys, "compile", HOUSE, "--goal")
    assert code == 2
    assert err.strip() == "plancc: error: plancc compile: argument --goal: expected one argument"
