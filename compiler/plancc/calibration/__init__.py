"""The calibrated model: the declared uncertainty, the trials, the adaptive table, its cache and the motions it gives the planner (docs/calibration.md)."""
