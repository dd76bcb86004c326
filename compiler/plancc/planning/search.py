"""Plan search over sets of states (thesis chapter 5, §5.2; §7.4 Theorem 16).

A node is the set of states the part may be in; a motion is one tilt at an
opening phi, in one direction. Breadth-first backchaining (§5.1): start from
the goal set and ask, for every motion, which states on the motion's start
palm are surely carried into the current set (their friction outcomes all
lie in it). The search ends when the start set fits.

The first motion is special: it starts from the loading pose, where the part
may rest on either palm. A tilt towards palm P leaves a part already on P
where it is (it only levels P, Theorem 5), so the first motion may carry the
start states on its start palm into the set and leave those on P in place.

Openings: a motion's effect on a given set is the same over a run of
consecutive Theorem-16 intervals; the planner picks the phi in the middle of
the run (after the friction shift of its lower end, inside the robust phi
window) and the margin is the distance to the nearer end. The result is the
most robust plan (largest smallest margin), and the shortest among those
(`SetSearch.search`).
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass
from typing import Callable

from plancc.model.states import CW, LEFT, RIGHT, State
from plancc.mechanics.transitions import Motion


@dataclass(frozen=True)
class Window:
    """A tilt chosen for one step: direction, the run of openings that act the
    same on the step's set (phi_lo, phi_hi), the chosen phi and its margin;
    omega: the palm speed the motions it came from hold at (Motion.omega;
    None: any)."""

    direction: str
    phi_lo: float
    phi_hi: float
    phi: float
    margin_deg: float
    omega: float | None = None


@dataclass(frozen=True)
class Step:
    """One motion of a plan and the state sets before and after it."""

    window: Window
    before: frozenset
    after: frozenset


# Chooses phi inside (lo, hi): returns (phi, margin in degrees) or None. The
# flag says whether lo is a Lemma-9 breakpoint (not a rig limit).
OpeningChooser = Callable[[float, float, bool], "tuple[float, float] | None"]

# The estimated time (s) of the motion a window stands for: its squeeze, tilt
# and release at the window's speed (plancc.planning.models, window_cost).
WindowCost = Callable[[Window], float]

# the margins (deg) under which a window of the calibrated model counts as
# narrow, for the search's second criterion (SetSearch.search)
NARROW_DEG = (1.0, 2.0, 4.0, 8.0)

_UNSEEN = object()


def middle_opening(lo: float, hi: float, lo_is_breakpoint: bool) -> tuple[float, float]:
    """The thesis' choice: the middle of the interval, margin = half its width."""
    phi = 0.5 * (lo + hi)
    return phi, math.degrees(0.5 * (hi - lo))


def start_palm(direction: str) -> str:
    return LEFT if direction == CW else RIGHT


class SetSearch:
    """Backchaining plan search over sets of rest states for one motion set."""

    def __init__(self, states: list[State], motions: list[Motion], choose: OpeningChooser,
                 rig_phi_lo: float, narrow_deg: tuple = (), cost: WindowCost | None = None):
        self.states = list(states)
        self.narrow_deg = tuple(narrow_deg)
        # with a cost, the second pass ranks plans by their summed cost (an
        # estimate of the cycle, s) where it would count motions
        self.cost = cost
        self.index = {s: i for i, s in enumerate(self.states)}
        self.choose = choose
        self.rig_phi_lo = rig_phi_lo
        # per (direction, speed): motions sorted by phi, each as (lo, hi, {bit: outcome mask});
        # a speed (Motion.omega) other than None is a slower one (plancc.calibration.motions)
        self.by_dir: dict[tuple, list[tuple[float, float, dict[int, int]]]] = {}
        speeds = [None] + sorted({m.omega for m in motions if m.omega is not None}, reverse=True)
        for d, omega in itertools.product(("cw", "ccw"), speeds):
            ms = sorted((m for m in motions if m.direction == d and m.omega == omega),
                        key=lambda m: m.phi_lo)
            if not ms:
                continue
            rows = []
            for m in ms:
                act = {}
                for s, outs in m.action.items():
                    if s in self.index:
                        act[self.index[s]] = self.mask(o for o in outs if o in self.index) \
                            if all(o in self.index for o in outs) else -1
                rows.append((m.phi_lo, m.phi_hi, act))
            self.by_dir[(d, omega)] = rows
        self.palm_mask = {p: self.mask(s for s in self.states if s.palm == p) for p in (LEFT, RIGHT)}
        # per key, the Window of each run (j, k) of its intervals, once chosen (runs)
        self._windows: dict[tuple, dict] = {}

    def mask(self, states) -> int:
        m = 0
        for s in states:
            m |= 1 << self.index[s]
        return m

    def unmask(self, m: int) -> frozenset:
        return frozenset(s for i, s in enumerate(self.states) if m >> i & 1)

    def _pred(self, act: dict[int, int], target: int) -> int:
        """States whose every outcome lies in `target`."""
        p = 0
        for bit, outs in act.items():
            if outs >= 0 and outs & ~target == 0:
                p |= 1 << bit
        return p

    def runs(self, target: int, key: tuple):
        """(pred mask, Window) for every run of consecutive intervals (of one
        direction and speed) whose common predecessor set is non-empty."""
        rows = self.by_dir[key]
        windows = self._windows.setdefault(key, {})
        preds = [self._pred(act, target) for _, _, act in rows]
        for j in range(len(rows)):
            cur = preds[j]
            for k in range(j, len(rows)):
                if k > j and rows[k][0] - rows[k - 1][1] > 1e-9:
                    break  # a gap: some opening in between acts differently
                cur &= preds[k]
                if not cur:
                    break
                w = windows.get((j, k), _UNSEEN)
                if w is _UNSEEN:
                    w = windows[(j, k)] = self._window(key, j, k)
                if w is not None:
                    yield cur, w

    def _window(self, key: tuple, j: int, k: int) -> Window | None:
        """The Window of the run of intervals j..k of `key`, or None when the
        chooser finds no opening in it (the same for every target, so
        `runs` keeps it)."""
        direction, omega = key
        rows = self.by_dir[key]
        lo, hi = rows[j][0], rows[k][1]
        got = self.choose(lo, hi, lo - self.rig_phi_lo > 1e-9)
        if got is None:
            return None
        phi, margin = got
        # never exactly on an inner interval end (a breakpoint of some state)
        if any(abs(phi - rows[i][1]) < 1e-9 for i in range(j, k)):
            phi += 1e-6
        return Window(direction, lo, hi, phi, margin, omega)

    def search(self, start: frozenset, goal: frozenset, max_motions: int | None = None,
               avoid_first=()) -> list[Step] | None:
        """The most robust plan taking every state of `start` into `goal`.

        Two passes. First the best smallest margin M over all plans (a
        bottleneck search). Then, among the plans whose every window has a
        margin of at least M, the shortest one (the shorter cycle), and of
        those the one with the fewest windows at a slower speed; with
        `narrow_deg` (the calibrated model: NARROW_DEG) first the one with
        the fewest narrow windows, counted lexicographically: fewest windows
        at the bottleneck (under M + 0.25 deg), then fewest under each of
        `narrow_deg`, and then the shortest. A plan's success is about the
        product of its steps' and a narrow window is where a step fails: in
        the simulated rig, on a calibration table of format 1, the house plan
        to a:left with seven 0.5 deg windows (12 motions) succeeded in 77 % of
        200 trials, the one with three such windows (17 motions) in 99 % of
        500 (docs/calibration.md). With `narrow_deg`, M is at most its
        largest threshold: wider windows are not narrow, and all count as
        equally wide (else a window a grid step wider, e.g. at a slower
        speed, would win over a faster or shorter plan whose windows are
        all wide).

        When that plan has more than `max_motions` motions (what a plan file
        holds), the plan of margin at least M with the fewest motions is returned instead
        (it may be longer still; the caller rejects it).

        `avoid_first`: (direction, phi) pairs; no plan starts with a window
        of that direction whose run of openings holds that phi (a loading V
        that dropped parts failed in, plancc.certification.marks).

        (One pass ordered by (margin, length) would be wrong: a set reached
        early by a long path with wide windows hides its subsets reached
        later by short ones, though the plan's margin ends up the same.)"""
        start_m = self.mask(start)
        goal_m = self.mask(goal)
        if start_m & ~goal_m == 0:
            return []

        def bottleneck(label, w):
            return (max(label[0], -w.margin_deg), label[1] + 1)

        avoid = tuple(avoid_first)
        best = self._best(start_m, goal_m, (-math.inf, 0), bottleneck, -math.inf, avoid)
        if best is None:
            return None
        m_star = -best[0][0]
        if self.narrow_deg:
            m_star = min(m_star, max(self.narrow_deg))
        bins = ([m_star + 0.25] + [t for t in self.narrow_deg if t > m_star + 0.25]) if self.narrow_deg else []

        cost = self.cost or (lambda w: 1)

        def narrow_counts(label, w):
            # (narrow counts..., motions or their cost, slower ones, -smallest margin: the wider among equals)
            return (tuple(n + (w.margin_deg < t) for n, t in zip(label, bins))
                    + (label[-3] + cost(w), label[-2] + (w.omega is not None), max(label[-1], -w.margin_deg)))

        found = self._best(start_m, goal_m, (0,) * (len(bins) + 2) + (-math.inf,), narrow_counts,
                           m_star - 1e-9, avoid)
        steps = self._plan(found[1], start_m)
        if bins and max_motions is not None and len(steps) > max_motions:
            bins = []
            cost = lambda w: 1   # noqa: E731 (narrow_counts reads it): the fewest motions now
            found = self._best(start_m, goal_m, (0, 0, -math.inf), narrow_counts, m_star - 1e-9, avoid)
            steps = self._plan(found[1], start_m)
        return steps

    def _best(self, start_m: int, goal_m: int, label0: tuple, extend, floor: float, avoid: tuple = ()):
        """Best-first backchaining from the goal: labels (smaller first) start
        at `label0` and grow by `extend(label, window)`, never decreasing
        along a path, so a set popped once with a label dominates every subset
        of it popped later. Windows with a margin below `floor` are not used.
        No plan starts with a window holding one of `avoid`'s (direction, phi).
        Returns (label, back pointer chain) of the first complete plan, or None."""
        tie = itertools.count()
        # entries: (label, tie, node mask or -1 for START, back pointer)
        heap = [(label0, next(tie), goal_m, None)]
        popped: list[int] = []
        seen: set[int] = set()    # popped and every node found dominated (a fast path)
        while heap:
            label, _, node, back = heapq.heappop(heap)
            if node == -1:
                return label, back
            if node in seen or any(node & ~q == 0 for q in popped):
                seen.add(node)
                continue  # a superset was reached with a label at least as good
            popped.append(node)
            seen.add(node)
            for key in self.by_dir:
                d = key[0]
                first_ok = start_m & ~(self.palm_mask[start_palm(d)] | (node & ~self.palm_mask[start_palm(d)]))
                for pred, w in self.runs(node, key):
                    if w.margin_deg < floor:
                        continue
                    entry_back = (w, pred, node, back)
                    k = extend(label, w)
                    if first_ok == 0 and (start_m & self.palm_mask[start_palm(d)]) & ~pred == 0 \
                            and not any(d == a and w.phi_lo <= phi <= w.phi_hi for a, phi in avoid):
                        heapq.heappush(heap, (k, next(tie), -1, entry_back))
                    heapq.heappush(heap, (k, next(tie), pred, entry_back))
        return None

    def covered(self, goal: frozenset) -> list[frozenset]:
        """The maximal start sets that some plan brings into `goal`, the
        largest first: the whole backchaining from the goal (as `search`,
        without a start, every margin), then the first motion's rule at the
        loading pose (a part on the palm a tilt levels stays there) on each
        set reached. What a failed search could reach."""
        goal_m = self.mask(goal)
        popped: list[int] = []
        todo = [goal_m]
        while todo:
            node = todo.pop()
            if any(node & ~q == 0 for q in popped):
                continue
            popped = [q for q in popped if q & ~node] + [node]
            for key in self.by_dir:
                todo.extend(pred for pred, _w in self.runs(node, key))
        starts = set(popped)
        for node in popped:
            for key in self.by_dir:
                stay = node & ~self.palm_mask[start_palm(key[0])]
                starts.update(pred | stay for pred, _w in self.runs(node, key))
        best = [m for m in starts if not any(m != q and m & ~q == 0 for q in starts)]
        return sorted((self.unmask(q) for q in best), key=lambda s: (-len(s), sorted(s)))

    def _plan(self, back, start_m: int) -> list[Step]:
        """Steps in execution order from the back-pointer chain."""
        chain = []
        while back is not None:
            w, pred, node, back = back
            chain.append((w, node))
        steps = []
        cur = start_m
        for w, node in chain:
            after = self._apply(cur, w)
            steps.append(Step(w, self.unmask(cur), self.unmask(after)))
            cur = after
        return steps

    def _apply(self, cur: int, w: Window) -> int:
        """The set after tilting at w.phi: start-palm states move, the others stay."""
        rows = self.by_dir[(w.direction, w.omega)]
        sp = self.palm_mask[start_palm(w.direction)]
        out = cur & ~sp
        act = next(a for lo, hi, a in rows if lo < w.phi < hi)
        for bit in range(len(self.states)):
            if (cur & sp) >> bit & 1:
                out |= act[bit]
        return out
