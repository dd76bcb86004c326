"""Physics-calibrated tilt transitions (docs/calibration.md).

The geometric model says which transitions are possible; which cone opening
inside an interval survives real dynamics is measured here, in the simulated
rig (plancc.sim). For every rest state and the tilt that starts on its palm,
the opening phi is sampled on a grid; at each sampled opening a batch of
trials runs the squeeze that brings the cone to phi, the tilt and the
release that opens the cone again (what a calibrated plan does around each
tilt), over the declared uncertainty (friction, restitution, servo error, start
position along the palm). The outcomes are counted per opening.

Sampling is adaptive: a coarse grid first, then the opening half-way between
two sampled neighbours whose results differ (or are uncertain), until such
neighbours are one fine step apart. An opening between two sampled ones with
the same result takes that result.

A cell is *certain* when one state has at least CERTAIN of its trials; else
*uncertain*, with the set of everything seen. A failure (fell off, jammed,
still moving) among the outcomes makes the cell unusable for that state.
`calibrated_motions` turns the table into the Theorem-16-style motions the
plan search (plancc.planning.search.SetSearch) runs on.

A slower speed (`Uncertainty.slow_omega`, off by default): after the
adaptive pass, every grid point whose result is not certain is sampled again
with the tilt at the slower palm speed (its own trials). The table's result
at the slower speed is that cell where one was sampled, else the one at the
calibration speed (a tilt that is certain at the calibration speed is taken
to be certain slower too, as for any plan step the speed limits slow below
it); the plan search may then use each opening at either speed
(docs/calibration.md "A slower speed").

The trial parameters of a cell depend only on the seed, the state, the tilt
direction and the cell's opening (a Latin hypercube over the uncertainty),
so a table does not depend on the order of the work or on the number of
processes.

The modules, in the order they build on each other: `uncertainty` (what the
user declares), `trials` (one cell's trials), `table` (cells and the
table), `build` (the adaptive sampling), `cache` (tables on disk),
`motions` (the table as motions for the planner and as expectations for
`plancc verify`).
"""
