"""Accessibility of the fixturing tips B and B' (paper Section 5.1, Figures 8-9).

B (right jaw) and B' (left jaw) must touch the part at θd and at no earlier angle.  In a jaw's frame the part
sweeps a region while it turns; B may sit only where its disc touches the final pose and stays clear of every
earlier pose (θ <= θd − angle_tol) and of the approach corridor (the part at θ = 0 sliding in from the open
jaw).  That is the part of the final outline's boundary outside the sweep over [0, θd − tol], taken as the
certified swept region of `grasp.sweep` (`early_region`: it contains every earlier pose).  The paper's local
test — the vertex function (28) and the critical height h_c of eq. (32) (lost in extraction; MECHANICS.md
restores it) — is a necessary condition of this one and serves as a cross-check in the tests.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from .. import constants
from ..constants import just_before
from ..mechanics.heights import disc_contact, pose
from .motion import approach
from .sweep import swept_region
from .trajectory import Trajectory

#: certified error (mm) of the swept region the fixturing tips are tested against (`early_region`); the region
#: contains every earlier pose, so a tip the search accepts keeps more than ACCESS_MIN_GAP from the true poses
ACCESS_SWEEP_TOL = constants.tol.access_sweep_certified

#: smallest gap (mm) between a fixturing tip and any pose before θd − tol for it to count as accessible: above
#: the jaw checks' numerical tolerance (1 µm), so a tip the search accepts also passes `checks.tip_access`
ACCESS_MIN_GAP = constants.tol.access_min_gap

__all__ = [
    "ACCESS_MIN_GAP",
    "ACCESS_SWEEP_TOL",
    "FixturingCandidates",
    "early_region",
    "fixturing_candidates",
    "critical_height",
]


@dataclass(frozen=True, eq=False)
class FixturingCandidates:
    """Candidate fixturing-tip placements on one jaw at θd (arrays (k,)), in that jaw's frame, mm."""

    side: str
    heights: np.ndarray        # tip-centre heights
    centre: np.ndarray         # (k, 2) tip centres
    contact: np.ndarray        # (k, 2) contact points at θd (jaw frame)
    contact_rel: np.ndarray    # (k, 2) contact points relative to C at θd
    normal: np.ndarray         # (k, 2) outward normals at the contacts
    edge: np.ndarray           # (k,) edge index (−1 at a vertex)
    vertex: np.ndarray         # (k,) vertex index (−1 on an edge)
    clearance: np.ndarray      # (k,) signed gap between the tip and every earlier pose (mm); > 0 accessible
    found: np.ndarray          # (k,) the tip touches the final pose at that height
    min_gap: float = ACCESS_MIN_GAP

    @property
    def accessible(self) -> np.ndarray:
        return self.found & (self.clearance > self.min_gap)


def early_region(
    traj: Trajectory, side: str, theta_stop: float, opening: float = 0.0, tol: float = ACCESS_SWEEP_TOL
):
    """The region (shapely Polygon, the side's jaw frame, mm) the part sweeps for θ in [0, theta_stop] (rad),
    with the approach corridor (the θ = 0 pose slid away from the jaw by `opening`, mm) when opening > 0.

    It is `grasp.sweep.swept_region` of the trajectory's smooth pieces cut at theta_stop: it
    contains every earlier pose and exceeds them by at most about 1.75·tol (docs/sweep.md),
    so a tip clear of it is clear of the part.
    """
    g = traj.geometry
    segs = traj.motion_segments(side, theta_stop)
    trans = []
    if opening > 0:                                              # the part comes from an opened jaw
        trans.append(approach(traj, side, opening))
    if not segs and not trans:                                   # nothing turns before theta_stop
        return shapely.Polygon(traj.part_vertices(side, [0.0])[0])
    return swept_region(g.vertices, segs, trans, tol=tol).polygon


def fixturing_candidates(
    traj: Trajectory,
    side: str,
    heights,
    angle_tol: float,
    opening: float,
    tol: float = ACCESS_SWEEP_TOL,
    min_gap: float = ACCESS_MIN_GAP,
) -> FixturingCandidates:
    """Where a fixturing tip of the trajectory's tip radius may sit on `side` at each centre height in
    `heights` (mm, (k,)): its contact with the final pose and its signed clearance to the region swept before
    θd − angle_tol (rad) including the approach corridor (`early_region`, certified to `tol` mm)."""
    heights = np.asarray(heights, float)
    th_d = just_before(traj.theta_d)
    pd = pose(traj.geometry, np.full(len(heights), th_d))
    c = disc_contact(pd, heights, traj.tip_radius, side)
    X = traj.offset(side, [th_d])[0]
    shift = np.array([X, 0.0])
    centre = c.centre + shift
    swept = early_region(traj, side, traj.theta_d - angle_tol, opening, tol)
    pts = shapely.points(np.where(c.found[:, None], centre, 0.0))
    # signed distance to the earlier poses' region: negative inside it (a tip buried in the part)
    shapely.prepare(swept)
    d = shapely.distance(pts, swept.boundary)
    inside = shapely.contains_xy(swept, centre[:, 0], centre[:, 1])
    dist = np.where(inside, -d, d)
    clearance = np.where(c.found, dist - traj.tip_radius, -np.inf)
    return FixturingCandidates(side, heights, centre, c.point + shift, c.point, c.normal, c.edge, c.vertex,
                               clearance, c.found, min_gap)


def critical_height(lower_A, phi_A, d_A, lower_B, phi_B) -> np.ndarray:
    """h_c of the paper's eq. (32) (restored in MECHANICS.md): on the B edge (lower vertex (X_j,
    Z_j), direction φ_j), with tip A at height d_A on an edge with lower vertex (X_i, Z_i) and
    direction φ_i (all relative to C at θd), the points below h_c move out towards a fixed B as
    θ grows, those above recede.  Point tips.

    h_c = Z_j + sin²φ_j · [Z_i − Z_j − X_j cot φ_j + X_i cot φ_i + (d_A − Z_i) / sin²φ_i]
    """
    Xi, Zi = lower_A[..., 0], lower_A[..., 1]
    Xj, Zj = lower_B[..., 0], lower_B[..., 1]
    si, sj = np.sin(phi_A), np.sin(phi_B)
    return Zj + sj * sj * (Zi - Zj - Xj / np.tan(phi_B) + Xi / np.tan(phi_A) + (d_A - Zi) / (si * si))
