"""The host side reads what a plan.bin v2 header says it is (issue 18, item
3): `plancc show` and `draw plan` replay a calibrated plan through its own
calibration table (found in the cache from the header), `show` prints the
ranges and the certificate, and `plancc verify` defaults to the plan's own
ranges and says where each came from.

One calibrated house plan is compiled for the module with a coarse
calibration (about 15 s) into a cache of its own."""

import json
import os
from pathlib import Path

import pytest

from plancc import api
from plancc.cli.main import main
from plancc.formats.planfile import decode_plan, encode_plan
from plancc.plan.replay import expected_states

ROOT = Path(__file__).resolve().parents[2]
HOUSE = ROOT / "parts/house.json"
COARSE = ["--calib-trials", "3", "--calib-coarse", "20", "--calib-step", "5", "--calib-error", "2",
          "--mu-range", "0.1..0.2"]


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """(plan file, cache dir, calibration file) of a calibrated house plan to a:left."""
    tmp = tmp_path_factory.mktemp("header")
    old = os.environ.get("PLANCC_CACHE_DIR")
    os.environ["PLANCC_CACHE_DIR"] = str(tmp / "cache")
    try:
        plan = tmp / "house.bin"
        out = tmp / "compile.json"
        import contextlib
        import io

        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            # --uncertified: the header of a plan that was not certified (a certified one: test_certify.py)
            assert main(["compile", str(HOUSE), "--goal", "a:left", "-o", str(plan), "--json", "-q",
                         "--uncertified"] + COARSE) == 0
        out.write_text(buf.getvalue())
        info = json.loads(buf.getvalue())
        yield plan, tmp / "cache", info["calibration_file"]
    finally:
        if old is None:
            os.environ.pop("PLANCC_CACHE_DIR", None)
        else:
            os.environ["PLANCC_CACHE_DIR"] = old


@pytest.fixture
def cache(calibrated, monkeypatch):
    monkeypatch.setenv("PLANCC_CACHE_DIR", str(calibrated[1]))
    return calibrated


def test_the_compiled_plan_records_its_model_and_uncertainty(cache):
    plan, _pid = api.load_plan(cache[0])
    assert plan.version == 2 and plan.model == "calibrated" and plan.certificate is None
    assert plan.uncertainty.mu == (0.1, 0.2) and plan.uncertainty.restitution == (0.0, 0.3)
    assert plan.uncertainty.servo_error_deg == (2.0, 2.0)


def test_show_replays_a_calibrated_plan_with_its_table_and_ends_in_the_goal(cache, capsys):
    plan_file, _cache, table = cache
    assert main(["show", str(plan_file), "--part", str(HOUSE), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["replay"] == {"model": "calibrated", "source": f"the calibration table {table} (found in the cache)"}
    assert doc["goal_name"] == "a:left" and doc["steps"][-1]["expected"] == ["a:left"]
    # the steps follow the table, not the geometric model (they differ on this plan)
    part, rig = api.load_part_and_rig(HOUSE)
    plan, _ = api.load_plan(plan_file)
    names = part.geometry.edge_names
    calib = [[s.label(names) for s in e["states"]] for e in
             expected_states(plan, part.geometry, rig, analysis=api.load_calibration(table, part.geometry))]
    geometric = [[s.label(names) for s in e["states"]] for e in expected_states(plan, part.geometry, rig)]
    assert [r["expected"] for r in doc["steps"]] == calib != geometric


def test_show_text_names_the_states_and_prints_the_ranges(cache, capsys):
    assert main(["show", str(cache[0]), "--part", str(HOUSE)]) == 0
    out = capsys.readouterr().out
    assert "start unknown (homing plan), goal a:left;" in out and "the part is not known here" not in out
    assert "model calibrated; made for: mu 0.1..0.2, restitution 0..0.3, servo error left ±2 deg, right ±2 deg" in out
    assert "certificate: not certified" in out and "replayed with the calibration table" in out


def test_show_without_the_table_says_what_to_do(cache, capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("PLANCC_CACHE_DIR", str(tmp_path / "empty"))
    assert main(["show", str(cache[0]), "--part", str(HOUSE)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--calibration TABLE.json" in err and "has no table" in err
    assert main(["show", str(cache[0]), "--part", str(HOUSE), "--calibration", cache[2]]) == 0


def test_draw_titles_a_calibrated_plan_as_calibrated(cache, tmp_path):
    from plancc.draw.plan import plan_title

    plan, _ = api.load_plan(cache[0])
    part, _rig = api.load_part_and_rig(HOUSE)
    assert "calibrated model" in plan_title(plan, part.name, part.geometry.edge_names)
    assert main(["draw", "plan", str(HOUSE), str(cache[0]), "-o", str(tmp_path / "p.svg")]) == 0
    assert (tmp_path / "p.svg").stat().st_size > 0


def verify_json(args, tmp_path) -> dict:
    rep = tmp_path / "v.json"
    assert main(["verify", *map(str, args), "--trials", "2", "--jobs", "1", "--json", "--quiet",
                 "-o", str(rep)]) == 0
    return json.loads(rep.read_text())


def test_verify_defaults_to_the_plans_own_ranges_and_finds_its_table(cache, tmp_path):
    doc = verify_json([HOUSE, cache[0]], tmp_path)
    s = doc["settings"]
    assert (s["mu"], s["restitution"], s["calib_error_deg"]) == ([0.1, 0.2], [0.0, 0.3], 2.0)
    assert s["ranges_from"] == {"mu": "the plan's header", "restitution": "the plan's header",
                                "calib_error_deg": "the plan's header"}
    assert doc["model"] == "calibrated" and cache[2] in s["expected_from"]


def test_verify_options_override_the_header(cache, tmp_path):
    s = verify_json([HOUSE, cache[0], "--mu", "0.05..0.2", "--calib-error", "4"], tmp_path)["settings"]
    assert (s["mu"], s["calib_error_deg"], s["restitution"]) == ([0.05, 0.2], 4.0, [0.0, 0.3])
    assert s["ranges_from"]["mu"] == "--mu" and s["ranges_from"]["calib_error_deg"] == "--calib-error"


def test_verify_says_the_ranges_in_its_text_report(cache, capsys):
    assert main(["verify", str(HOUSE), str(cache[0]), "--trials", "1", "--jobs", "1", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "mu 0.1..0.2, e 0..0.3, calibration error ±2 deg" in out
    assert "ranges from: mu the plan's header; e the plan's header; calibration error the plan's header" in out


def test_verify_without_the_table_is_one_line_and_exit_2(cache, capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("PLANCC_CACHE_DIR", str(tmp_path / "empty"))
    assert main(["verify", str(HOUSE), str(cache[0]), "--trials", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no table for this part and rig at mu 0.1..0.2" in err
    assert "--calibration TABLE.json" in err


def test_verify_of_a_v1_plan_keeps_the_old_defaults(cache, tmp_path):
    from dataclasses import replace

    plan, _ = api.load_plan(ROOT / "tests/vectors/house-known-a-to-e-v2.bin")
    assert plan.model == "robust"
    v1 = tmp_path / "v1.bin"
    v1.write_bytes(encode_plan(replace(plan, version=1, model=None, uncertainty=None)))
    assert decode_plan(v1.read_bytes()).version == 1
    s = verify_json([HOUSE, v1], tmp_path)["settings"]
    assert (s["mu"], s["restitution"], s["calib_error_deg"]) == ([0.02, 0.2], [0.0, 0.3], 5.0)
    assert s["ranges_from"]["mu"].startswith("default")
    # the v2 robust plan: its own (no servo error, the speed limits' restitution, mu up to mu_max from 0.02)
    s = verify_json([HOUSE, ROOT / "tests/vectors/house-known-a-to-e-v2.bin"], tmp_path)["settings"]
    assert (s["mu"], s["restitution"], s["calib_error_deg"]) == ([0.02, 0.2], [0.1, 0.1], 0.0)
    assert "raised to 0.02" in s["ranges_from"]["mu"]


def test_draw_shadows_of_a_calibrated_plan_uses_its_table(cache, tmp_path, capsys, monkeypatch):
    assert main(["draw", "shadows", str(HOUSE), str(cache[0]), "-o", str(tmp_path / "s.svg")]) == 0
    monkeypatch.setenv("PLANCC_CACHE_DIR", str(tmp_path / "empty"))
    assert main(["draw", "shadows", str(HOUSE), str(cache[0]), "-o", str(tmp_path / "s.svg")]) == 2
    assert "--calibration TABLE.json" in capsys.readouterr().err
    assert main(["draw", "shadows", str(HOUSE), str(cache[0]), "-o", str(tmp_path / "s.svg"),
                 "--calibration", cache[2]]) == 0


def test_show_calibration_needs_part(cache, capsys):
    assert main(["show", str(cache[0]), "--calibration", cache[2]]) == 2
    assert "needs --part" in capsys.readouterr().err


def test_a_plan_that_would_not_fit_is_unreachable_with_the_reason_not_truncated(monkeypatch, capsys):
    import plancc.planning.planner as planner_module

    monkeypatch.setattr(planner_module, "MAX_STEPS", 5)
    code = main(["compile", str(HOUSE), "--model", "thesis", "--goal", "a:left", "-q"])
    err = capsys.readouterr().err
    assert code == 3 and err.count("\n") == 1
    assert "more than a plan file holds (5)" in err
