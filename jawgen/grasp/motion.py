"""The jaws' motion relative to the part, shared by the grasp search and the CAD
(paper Section 5.1, Figure 11).

Each jaw opens by `jaw_opening` for the approach and the release; relative to one jaw the part then moves
along three pieces: the approach corridor (the θ = 0 pose slid in along X), the rotation (the trajectory's
smooth pieces, `Trajectory.motion_segments`) and the release corridor (the pose just before θd slid out).
`jaw_motion` builds them as `grasp.sweep` takes them; the jaw checks, the 2D and the 3D sweeps and the
search's jaw screen all use these, so the jaws are cut for the motion the search certified.

Lengths in mm, angles in radians, jaw frames as in `grasp.trajectory`.
"""
from __future__ import annotations

import numpy as np

from ..constants import just_before, tol
from ..mechanics.radius import pivot_index
from .sweep import Translation

__all__ = ["SWEEP_TOL", "JAW_GAP", "jaw_opening", "jaw_gap_need", "approach", "release", "jaw_motion",
           "check_angles"]

#: mm, the certified error of the swept regions the jaws are cut from (2D and 3D): 1 µm
SWEEP_TOL = tol.sweep_certified

#: mm, the gap kept between the two swept jaws' blocks at θd: each starts half of it past the final pose's
#: centroid (cad.profiles); teeth that reach across are caught by the jaw_gap check and the pipeline tries the
#: alternatives
JAW_GAP = 1.0


def jaw_opening(part) -> float:
    """How far (mm) each jaw opens for the approach and the release: half the gripper's stroke, or the part's
    width along X (ptp of the canonical outline's x) when the stroke is not limited.  part: a `Part`."""
    grip = part.gripper
    return grip.stroke / 2 if grip.stroke else float(np.ptp(part.geometry.vertices[:, 0]))


def jaw_gap_need(gripper) -> float:
    """The smallest gap (mm) the two jaws of one style keep at θd: min(JAW_GAP / 2, clearance), where closer
    jaws are trimmed clear of each other (`cad.build.trimmed_pair`).  gripper: any object with a clearance
    (mm)."""
    return min(JAW_GAP / 2, gripper.clearance)


def _check_side(side: str) -> float:
    """-1 for the right jaw, +1 for the left: the part is at −x of the open right jaw, at +x of the left."""
    if side not in ("right", "left"):
        raise ValueError(f"side must be 'right' or 'left', got {side!r}")
    return -1.0 if side == "right" else 1.0


def approach(traj, side: str, opening: float) -> Translation:
    """The approach corridor relative to one jaw: the θ = 0 pose about its pivot, slid from X0 ± opening to
    X0 (X0 = `traj.offset(side, 0)`, mm; the part comes from −x of the right jaw, +x of the left)."""
    sgn = _check_side(side)
    g = traj.geometry
    X0 = float(traj.offset(side, [0.0])[0])
    pivot0 = g.vertices[pivot_index(g.vertices, [0.0])[0]]
    return Translation(0.0, pivot0, X0 + sgn * opening, X0)


def release(traj, side: str, opening: float) -> Translation:
    """The release corridor relative to one jaw: the pose just before θd (`constants.just_before`, the pivot
    of the approach to the target) slid from Xd to Xd ± opening (Xd = `traj.offset(side, θd)`, mm)."""
    sgn = _check_side(side)
    g, td = traj.geometry, traj.theta_d
    Xd = float(traj.offset(side, [td])[0])
    pivot_d = g.vertices[pivot_index(g.vertices, [just_before(td)])[0]]
    return Translation(just_before(td), pivot_d, Xd, Xd + sgn * opening)


def jaw_motion(traj, side: str, opening: float) -> tuple[list, list]:
    """(MotionSegments, Translations) of the part relative to one jaw: the smooth pieces of
    `traj.motion_segments(side)` (each piece's offset evaluated inside it: a pivot break jumps X) and the
    [`approach`, `release`] corridors of `opening` mm.  What `grasp.sweep.swept_region` and `cad.sweep3d`
    sweep."""
    _check_side(side)
    segments = traj.motion_segments(side)
    return segments, [approach(traj, side, opening), release(traj, side, opening)]


def check_angles(theta_d: float, pose_step: float) -> np.ndarray:
    """(m,) the angles (rad) the jaw checks sample over [0, θd]: evenly spaced, at most pose_step (rad) apart,
    at least 3 (`cad.build.jaw_inputs`' poses, the search's jaw screen)."""
    return np.linspace(0.0, theta_d, max(int(np.ceil(theta_d / pose_step)), 2) + 1)
