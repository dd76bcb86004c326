"""Mass properties of a uniform lamina with holes (thesis §2.1: the CG and
the radius of gyration ρ, m ρ² the moment of inertia about the CG).

The lamina is the region inside `outline` and outside every hole, of uniform
areal density. Each ring contributes its area, first and polar second
moments with a sign (+ for the outline, - for a hole); the sums about the
lamina's CG give ρ² = J / A. Only numpy and plancc.model.geometry, so
partfile can use it for a part file's `holes` without loading any CAD reader.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from plancc.model.geometry import polygon_centroid, polygon_gyration_sq, signed_area


class Lamina(NamedTuple):
    area: float
    cg: np.ndarray
    rho: float


def _ccw(ring) -> np.ndarray:
    r = np.asarray(ring, dtype=float)
    return r if signed_area(r) > 0 else r[::-1]


def lamina_properties(outline, holes=()) -> Lamina:
    """Area, CG and ρ of the uniform lamina `outline` minus `holes`.

    The rings are simple polygons in either winding; the caller has checked
    that the holes lie inside the outline and apart from each other.

    >>> square = [(0, 0), (2, 0), (2, 2), (0, 2)]
    >>> hole = [(0.5, 0.5), (1, 0.5), (1, 1), (0.5, 1)]
    >>> lam = lamina_properties(square, [hole])
    >>> round(lam.area, 6), [round(float(c), 6) for c in lam.cg]
    (3.75, [1.016667, 1.016667])
    """
    rings = [(1.0, _ccw(outline))] + [(-1.0, _ccw(h)) for h in holes]
    areas = np.array([sign * signed_area(r) for sign, r in rings])
    centroids = np.array([polygon_centroid(r) for _, r in rings])
    area = float(areas.sum())
    cg = (areas[:, None] * centroids).sum(axis=0) / area
    # polar second moment of each ring about the lamina's CG, with its sign
    j = sum(a * polygon_gyration_sq(r, cg) for a, (_, r) in zip(areas, rings))
    return Lamina(area, cg, float(np.sqrt(j / area)))
