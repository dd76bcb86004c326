"""The part and the machine as data: geometry, rest states, the rig, symmetry."""
