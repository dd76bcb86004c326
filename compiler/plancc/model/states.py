"""States of the part in the palms: (edge, palm) pairs (thesis §3.2).

A state is one equivalence region: the part rests on one hull edge on one
palm. There are two states per hull edge; the rest states are those of the
stable edges.
"""

from __future__ import annotations

from typing import NamedTuple

LEFT = "left"
RIGHT = "right"
PALMS = (LEFT, RIGHT)

# Tilt directions. A clockwise tilt (beta decreasing) carries the part from the
# left palm to the right palm; a counterclockwise one from right to left.
CW = "cw"
CCW = "ccw"


def other_palm(palm: str) -> str:
    return RIGHT if palm == LEFT else LEFT


def tilt_direction_from(palm: str) -> str:
    """The tilt that starts with `palm` horizontal and ends with the other horizontal."""
    return CW if palm == LEFT else CCW


class State(NamedTuple):
    edge: int
    palm: str

    def label(self, names) -> str:
        return f"{names[self.edge]}:{self.palm}"

    def as_json(self, names) -> dict:
        return {"edge": self.edge, "name": names[self.edge], "palm": self.palm}
