"""`plancc verify`: whole plans run in the simulated rig, with statistics and a report (docs/simulation.md)."""
