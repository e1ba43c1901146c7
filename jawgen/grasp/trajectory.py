"""The part's trajectory relative to each jaw (paper Section 5.1, Figures 8 and 11).

The jaws only translate along X.  While A and A' keep contact and C stays on the table, the part's pose
relative to a jaw is fixed by θ alone: the tip centre is fixed in the jaw, so the pivot sits at X(θ) = a_x −
x_centre(θ) in that jaw's frame, where x_centre(θ) is the tip centre's offset from C
(`heights.disc_contact`) and a_x the centre's jaw-frame x. Jaw frame (a contract): z = 0 the table, x = 0
where that jaw's first tip touches the part at θ = 0.

Body points q map into a jaw frame as  p = Rot(θ)·(q − c_k) + (X(θ), 0)  with c_k the current pivot vertex.
Lengths in mm, angles in radians.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..constants import just_before, tol
from ..errors import InfeasibleGeometry
from ..mechanics.heights import disc_contact, disc_contact_from_frame, disc_frame, pose
from ..mechanics.radius import landing_angles, pivot_index, rotate
from ..part import Geometry
from .sweep import MotionSegment

__all__ = ["Trajectory", "trajectory", "SIDES"]

#: the first tip of each jaw
SIDES = {"right": "A", "left": "A_prime"}


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Poses of the part relative to both jaws for θ in [0, θd].

    d_A, d_A_prime: tip-centre heights (mm); tip_radius (mm); a_x: jaw-frame x of each first tip's centre
    {"right": .., "left": ..}; breaks: angles where the motion is not smooth (landings, tip contact changes);
    side_breaks: {side: the breaks of that jaw's motion} — 0, θd, the landings and its own tip's contact
    changes (a jaw's motion depends on its own tip only, so it is the same for every height of the other tip).
    """

    geometry: Geometry
    theta_d: float
    d_A: float
    d_A_prime: float
    tip_radius: float
    a_x: dict
    breaks: tuple
    side_breaks: dict = None

    def tip_height(self, side: str) -> float:
        return self.d_A if side == "right" else self.d_A_prime

    def centre_offset(self, side: str, thetas) -> np.ndarray:
        """x of the side's first tip centre relative to C (m,)."""
        p = pose(self.geometry, thetas)
        return disc_contact(p, self.tip_height(side), self.tip_radius, side).centre[:, 0]

    def offset(self, side: str, thetas) -> np.ndarray:
        """X(θ): the pivot's x in the side's jaw frame, the shape of `thetas` (a float for a scalar)."""
        th = np.asarray(thetas, dtype=float)
        X = self.a_x[side] - self.centre_offset(side, th.reshape(-1))
        return X.reshape(th.shape) if th.ndim else float(X[0])

    def part_vertices(self, side: str, thetas) -> np.ndarray:
        """(m, n, 2) the part's vertices in the side's jaw frame at each θ."""
        thetas = np.atleast_1d(np.asarray(thetas, float))
        p = pose(self.geometry, thetas)
        X = self.a_x[side] - disc_contact(p, self.tip_height(side), self.tip_radius, side).centre[:, 0]
        return p.vertices + np.stack([X, np.zeros_like(X)], axis=-1)[:, None, :]

    def left_in_right(self, thetas) -> np.ndarray:
        """(m,) x of the left jaw frame's origin in the right jaw frame (the jaws' relative position)."""
        return self.offset("right", thetas) - self.offset("left", thetas)

    def to_body(self, points, theta: float) -> np.ndarray:
        """Points (k, 2) given relative to the pivot at θ → canonical body coordinates."""
        piv = pivot_index(self.geometry.vertices, [theta])[0]
        return rotate(np.asarray(points, float), -theta) + self.geometry.vertices[piv]

    def segments(self, side: str):
        """Smooth pieces of the motion for the certified sweep: [(θ0, θ1, pivot body coords (2,)), ...]."""
        out = []
        b = list(self.breaks if self.side_breaks is None else self.side_breaks[side])
        for t0, t1 in zip(b[:-1], b[1:], strict=True):
            if t1 - t0 <= PIECE_EPS:
                continue
            piv = pivot_index(self.geometry.vertices, [0.5 * (t0 + t1)])[0]
            out.append((t0, t1, self.geometry.vertices[piv].copy()))
        return out

    def motion_segments(self, side: str, theta_stop: float | None = None) -> list:
        """The side's motion for the certified sweep (`grasp.sweep.MotionSegment` items) over [0, theta_stop]
        (rad; default θd), one per smooth piece."""
        stop = self.theta_d if theta_stop is None else min(float(theta_stop), self.theta_d)
        out = []
        for t0, t1, piv in self.segments(side):
            t1 = min(t1, stop)
            if t1 - t0 <= PIECE_EPS:
                continue
            a, b = _inside(t0, t1)
            out.append(MotionSegment(t0, t1, piv, lambda x, a=a, b=b: self.offset(side, np.clip(x, a, b)),
                                     lambda lo, hi: self.offset_accel_bound(side, lo, hi)))
        return out

    def offset_accel_bound(self, side: str, t0: float, t1: float, safety: float = 2.0) -> float:
        """Bound of |X''| on [t0, t1] (mm/rad²) inside one smooth piece: `safety` times the largest second
        difference of X on the piece's fine grid (`_accel_table`) whose stencils meet [t0, t1].  X is smooth
        between breaks; the factor covers the curvature between grid points.  Documented in docs/sweep.md as
        a numerical, not interval-arithmetic, bound."""
        mid = 0.5 * (t0 + t1)
        row = next((row for row in self._accel_rows(side) if row[0] <= mid <= row[1]), None)
        if row is None:
            return 0.0
        th, d2 = row[2], row[3]                           # the piece's fine grid and second differences
        if d2.size == 0:
            return 0.0
        h = th[1] - th[0]
        # increasing: the stencils meeting [t0, t1] are a slice
        nodes = th[1:-1]
        lo, hi = int(np.searchsorted(nodes, t0 - h, "left")), int(np.searchsorted(nodes, t1 + h, "right"))
        if hi <= lo:                                      # [t0, t1] between two nodes: the nearer one
            k = int(np.clip(np.searchsorted(nodes, mid), 1, len(nodes) - 1))
            lo, hi = (k - 1, k) if abs(nodes[k - 1] - mid) <= abs(nodes[k] - mid) else (k, k + 1)
        return float(safety * d2[lo:hi].max())

    @cached_property
    def _accel_table(self) -> dict:
        """{side: [(θ0, θ1, grid (k,), |second difference| / h² at the interior nodes (k − 2,)),
        ...]} per smooth piece, at most 0.02° apart like the trajectory's own samples: one
        vectorised pose evaluation per side, shared by every bound query; each side's rows are made
        when first asked for (`_accel_rows`)."""
        return {}

    def _accel_rows(self, side: str) -> list:
        rows = self._accel_table.get(side)
        if rows is None:
            rows = []
            for t0, t1, _ in self.segments(side):
                n = max(64, int(np.ceil((t1 - t0) / np.radians(0.02))))
                th = np.linspace(*_inside(t0, t1), n + 1)
                h = th[1] - th[0]
                X = self.offset(side, th)
                rows.append((t0, t1, th, np.abs(np.diff(X, 2)) / (h * h)))
            self._accel_table[side] = rows
        return rows


#: rad, how far inside a smooth piece's ends its offset X(θ) is evaluated (`_inside`)
PIECE_EPS = tol.motion_piece


def _inside(t0: float, t1: float) -> tuple:
    """(a, b): the piece [t0, t1] (rad) shrunk by PIECE_EPS at each end, where the pose keeps the
    piece's own pivot. At a break both pivots touch the table and `pose` takes the next one, so X(θ),
    the x of the pose's pivot, jumps there by the distance between them (bench part rand-015: 17 mm;
    the sweep placed the piece's last pose that far off, the accel bound of its grid was 3e8 mm/rad²,
    and the jaw lost the material between)."""
    eps = PIECE_EPS * max(1.0, abs(t0), abs(t1))
    return (t0 + eps, t1 - eps) if t1 - t0 > 4 * eps else (t0, t1)


def _ids(c) -> np.ndarray:
    """What a DiscContact touches, as one integer per θ: the edge (>= 0), or −2 − the vertex (−1: nothing)."""
    return np.where(c.edge >= 0, c.edge, -2 - c.vertex)


def _contact_id(geometry, thetas, height, radius, side):
    return _ids(disc_contact(pose(geometry, thetas), height, radius, side))


def _refine_changes(
    geometry, lo, hi, before, height, radius, side, points: int = 129, width: float = tol.contact_change_width
) -> list:
    """Angles (rad) where the tip's contact changes from `before` (k,) inside each bracket [lo, hi] (k,): all
    brackets at once, cut into `points` − 1 pieces a round around the first sample with another contact, until
    narrower than `width` (4 rounds from the trajectory's 0.02° samples)."""
    lo, hi = np.asarray(lo, float).copy(), np.asarray(hi, float).copy()
    frac = np.linspace(0.0, 1.0, points)
    while np.any(hi - lo > width):
        grid = lo[:, None] + (hi - lo)[:, None] * frac[None, :]          # (k, points)
        ids = _contact_id(geometry, grid.ravel(), height, radius, side).reshape(grid.shape)
        other = ids != before[:, None]
        # hi is on the far side by construction
        other[:, -1] = True
        j = np.maximum(np.argmax(other, axis=1), 1)
        rows = np.arange(len(lo))
        lo, hi = grid[rows, j - 1], grid[rows, j]
    return [float(x) for x in 0.5 * (lo + hi)]


def _first_touch_x(geometry, height, radius, side) -> float:
    """a_x: the jaw-frame x of a first tip's centre at `height` (mm) = r·n_x (the
    contact at θ = 0 is at x = 0)."""
    c = disc_contact(pose(geometry, [0.0]), height, radius, side)
    if not c.found[0]:
        raise InfeasibleGeometry(f"tip at {height} mm does not touch the part at θ = 0 on the {side}")
    return float(c.centre[0, 0] - c.point[0, 0])


def _own_breaks(geometry, height, radius, side, th, grid_pose, grown=None) -> tuple:
    """The angles (rad) where a first tip's contact at `height` (mm) changes edge or vertex, found on
    the trajectory grid `th` (its pose `grid_pose`; `grown`: its `heights.DiscFrame` for a round
    tip, optional) and refined to 1e-12 rad."""
    ids = _ids(disc_contact(grid_pose, height, radius, side) if grown is None else
               disc_contact_from_frame(grid_pose, grown, height))
    if np.any(ids == -1):                                        # −2 − (−1): neither an edge nor a vertex
        lost = float(np.degrees(th[np.argmax(ids == -1)]))
        raise InfeasibleGeometry(f"the {side} jaw's first tip at {height} mm loses the part at {lost:.3f}°")
    lost = _first_pass_over(geometry, height, radius, th, grid_pose)
    # between two samples (a vertex passing under it)
    if lost is not None:
        raise InfeasibleGeometry(
            f"the {side} jaw's first tip at {height} mm loses the part at {np.degrees(lost):.3f}°"
        )
    change = np.flatnonzero(ids[1:] != ids[:-1])
    return tuple(_refine_changes(geometry, th[change], th[change + 1], ids[change], height, radius, side)
                 if change.size else [])


def _first_pass_over(geometry, height, radius, th, grid_pose, pieces: int = 128, rounds: int = 3):
    """The first angle (rad) in [th[0], th[-1]] at which a tip centred at `height` (mm) passes over the part,
    or None.  A disc tip touches the part's side iff height <= top(θ) + radius (the grown part's side spans
    every height up to there), and top(θ), the highest vertex, moves at most L·|dθ| (L the part's size), so on
    a grid step [a, b] the margin top + radius − height stays above its mean at a and b minus L·(b − a)/2.
    Steps where that bound is not positive are cut into `pieces` and sampled, `rounds` times; a step still
    unproven after that (the top within ~L·dθ/10⁷ of the tip) counts as a loss.  Certified, unlike the grid
    samples alone: a ~95 m part turning 0.02° moves its top by ~30 mm, more than a 1 mm tip."""
    L = geometry.size
    lo, hi = th[:-1], th[1:]
    margin = grid_pose.heights.max(axis=1) + radius - height
    m0, m1 = margin[:-1], margin[1:]
    for _ in range(rounds):
        open_ = 0.5 * (m0 + m1) - 0.5 * L * (hi - lo) <= 0.0
        if not open_.any():
            return None
        frac = np.linspace(0.0, 1.0, pieces + 1)
        grid = lo[open_, None] + (hi - lo)[open_, None] * frac[None, :]         # (k, pieces + 1)
        m = pose(geometry, grid.ravel()).heights.max(axis=1).reshape(grid.shape) + radius - height
        if (m < 0).any():
            return float(grid.ravel()[np.argmax((m < 0).ravel())])
        lo, hi = grid[:, :-1].ravel(), grid[:, 1:].ravel()
        m0, m1 = m[:, :-1].ravel(), m[:, 1:].ravel()
    open_ = 0.5 * (m0 + m1) - 0.5 * L * (hi - lo) <= 0.0
    return float(lo[open_][0]) if open_.any() else None


def _memo(memo, key, make):
    """memo[key], made by make() the first time (or make() without a memo)."""
    if memo is None:
        return make()
    if key not in memo:
        memo[key] = make()
    return memo[key]


def trajectory(geometry: Geometry, theta_d: float, d_A: float, d_A_prime: float, tip_radius: float = 0.0,
               step: float = np.radians(0.02), memo: dict | None = None) -> Trajectory:
    """Build the trajectory for tip centres at heights d_A (right jaw), d_A_prime (left jaw), mm.

    memo: an optional dict the caller owns and passes to every call of one search on one
    part: a jaw's motion depends on its own tip only, so each (side, height) and the grid
    pose are computed once (the same result)."""
    # breaks: landings and the angles where a first tip changes edge (the motion has
    # a kink there for point tips)
    angles, _ = landing_angles(geometry.vertices)
    shared = [0.0, theta_d] + [float(a) for a in angles[1:] if 0 < a < theta_d]   # both jaws' breaks
    grid_key = ("grid", id(geometry), float(theta_d), float(step))
    if memo is not None and grid_key in memo:
        th, grid_pose = memo[grid_key][1:]
    else:
        th = np.linspace(0.0, just_before(theta_d), max(int(np.ceil(theta_d / step)), 2) + 1)
        grid_pose = pose(geometry, th)
        if memo is not None:                   # the geometry is kept with it so that its id stays unique
            memo[grid_key] = (geometry, th, grid_pose)
    tips = (("right", d_A), ("left", d_A_prime))
    a_x = {side: _memo(memo, ("a_x", id(geometry), side, float(h), float(tip_radius)),
                       lambda s=side, h=h: _first_touch_x(geometry, h, tip_radius, s)) for side, h in tips}
    side_breaks = {}
    for side, h in tips:
        # the part grown by a round tip on the grid is the same for every height of that side
        grown = (
            None
            if memo is None or tip_radius <= 0
            else _memo(
                memo,
                ("grown", side, grid_key, float(tip_radius)),
                lambda s=side: disc_frame(grid_pose, tip_radius, s),
            )
        )
        own = _memo(memo, ("breaks", side, grid_key, float(h), float(tip_radius)),
                    lambda s=side, h=h, f=grown: _own_breaks(geometry, h, tip_radius, s, th, grid_pose, f))
        side_breaks[side] = tuple(sorted(set(shared + list(own))))
    return Trajectory(geometry, float(theta_d), float(d_A), float(d_A_prime), float(tip_radius), a_x,
                      tuple(sorted(set(side_breaks["right"]) | set(side_breaks["left"]))), side_breaks)
