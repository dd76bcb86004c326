"""Rotational symmetry of a part (thesis §5.3 discussion; docs/mechanics.md
"Symmetry"): the rotations about the CG that map the hull onto itself. A part
can be oriented only modulo this group: states related by such a rotation
look the same to the palms.
"""

from __future__ import annotations

import numpy as np

from plancc.model.geometry import PartGeometry, rotation


def rotational_symmetries(geom: PartGeometry) -> list[int]:
    """Edge shifts k (0 included) such that the rotation about the CG taking
    edge e_0 onto edge e_k maps every hull vertex v_i onto v_(i+k)."""
    hull = geom.hull - geom.cg
    n = geom.n
    tol = 1e-7 * geom.size
    d = np.roll(hull, -1, axis=0) - hull
    lengths = np.hypot(d[:, 0], d[:, 1])
    radii = np.hypot(hull[:, 0], hull[:, 1])
    angle0 = np.arctan2(d[0, 1], d[0, 0])
    shifts = [0]
    for k in range(1, n):
        # cheap necessary conditions first
        if abs(lengths[k] - lengths[0]) > tol or abs(radii[k] - radii[0]) > tol:
            continue
        rot = rotation(np.arctan2(d[k, 1], d[k, 0]) - angle0)
        mapped = hull @ rot.T
        if np.all(np.hypot(*(mapped - np.roll(hull, -k, axis=0)).T) <= tol):
            shifts.append(k)
    return shifts


def symmetry_order(geom: PartGeometry) -> int:
    """Order of the rotation group of hull and CG (regular hexagon 6, rectangle 2)."""
    return len(rotational_symmetries(geom))
