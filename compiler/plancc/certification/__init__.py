"""Whole-plan certification of a compiled plan (docs/planning.md,
"Certification"): plancc.certification.run."""
