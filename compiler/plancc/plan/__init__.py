"""A plan as motion: its sampled (phi, beta) trajectory and its replay through the transition model."""
