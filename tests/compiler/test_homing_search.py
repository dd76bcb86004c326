"""The set search (plancc.planning.search.SetSearch) against a plain oracle.

The search promises the most robust plan (largest smallest margin), and the
shortest among those. On random motion sets the oracle finds the same by
brute force: for every margin threshold, a breadth-first search over the sets
(the same backchaining rule: a step's set is the states on its start palm
whose every outcome lies in the next set; the first step may leave the
states on its end palm in place), without the search's pruning of subsets.
"""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from plancc.planning.search import SetSearch, middle_opening, start_palm
from plancc.model.states import CCW, CW, LEFT, RIGHT, State
from plancc.mechanics.transitions import Motion

@st.composite
def instances(draw):
    n_left = draw(st.integers(2, 4))
    n_right = draw(st.integers(1, 4))
    left = [State(i, LEFT) for i in range(n_left)]
    right = [State(n_left + i, RIGHT) for i in range(n_right)]
    motions = []
    # some instances also have motions at a slower speed (a calibration's, Motion.omega)
    speeds = [None, 0.25] if draw(st.booleans()) else [None]
    for omega, (d, src, dst) in ((o, x) for o in speeds for x in ((CW, left, right), (CCW, right, left))):
        cuts = sorted(draw(st.lists(st.integers(1, 59), min_size=1, max_size=8, unique=True)))
        ends = [0] + cuts + [60]
        for a, b in zip(ends, ends[1:]):
            action = {}
            for s in src:
                kind = draw(st.integers(0, 9))
                if kind == 0:
                    continue                          # this state cannot make the motion
                if kind == 1:                         # uncertain: two outcomes
                    action[s] = frozenset(draw(st.lists(st.sampled_from(dst + src), min_size=2,
                                                        max_size=2, unique=True)))
                else:
                    action[s] = frozenset([draw(st.sampled_from(dst))])
            # openings in degrees 10..130, so margins are half the widths
            motions.append(Motion(d, math.radians(10 + 2 * a), math.radians(10 + 2 * b), action, omega))
    states = left + right
    goal = frozenset([draw(st.sampled_from(states))])
    return states, motions, goal


def completes(search: SetSearch, start_m: int, node: int, pred: int, direction: str) -> bool:
    """The backchaining's start rule: a first tilt in `direction` with this
    predecessor takes the whole start set into `node` (states on its end palm
    stay where they are)."""
    sp = search.palm_mask[start_palm(direction)]
    return start_m & ~(sp | (node & ~sp)) == 0 and (start_m & sp) & ~pred == 0


def assert_replays(steps, start: frozenset, goal: frozenset) -> None:
    """Replayed forwards, the plan's sets chain up and end in the goal."""
    cur = start
    for s in steps:
        assert s.before == cur
        cur = s.after
    assert cur <= goal


def oracle(search: SetSearch, start_m: int, goal_m: int, at: float | None = None):
    """Best (margin, -length), or None: for each margin threshold from the
    largest down, a breadth-first search over the sets themselves (a set is
    visited once; no set is pruned for being a subset of another), using
    only windows of at least that margin. The first threshold with a plan is
    the best smallest margin; its BFS depth the shortest length at it.
    `at`: only that threshold (the shortest plan whose windows are all at
    least that wide)."""
    windows = {}
    margins = set()

    def runs(node):
        if node not in windows:
            windows[node] = [(key[0], pred, w) for key in search.by_dir for pred, w in search.runs(node, key)]
            margins.update(round(w.margin_deg, 9) for _, _, w in windows[node])
        return windows[node]

    # every set reachable backwards at all, and so every margin that occurs
    seen, todo = {goal_m}, [goal_m]
    while todo:
        for _, pred, _ in runs(todo.pop()):
            if pred not in seen:
                seen.add(pred)
                todo.append(pred)
    for m in sorted(margins, reverse=True) if at is None else [round(at, 9)]:
        level, seen, length = [goal_m], {goal_m}, 0
        while level:
            length += 1
            nxt = []
            for node in level:
                for d, pred, w in runs(node):
                    if round(w.margin_deg, 9) < m:
                        continue
                    if completes(search, start_m, node, pred, d):
                        return (m, -length)
                    if pred not in seen:
                        seen.add(pred)
                        nxt.append(pred)
            level = nxt
    return None


@settings(max_examples=300, deadline=None)
@given(instances())
def test_search_is_the_most_robust_then_shortest(inst):
    states, motions, goal = inst
    search = SetSearch(states, motions, middle_opening, math.radians(10))
    start = frozenset(states)
    steps = search.search(start, goal)
    start_m, goal_m = search.mask(start), search.mask(goal)
    want = oracle(search, start_m, goal_m)
    if start_m & ~goal_m == 0:
        assert steps == []
        return
    if steps is None:
        assert want is None
        return
    got = (round(min(s.window.margin_deg for s in steps), 9), -len(steps))
    assert got == want
    # and the plan does what it says: replayed forwards, the start set ends in the goal
    assert_replays(steps, start, goal)


NARROW = (8.0, 16.0)


def oracle_narrow(search: SetSearch, start_m: int, goal_m: int, m_star: float, cost=None):
    """The calibrated model's second pass by brute force: Dijkstra over the
    sets themselves (no subset pruning) on the label (windows under
    m_star + 0.25, under each of NARROW above that, motions (with `cost`: their
    summed cost), slower ones), only windows of at least m_star. Returns the
    best label or None."""
    import heapq

    bins = [m_star + 0.25] + [t for t in NARROW if t > m_star + 0.25]
    heap = [((0,) * (len(bins) + 2), goal_m)]
    done = set()
    while heap:
        label, node = heapq.heappop(heap)
        if node == -1:
            return label
        if node in done:
            continue
        done.add(node)
        for key in search.by_dir:
            d = key[0]
            for pred, w in search.runs(node, key):
                if w.margin_deg < m_star - 1e-9:
                    continue
                k = (tuple(n + (w.margin_deg < t) for n, t in zip(label, bins))
                     + (label[-2] + (1 if cost is None else cost(w)), label[-1] + (w.omega is not None)))
                if completes(search, start_m, node, pred, d):
                    heapq.heappush(heap, (k, -1))
                heapq.heappush(heap, (k, pred))
    return None


def plain_and_narrow(inst):
    """(search with NARROW, start set, goal, the plain search's plan, the
    narrow search's plan) of an instance."""
    states, motions, goal = inst
    plain = SetSearch(states, motions, middle_opening, math.radians(10))
    search = SetSearch(states, motions, middle_opening, math.radians(10), NARROW)
    start = frozenset(states)
    return search, start, goal, plain.search(start, goal), search.search(start, goal)


@settings(max_examples=300, deadline=None)
@given(instances())
def test_calibrated_search_has_the_fewest_narrow_windows(inst):
    search, start, goal, base, steps = plain_and_narrow(inst)
    assert (base is None) == (steps is None)
    if not steps:
        return
    # as robust as the plain search's plan, up to the widest narrow threshold ...
    m_star = min(min(s.window.margin_deg for s in base), max(NARROW))
    assert min(s.window.margin_deg for s in steps) >= m_star - 1e-9
    if m_star < max(NARROW):
        assert abs(min(s.window.margin_deg for s in steps) - m_star) < 1e-9
    # ... and the fewest narrow windows, then the fewest motions, then the fewest slower ones
    bins = [m_star + 0.25] + [t for t in NARROW if t > m_star + 0.25]
    got = tuple(sum(s.window.margin_deg < t for s in steps) for t in bins) + (
        len(steps), sum(s.window.omega is not None for s in steps))
    assert got == oracle_narrow(search, search.mask(start), search.mask(goal), m_star)
    if m_star < max(NARROW):
        assert len(steps) >= len(base)
    assert_replays(steps, start, goal)


@settings(max_examples=300, deadline=None)
@given(instances(), st.integers(0, 3))
def test_a_plan_too_long_for_the_file_falls_back_to_the_shortest(inst, slack):
    """With max_motions under the fewest-narrow-windows plan's length, the
    search returns the shortest plan of the best margin (the plain search's
    length, the oracle's); with room to spare it changes nothing."""
    search, start, goal, base, narrow = plain_and_narrow(inst)
    if not narrow:
        return
    # the calibrated search's best margin is capped at the widest narrow threshold
    m_star = min(min(s.window.margin_deg for s in base), max(NARROW))
    shortest = -oracle(search, search.mask(start), search.mask(goal), at=m_star)[1]
    assert shortest <= len(base)
    limit = shortest + slack
    got = search.search(start, goal, max_motions=limit)
    if len(narrow) <= limit:
        assert got == narrow
    else:
        assert len(got) == shortest
        assert min(s.window.margin_deg for s in got) >= m_star - 1e-9
        assert_replays(got, start, goal)
    # a limit under the shortest plan still gives the shortest (the caller rejects it)
    assert len(search.search(start, goal, max_motions=shortest - 1)) == shortest


def window_cost(w) -> float:
    """A cost like the calibrated model's (plancc.planning.models, window_cost):
    a fixed part, the tilt's travel, and more for the slower speed."""
    return 1.0 + (math.pi - w.phi) * (4.0 if w.omega is not None else 1.0)


@settings(max_examples=300, deadline=None)
@given(instances())
def test_with_a_cost_the_search_has_the_smallest_estimated_cycle(inst):
    """With a window cost (the calibrated model's estimated time), among the
    plans with the fewest narrow windows the search returns one of the
    smallest summed cost, not of the fewest motions: the oracle's label."""
    states, motions, goal = inst
    search = SetSearch(states, motions, middle_opening, math.radians(10), NARROW, window_cost)
    plain = SetSearch(states, motions, middle_opening, math.radians(10))
    start = frozenset(states)
    base, steps = plain.search(start, goal), search.search(start, goal)
    assert (base is None) == (steps is None)
    if not steps:
        return
    m_star = min(min(s.window.margin_deg for s in base), max(NARROW))
    bins = [m_star + 0.25] + [t for t in NARROW if t > m_star + 0.25]
    want = oracle_narrow(search, search.mask(start), search.mask(goal), m_star, window_cost)
    got = tuple(sum(s.window.margin_deg < t for s in steps) for t in bins)
    assert got == want[:len(bins)]
    assert abs(sum(window_cost(s.window) for s in steps) - want[len(bins)]) < 1e-9
    assert_replays(steps, start, goal)
