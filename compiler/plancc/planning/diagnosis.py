"""Why a goal cannot be reached: the one-line reasons `plancc compile` prints
(docs/planning.md, "When there is no plan"). Each takes the planner, and
asks relaxed copies of it (`Planner.variant`) whether they find a plan."""

from __future__ import annotations


def too_long_reason(planner, steps) -> str:
    return (f"the shortest plan at the best margin needs {len(steps)} motions, more than "
            f"a plan file holds ({planner.max_motions} in this model)")


def symmetry_reason(planner, goal, starts, orbit) -> str:
    names = planner.geom.edge_names
    if planner.search.search(starts, orbit) is not None:
        others = ", ".join(s.label(names) for s in sorted(orbit) if s != goal)
        return (f"symmetry: the part looks the same turned by {360 // len(orbit)} deg, so "
                f"{goal.label(names)} cannot be told from {others}; it can be oriented only "
                f"modulo its rotation group (leave out --exact-orientation for that plan)")
    return (f"symmetry: the part looks the same turned by {360 // len(orbit)} deg, and even "
            f"modulo its rotation group no plan reaches the goal")


def calibrated_reason(planner, starts, target) -> str:
    thesis = planner.variant("thesis").search.search(starts, target) is not None
    flag = "" if planner.opts.modulo_symmetry else " --exact-orientation"
    return ("no plan on the calibrated transitions: in the simulated rig no sequence of "
            "tilts brings every start state there over the declared uncertainty "
            f"({100 * planner.calibration.certain_share():.0f} % of the calibrated openings are "
            "certain)" + separation_text(planner, starts, target) + "; the thesis' model "
            + (f"has a plan (--model thesis{flag})" if thesis else "has none either"))


def separation_text(planner, starts, target) -> str:
    """Which start states the calibrated motions cannot bring there
    together: the most of them one plan takes into the goal, and the rest
    (none of the largest sets holds them), from the whole backchaining."""
    names = planner.geom.edge_names
    starts = frozenset(starts)
    sets = [s & starts for s in planner.search.covered(frozenset(target))]
    if not sets or len(starts) < 2:
        return ""
    best = max(sets, key=len)
    if not best:
        return "; no calibrated motion brings any start state there"
    together = sorted(best)
    never = sorted(starts - frozenset().union(*sets))
    text = (f"; at most {len(best)} of the {len(starts)} start states go there together "
            f"(e.g. {', '.join(s.label(names) for s in together)})")
    if never:
        text += f"; no calibrated motion brings {', '.join(s.label(names) for s in never)} there at all"
    return text


def friction_reason(planner, goal, starts, target) -> str | None:
    names = planner.geom.edge_names
    rule = planner.rule
    if len(rule(goal)) > 1:
        rolls = ", ".join(s.label(names) for s in sorted(rule(goal)) if s != goal)
        return (f"friction: the goal itself is frictionally unstable at mu_max {planner.mu_max:g} "
                f"(an arrival may roll on to {rolls})")
    unstable = [s for s in planner.rests if len(rule(s)) > 1]
    if unstable:
        if planner.variant("frictionless").search.search(starts, target) is not None:
            blockers = [s for s in unstable
                        if planner.variant(s).search.search(starts, target) is not None]
            who = blockers or unstable
            return ("friction bound too high: at mu_max {:g} the frictionally unstable states {} "
                    "may roll on arrival; with frictionless contacts a plan exists".format(
                        planner.mu_max, ", ".join(s.label(names) for s in who)))
    return None


def thesis_only_reason(planner, starts, target) -> str | None:
    if planner.variant("thesis").search.search(starts, target) is not None:
        return ("only in the thesis' geometric model (--model thesis): here the openings it "
                "needs are too close to a breakpoint after the friction shift, above the "
                "phi limit, or make tilts the impact bound calls unsafe")
    return None


def reach_reason(planner, start) -> str:
    if start is not None:
        return f"not reachable from {start.label(planner.geom.edge_names)}: no sequence of tilts leads there"
    return ("not orientable from an unknown start: no sequence of tilts brings every start "
            "state to the goal")


def geometric_reason(planner, goal, start, starts, target) -> str:
    """The thesis model's reasons: friction, then reachability."""
    return friction_reason(planner, goal, starts, target) or reach_reason(planner, start)


def explain(planner, goal, start, steps) -> str:
    """Why `planner.plan(goal, start)` found no plan (`steps`: the search's
    answer, too long for a plan file, or None)."""
    starts = frozenset(planner.rests) if start is None else frozenset([start])
    if steps is not None:
        return too_long_reason(planner, steps)
    orbit = planner.orbit(goal)
    # what counts as reaching the goal: with --modulo-symmetry, its orbit
    target = orbit if planner.opts.modulo_symmetry else frozenset([goal])
    if len(orbit) > 1 and not planner.opts.modulo_symmetry:
        return symmetry_reason(planner, goal, starts, orbit)
    return planner.model.no_plan_reason(planner, goal, start, starts, target)
