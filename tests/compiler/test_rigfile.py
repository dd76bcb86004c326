"""plancc.formats.rigfile: defaults are the thesis rig; every kind of bad input is a
one-line RigError naming the file and the place."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from plancc.errors import EXIT_BAD_INPUT, RigError
from plancc.model.rig import THESIS_RIG
from plancc.formats.rigfile import load_rig, rig_from_dict


def write(tmp_path: Path, content, name: str = "rig.json") -> Path:
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content), encoding="utf-8")
    return path


def fails(path: Path, place: str, *words: str) -> RigError:
    """load_rig(path) raises a one-line RigError at `place` mentioning `words`."""
    with pytest.raises(RigError) as info:
        load_rig(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: {place}: "), msg
    assert info.value.exit_code == EXIT_BAD_INPUT
    for w in words:
        assert w in msg, msg
    return info.value


def test_empty_object_is_thesis_rig(tmp_path):
    assert load_rig(write(tmp_path, {})) == THESIS_RIG


def test_thesis_values_spelled_out(tmp_path):
    rig = load_rig(write(tmp_path, {
        "units": "cm", "palm_length": 30, "hinge_gap": 0.3, "sliding_transfer": False,
        "phi_min_rad": 0.5, "left_palm_deg": [30, 180], "right_palm_deg": [0, 150],
        "omega_max_rad_s": 0.5, "gravity": 98, "description": "the thesis rig"}))
    assert rig == THESIS_RIG


def test_degrees_become_radians():
    rig = rig_from_dict({"left_palm_deg": [45, 200], "right_palm_deg": [-10, 120]}, "r")
    assert rig.left_range == pytest.approx((math.pi / 4, math.radians(200)))
    assert rig.right_range == pytest.approx((math.radians(-10), math.radians(120)))


def test_defaults_follow_the_file_units():
    rig = rig_from_dict({"units": "m", "gravity": 9.81}, "r")
    assert rig.units == "m" and rig.palm_length == pytest.approx(0.3)
    assert rig.hinge_gap == pytest.approx(0.003) and rig.gravity == 9.81
    assert rig.in_units("cm").gravity == pytest.approx(981)


def test_sliding_transfer():
    assert rig_from_dict({"sliding_transfer": True}, "r").sliding_transfer is True


def test_missing_file(tmp_path):
    fails(tmp_path / "none.json", "(file)", "no such file")


def test_not_json(tmp_path):
    fails(write(tmp_path, '{"palm_length": 30,}'), "line 1:20", "not valid JSON")


def test_top_level_not_object(tmp_path):
    fails(write(tmp_path, "30"), "(top level)", "object")


def test_unknown_keys(tmp_path):
    err = fails(write(tmp_path, {"palm_lenght": 3, "colour": "red"}), "(top level)", "unknown keys")
    assert str(err).index("'colour'") < str(err).index("'palm_lenght'")
    assert "did you mean 'palm_length'" in str(err)


def test_nan(tmp_path):
    fails(write(tmp_path, '{"gravity": NaN}'), "gravity", "NaN is not a finite number")


def test_string_for_number(tmp_path):
    fails(write(tmp_path, {"palm_length": "30"}), "palm_length", "number", "string")


def test_bool_for_number(tmp_path):
    fails(write(tmp_path, {"hinge_gap": True}), "hinge_gap", "number", "boolean")


def test_number_for_bool(tmp_path):
    fails(write(tmp_path, {"sliding_transfer": 1}), "sliding_transfer", "boolean")


def test_range_not_a_pair(tmp_path):
    fails(write(tmp_path, {"left_palm_deg": [30, 90, 180]}), "left_palm_deg", "[low, high]")


def test_range_item_not_a_number(tmp_path):
    fails(write(tmp_path, {"right_palm_deg": [0, "150"]}), "right_palm_deg[1]", "number")


def test_bad_units(tmp_path):
    fails(write(tmp_path, {"units": "ft"}), "units", '"mm"')


@pytest.mark.parametrize("data, place, words", [
    ({"left_palm_deg": [120, 90]}, "left_palm_deg", "below high end"),
    ({"right_palm_deg": [0, 0]}, "right_palm_deg", "below high end"),
    ({"left_palm_deg": [30, 170]}, "left_palm_deg", "180"),
    ({"right_palm_deg": [10, 150]}, "right_palm_deg", "0 deg"),
    ({"phi_min_rad": 0}, "phi_min_rad", "(0, pi)"),
    ({"phi_min_rad": -0.2}, "phi_min_rad", "(0, pi)"),
    ({"palm_length": -30}, "palm_length", "> 0"),
    ({"hinge_gap": -0.1}, "hinge_gap", ">= 0"),
    ({"hinge_gap": 31}, "hinge_gap", "smaller than palm_length"),
    ({"omega_max_rad_s": 0}, "omega_max_rad_s", "> 0"),
    ({"gravity": -98}, "gravity", "> 0"),
    ({"left_palm_deg": [180, 190]}, "(top level)", "no cone opening"),
])
def test_impossible_limits(tmp_path, data, place, words):
    fails(write(tmp_path, data), place, "impossible limits", words)


def test_doc_examples_load():
    text = (Path(__file__).resolve().parents[2] / "docs/rig-format.md").read_text(encoding="utf-8")
    blocks = [b.split("```", 1)[0] for b in text.split("```json\n")[1:]]
    assert len(blocks) == 2
    rigs = [rig_from_dict(json.loads(b), "doc") for b in blocks]
    assert rigs[0] == THESIS_RIG and rigs[1].in_units("cm").gravity == pytest.approx(981)
