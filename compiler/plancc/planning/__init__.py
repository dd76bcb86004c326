"""The planners: the set search (thesis chapter 7) and one planning model per class (docs/planning.md)."""
