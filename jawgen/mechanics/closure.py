"""Frictionless form closure of the four tips at θd (paper Section 5.2).

Each frictionless contact pushes along the part's inward normal: wrench w_i = (−n_i, (p_i × −n_i) / L), with
moments divided by a length L (the part's size) so forces and moments weigh alike.  Four planar wrenches give
form closure iff they positively span R³ (Markenscoff et al.: four frictionless fingers suffice in the plane),
i.e. iff the origin lies strictly inside their convex hull, a tetrahedron.  The closure margin is the distance
from the origin to the nearest face of that tetrahedron (positive inside, negative outside, zero on the
boundary of closure): the radius of the largest ball of wrenches the grasp resists with unit total contact
force (the ε-quality of Ferrari and Canny for this L1 grasp), see docs/mechanics.md.
"""
from __future__ import annotations

import numpy as np

from ..constants import tol

__all__ = ["contact_wrenches", "closure_margin"]

_FACES = ((1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2))


def contact_wrenches(points, normals, length: float) -> np.ndarray:
    """(..., k, 3) frictionless wrenches of contacts at points (..., k, 2)
    with OUTWARD normals (..., k, 2)."""
    f = -np.asarray(normals, float)
    p = np.asarray(points, float)
    m = (p[..., 0] * f[..., 1] - p[..., 1] * f[..., 0]) / length
    return np.concatenate([f, m[..., None]], axis=-1)


def closure_margin(wrenches) -> np.ndarray:
    """(...) signed distance from the origin to the boundary of
    conv(4 wrenches (..., 4, 3)); > 0 iff form closure."""
    W = np.asarray(wrenches, float)
    out = np.full(W.shape[:-2], np.inf)
    # four wrenches in one plane (e.g. two pairs of contacts sharing a normal) cannot
    # positively span R³: the flat tetrahedron's faces all lie in that plane and their orientation is
    # meaningless, so the margin is 0 there
    e = W[..., 1:, :] - W[..., :1, :]
    volume = np.abs(np.linalg.det(e))
    scale = np.max(np.linalg.norm(e, axis=-1), axis=-1) ** 3
    flat = volume <= tol.closure_flat_rel * np.maximum(scale, tol.divisor_floor)
    for opp, face in zip(range(4), _FACES, strict=True):
        a, b, c = (W[..., i, :] for i in face)
        nrm = np.cross(b - a, c - a)
        norm = np.linalg.norm(nrm, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            nrm = nrm / norm[..., None]
        # orient the normal away from the opposite vertex: the origin is inside iff it
        # is on the same side as it
        side_opp = np.sum((W[..., opp, :] - a) * nrm, axis=-1)
        # nrm now points outward of the tetrahedron
        nrm = nrm * np.where(side_opp < 0, 1.0, -1.0)[..., None]
        # > 0 when the origin is inside this face
        dist = -np.sum((0.0 - a) * nrm, axis=-1)
        dist = np.where(norm > tol.face_normal_floor, dist, 0.0)      # a flat tetrahedron spans no volume
        out = np.minimum(out, dist)
    return np.where(flat, 0.0, out)
