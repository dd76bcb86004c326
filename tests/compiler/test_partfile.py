"""plancc.formats.partfile: every part in parts/ loads; every kind of bad input is a
one-line PartError naming the file and the place."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from plancc.formats import partfile
from plancc.errors import EXIT_BAD_INPUT, PartError
from plancc.formats.partfile import load_part, load_schema, parse_state, part_from_dict
from plancc.mechanics.stability import edge_support
from plancc.model.states import State

REPO = Path(__file__).resolve().parents[2]
PARTS = sorted((REPO / "parts").glob("*.json"))
HOUSE = {
    "name": "house",
    "units": "cm",
    "vertices": [[-2, 0], [2, 0], [2, 4], [0, 6], [-2, 4]],
}


def write(tmp_path: Path, content, name: str = "part.json") -> Path:
    """A part file in tmp_path; `content` is JSON-dumped unless it is a str."""
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content), encoding="utf-8")
    return path


def fails(path: Path, place: str, *words: str) -> PartError:
    """load_part(path) raises a one-line PartError at `place` mentioning `words`."""
    with pytest.raises(PartError) as info:
        load_part(path)
    err = info.value
    msg = str(err)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: {place}: "), msg
    assert err.source == str(path) and err.place == place
    assert err.exit_code == EXIT_BAD_INPUT
    for w in words:
        assert w in msg, msg
    return err


def house(**changes) -> dict:
    return {**HOUSE, **changes}


# ---------------------------------------------------------------- good parts

@pytest.mark.parametrize("path", PARTS, ids=[p.name for p in PARTS])
def test_example_part_loads_and_matches_schema(path):
    data = json.loads(path.read_text())
    jsonschema.Draft202012Validator(load_schema("part.schema.json")).validate(data)
    part = load_part(path)
    assert part.units == "cm"
    assert isinstance(data.get("description"), str) and data["description"]
    assert part.source == str(path)
    assert part.geometry.n >= 3 and edge_support(part.geometry).stable.any()


def test_examples_present():
    names = {p.name for p in PARTS}
    assert {"house.json", "rectangle-3x2.json", "pseudotriangle.json", "triangle.json",
            "hexagon-regular.json", "bracket-L.json", "disc-offset.json"} <= names


def test_schemas_are_valid():
    for name in ("part.schema.json", "rig.schema.json"):
        jsonschema.Draft202012Validator.check_schema(load_schema(name))


def test_pseudotriangle_three_stable_two_unstable():
    g = load_part(REPO / "parts/pseudotriangle.json").geometry
    stable = edge_support(g).stable
    assert g.n == 5 and stable.sum() == 3


def test_triangle_all_stable():
    g = load_part(REPO / "parts/triangle.json").geometry
    assert g.n == 3 and edge_support(g).stable.all()


def test_disc_has_24_hull_edges_and_a_stable_one():
    part = load_part(REPO / "parts/disc-offset.json")
    assert part.geometry.n == 24 and edge_support(part.geometry).stable.any()
    assert np.allclose(part.geometry.cg, part.center_of_mass)
    assert part.geometry.rho == part.radius_of_gyration


def test_bracket_hull_differs_from_outline():
    part = load_part(REPO / "parts/bracket-L.json")
    assert len(part.vertices) == 6 and part.geometry.n == 5


def test_house_defaults():
    part = load_part(REPO / "parts/house.json")
    g = part.geometry
    assert part.center_of_mass is None and part.radius_of_gyration is None
    assert np.allclose(g.cg, [0.0, 2.5333], atol=1e-4)
    assert g.rho ** 2 == pytest.approx(0.8622 * 4, abs=1e-3)
    assert g.edge_names == ("a", "b", "c", "d", "e")
    assert np.allclose(g.hull[0], [-2, 0])  # e_0 is the bottom, left end first
    assert (part.mu_max, part.restitution) == (0.2, 0.1)


def test_winding_does_not_matter(tmp_path):
    ccw = load_part(write(tmp_path, house(), "ccw.json")).geometry
    cw = load_part(write(tmp_path, house(vertices=HOUSE["vertices"][::-1]), "cw.json")).geometry
    assert np.allclose(ccw.hull, cw.hull) and np.allclose(ccw.cg, cw.cg)
    assert ccw.rho == pytest.approx(cw.rho)


def test_repeated_consecutive_points_are_fine(tmp_path):
    v = [[-2, 0], [2, 0], [2, 0], [2, 4], [0, 6], [-2, 4], [-2, 0]]
    g = load_part(write(tmp_path, house(vertices=v))).geometry
    assert g.n == 5 and np.allclose(g.cg, [0.0, 2.5333], atol=1e-4)


def test_part_from_dict_and_fields():
    part = part_from_dict(house(center_of_mass=[0, 2], radius_of_gyration=1.5, goal="w:right",
                                edge_names=list("vwxyz")), "<dict>")
    assert part.goal == "w:right" and part.edge_names == tuple("vwxyz")
    assert part.geometry.edge_names == tuple("vwxyz") and part.geometry.rho == 1.5
    assert part.vertices.shape == (5, 2) and part.vertices.dtype == float


def test_parse_state():
    g = load_part(REPO / "parts/house.json").geometry
    assert parse_state(g, "c:left", "x", "goal") == State(2, "left")
    assert parse_state(g, "4:right", "x", "goal") == State(4, "right")
    for bad in ("z:left", "5:left", "c:up", "c", ":left"):
        with pytest.raises(PartError) as info:
            parse_state(g, bad, "cli", "--goal")
        assert str(info.value).startswith("cli: --goal: ")


# ---------------------------------------------------------------- bad files

def test_missing_file(tmp_path):
    fails(tmp_path / "nope.json", "(file)", "no such file")


def test_directory_is_unreadable(tmp_path):
    (tmp_path / "dir.json").mkdir()
    fails(tmp_path / "dir.json", "(file)", "directory")


def test_not_utf8(tmp_path):
    path = tmp_path / "bin.json"
    path.write_bytes(b'{"name": "\xff\xfe"}')
    fails(path, "(file)", "UTF-8")


def test_permission_denied(tmp_path, monkeypatch):
    # chmod 0 does not stop root, so simulate the refusal.
    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(partfile, "open", refuse, raising=False)
    fails(write(tmp_path, house()), "(file)", "permission denied")


def test_empty_file(tmp_path):
    fails(write(tmp_path, ""), "(file)", "empty")


def test_not_json_gives_line_and_column(tmp_path):
    fails(write(tmp_path, '{\n  "name": "x",\n  "units" "cm"\n}'), "line 3:11", "not valid JSON")


def test_duplicate_key(tmp_path):
    fails(write(tmp_path, '{"name": "a", "name": "b", "units": "cm"}'), "name", "twice")


def test_top_level_not_object(tmp_path):
    fails(write(tmp_path, [1, 2, 3]), "(top level)", "object", "array")


def test_missing_vertices(tmp_path):
    fails(write(tmp_path, {"name": "x", "units": "cm"}), "(top level)", "'vertices'")


def test_missing_name_and_units(tmp_path):
    fails(write(tmp_path, {"vertices": HOUSE["vertices"]}), "(top level)", "'name', 'units'")


def test_fewer_than_3_points(tmp_path):
    fails(write(tmp_path, house(vertices=[[0, 0], [1, 0]])), "vertices", "at least 3")


def test_fewer_than_3_distinct_points(tmp_path):
    fails(write(tmp_path, house(vertices=[[0, 0], [1, 0], [1, 0], [0, 0]])), "vertices", "3 distinct")


def test_zero_area(tmp_path):
    fails(write(tmp_path, house(vertices=[[0, 0], [1, 1], [3, 3], [2, 2]])), "vertices", "zero area")


def test_self_intersecting(tmp_path):
    err = fails(write(tmp_path, house(vertices=[[0, 0], [2, 0], [0, 2], [2, 2]])), "vertices", "itself")
    assert "vertices[1]-vertices[2]" in str(err) and "vertices[3]-vertices[0]" in str(err)


def test_outline_touching_itself(tmp_path):
    v = [[0, 0], [4, 0], [4, 4], [2, 2], [0, 4], [2, 2]]  # two loops through (2, 2)
    fails(write(tmp_path, house(vertices=v)), "vertices", "itself")


def test_outline_folding_back(tmp_path):
    fails(write(tmp_path, house(vertices=[[0, 0], [2, 0], [1, 0], [1, 1]])), "vertices", "itself")


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e400"])
def test_non_finite_number(tmp_path, literal):
    text = json.dumps(house()).replace("[2, 4]", f"[2, {literal}]")
    fails(write(tmp_path, text), "vertices[2][1]", literal, "not a finite number")


def test_non_finite_in_dict():
    with pytest.raises(PartError, match=r"^d: vertices\[0\]\[0\]: NaN is not a finite number$"):
        part_from_dict(house(vertices=[[float("nan"), 0], [1, 0], [0, 1]]), "d")


def test_string_instead_of_number(tmp_path):
    v = [[-2, 0], [2, 0], [2, 4], ["0", 6], [-2, 4]]
    fails(write(tmp_path, house(vertices=v)), "vertices[3][0]", "number", "string")


def test_boolean_instead_of_number(tmp_path):
    v = [[-2, 0], [2, 0], [2, 4], [0, True], [-2, 4]]
    fails(write(tmp_path, house(vertices=v)), "vertices[3][1]", "number", "boolean")


def test_boolean_mu_max(tmp_path):
    fails(write(tmp_path, house(mu_max=False)), "mu_max", "boolean")


def test_point_not_a_pair(tmp_path):
    v = [[-2, 0], [2, 0, 1], [2, 4]]
    fails(write(tmp_path, house(vertices=v)), "vertices[1]", "[x, y]")


def test_cg_outside_hull(tmp_path):
    fails(write(tmp_path, house(center_of_mass=[3, 1])), "center_of_mass", "inside the convex hull")


def test_cg_on_hull_edge(tmp_path):
    fails(write(tmp_path, house(center_of_mass=[2, 1])), "center_of_mass", "strictly inside")


def test_cg_in_the_hull_but_not_the_material_is_fine(tmp_path):
    v = [[0, 0], [6, 0], [6, 1], [1, 1], [1, 4], [0, 4]]
    load_part(write(tmp_path, house(vertices=v, center_of_mass=[2, 2])))


@pytest.mark.parametrize("rho", [0, -1.5])
def test_radius_of_gyration_not_positive(tmp_path, rho):
    fails(write(tmp_path, house(radius_of_gyration=rho)), "radius_of_gyration", "> 0")


def test_unknown_keys_all_listed_sorted(tmp_path):
    err = fails(write(tmp_path, house(zeta=1, colour="red", vertex=3)), "(top level)", "unknown keys")
    msg = str(err)
    assert msg.index("'colour'") < msg.index("'vertex'") < msg.index("'zeta'")
    assert "did you mean 'vertices'" in msg


def test_edge_names_wrong_length(tmp_path):
    fails(write(tmp_path, house(edge_names=["a", "b", "c"])), "edge_names", "3 names", "5 edges")


def test_edge_names_count_hull_edges_not_outline_vertices(tmp_path):
    v = [[0, 0], [6, 0], [6, 1], [1, 1], [1, 4], [0, 4]]  # 6 vertices, 5 hull edges
    fails(write(tmp_path, house(vertices=v, edge_names=list("abcdef"))), "edge_names", "5 edges")


def test_edge_names_duplicates(tmp_path):
    fails(write(tmp_path, house(edge_names=["a", "b", "a", "d", "e"])), "edge_names", '"a"', "different")


def test_edge_name_empty(tmp_path):
    fails(write(tmp_path, house(edge_names=["a", "", "c", "d", "e"])), "edge_names[1]", "edge name")


def test_goal_names_no_edge(tmp_path):
    fails(write(tmp_path, house(goal="roof:left")), "goal", "names no edge")


def test_goal_index_out_of_range(tmp_path):
    fails(write(tmp_path, house(goal="5:left")), "goal", "names no edge", "0..4")


def test_goal_names_no_palm(tmp_path):
    fails(write(tmp_path, house(goal="a:top")), "goal", "left or right")


def test_goal_without_palm(tmp_path):
    fails(write(tmp_path, house(goal="a")), "goal", "EDGE:PALM")


def test_goal_by_name_and_index_ok(tmp_path):
    assert load_part(write(tmp_path, house(goal="c:right"))).goal == "c:right"
    load_part(write(tmp_path, house(goal="2:left")))


def test_mu_max_negative(tmp_path):
    fails(write(tmp_path, house(mu_max=-0.1)), "mu_max", ">= 0")


@pytest.mark.parametrize("e", [-0.1, 1.5])
def test_restitution_out_of_range(tmp_path, e):
    fails(write(tmp_path, house(restitution=e)), "restitution")


def test_bad_units(tmp_path):
    fails(write(tmp_path, house(units="furlong")), "units", '"cm"')


def test_empty_name(tmp_path):
    fails(write(tmp_path, house(name="")), "name", "empty")


def test_doc_examples_are_real_part_files():
    # docs/part-format.md must show parts/ files verbatim.
    text = (REPO / "docs/part-format.md").read_text(encoding="utf-8")
    blocks = [b.split("```", 1)[0] for b in text.split("```json\n")[1:]]
    files = {p.read_text(encoding="utf-8") for p in PARTS}
    assert blocks and all(b in files for b in blocks)
