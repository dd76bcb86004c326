"""SetSearch.covered (the start sets some plan brings into the goal, what
the calibrated model's "no plan" reason names) against the search itself."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

from plancc import api

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def planners():
    out = {}
    for name in ("house", "rectangle-3x2", "triangle"):
        part, rig, mu_max = api.load_inputs(ROOT / f"parts/{name}.json")
        out[name] = api.make_planner(part, rig, mu_max, "thesis", modulo_symmetry=False)
    return out


@pytest.mark.parametrize("name", ["house", "rectangle-3x2", "triangle"])
def test_covered_sets_are_exactly_what_the_search_finds(planners, name):
    pl = planners[name]
    search = pl.search
    rests = frozenset(pl.rests)
    for goal in pl.rests:
        target = frozenset([goal])
        cov = search.covered(target)
        assert cov and all(len(a) >= len(b) for a, b in zip(cov, cov[1:]))
        # every covered set has a plan, and no covered set holds another
        for c in cov:
            assert search.search(c, target) is not None, (name, goal, c)
        for a, b in itertools.permutations(cov, 2):
            assert not a <= b
        # the whole start set has a plan exactly when it lies in a covered set
        whole = search.search(rests, target) is not None
        assert whole == any(rests <= c for c in cov), (name, goal)
        # a covered set and one more state: a plan only if that set lies in another covered set
        for c in cov[:2]:
            for extra in sorted(rests - c)[:3]:
                bigger = c | {extra}
                assert (search.search(bigger, target) is not None) == any(bigger <= d for d in cov)
