"""The mechanics of the thesis (chapters 3-6): stability, friction, equivalence regions, tilting, transitions, the transition graph, speed limits, the analysis."""
