"""plancc: plan compiler for a sensorless two-palm parts orienter.

The mechanics follow N. B. Zumel, "A Nonprehensile Method for Reliable Parts
Orienting" (CMU, 1997); conventions are fixed in docs/mechanics.md.
"""

__version__ = "0.1.0"
