"""Certified 2D swept region of a convex part moving relative to one jaw.

The part is a convex polygon (body frame, CCW, mm). Relative to a jaw, which only translates along X, the part
rotates by θ about its pivot vertex while the pivot slides on the table z = 0 to X(θ) (DESIGN.md "Frames";
the paper's swept jaw, Fig. 11):

    p_jaw(θ) = Rot(θ)·(q − pivot) + (X(θ), 0),      Rot(θ) = [[cos θ, −sin θ], [sin θ, cos θ]].

`swept_region` returns a polygon that provably contains every point the part ever occupies and exceeds the
exact swept set by about `certified_error` (≤ `tol`). How (derivations in docs/sweep.md):

1. Angle steps are chosen per segment so that `step_bound` ≤ tol: every material point stays
   within that distance of the straight segment between its two end positions (rotation
   chord error + interpolation error of X).
2. A point enters the part only through the part's *leading* boundary (where the boundary moves outward). For
   a rigid motion with instantaneous centre c, edge j is leading before the foot of c on it and trailing
   after. So the swept set is the start pose plus the sweep of the leading boundary chains, and each chain's
   sweep lies (within the step bound) in the convex hull of the chain at the ends of its steps. Hulls of whole
   poses are also conservative but overshoot to FIRST order in the step wherever the sweep has a reflex
   corner, e.g. at tip A, which the part slides along (measured for the lever at 1 µm: 47 µm into the tip).
3. Pieces that lie inside the segment's start or end pose (exact poses, both in the
   union) are dropped before the
   union: convexity makes that a point-in-polygon test, and it leaves 30-40 % of the
   pieces on the bench cases.
4. The union of the rest (manifold3d's Clipper2) is dilated by the certified error
   (mitre offset); nearly straight notches and short edges of the result are simplified
   outward only (≤ 3/8·tol), which only grows it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import manifold3d
import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from .. import constants

__all__ = [
    "MotionSegment",
    "Translation",
    "SweptRegion",
    "pose_points",
    "step_bound",
    "sweep_angles",
    "swept_region",
    "distance_to_sweep",
]

# Clipper2 inside manifold3d rounds coordinates to a 1e-8 grid (measured: ≤ 3.7e-9 mm per vertex, any
# magnitude). The dilation adds this allowance so that the rounding can never make the region undercut.
_GRID_ALLOWANCE = constants.tol.sweep_grid_allowance  # mm
# Half-width of the diamond that replaces a degenerate (collinear) piece, so that Clipper keeps it.
_DEGENERATE_HALF_WIDTH = constants.tol.sweep_degenerate_half_width  # mm
# Mitre joins with a limit ≥ 1 contain the exact (round) Minkowski offset and add at most one vertex a corner.
_MITRE_LIMIT = 2.0
# Steps per piece: a piece is the hull of its body points at every angle of `_GROUP` consecutive steps.
_GROUP = 2
# Sections per C++ batch union (at every level of the union tree).
_BATCH = 16
# Outward-only simplification of the final region, so containment is untouched (`_simplify_outward`): shallow
# reflex vertices go and short edges are replaced by the extensions of their neighbours while every point of
# the result stays within _OUTWARD_BUDGET·tol of the dilated union (tracked per edge against the input ring).
# Removes Clipper's grid-size double vertices and nearly straight notches (40-gon, 1 µm: 20 of 251 vertices).
_OUTWARD_BUDGET = 0.375
# The moves in order (n: notches, e: extensions): measured on the bench cases,
# further steps remove ≤ 1 vertex.
_OUTWARD_MOVES = "nen"
# How far (mm) outside a cover pose a piece point may be and still count as inside
# (rounding of boundary points); well below the grid allowance, which therefore still
# covers Clipper's rounding (≤ 3.7e-9 mm) plus this.
_COVER_SLACK = constants.tol.sweep_cover_slack
# Largest angle step: the rotation-chord inequality in docs/sweep.md holds for dθ ≤ 2π; stay well inside.
_MAX_STEP = math.pi / 2


def _as_points(array, name: str, shape_hint: str) -> np.ndarray:
    points = np.asarray(array, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"{name} must be an array of shape {shape_hint}, got shape {points.shape}")
    if not np.isfinite(points).all():
        raise ValueError(f"{name} must be finite (no NaN or infinity)")
    return points


def _as_vector2(array, name: str) -> np.ndarray:
    vector = np.asarray(array, dtype=np.float64)
    if vector.shape != (2,) or not np.isfinite(vector).all():
        raise ValueError(f"{name} must be a finite (2,) array of body coordinates in mm, got {array!r}")
    return vector


def _finite_float(value, name: str) -> float:
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return number


def _next(a: np.ndarray) -> np.ndarray:
    """np.roll(a, -1, axis=0) (row i holds a[i + 1], cyclically; any shape, along the first axis) at a
    fraction of its cost on small arrays."""
    return np.concatenate((a[1:], a[:1]))


def _prev(a: np.ndarray) -> np.ndarray:
    """np.roll(a, 1, axis=0) (row i holds a[i − 1], cyclically)."""
    return np.concatenate((a[-1:], a[:-1]))


def _area2(ring: np.ndarray) -> float:
    """Twice the signed area (mm²) of a closed ring (m, 2) without repeated end
    point; > 0 counter-clockwise."""
    x, z = ring[:, 0], ring[:, 1]
    return float(x @ _next(z) - _next(x) @ z)


@dataclass(frozen=True)
class MotionSegment:
    """One smooth piece of the part's motion relative to a jaw.

    On θ ∈ [theta0, theta1] (rad) the part turns about `pivot` ((2,) body coordinates, mm), which sits on the
    table at X = offset(θ) (mm, vectorised over a (m,) array of angles). `offset_accel_bound(a, b)` must
    return an upper bound of |X''(θ)| on [a, b] in mm/rad²; the certificate is only as good as this bound.
    """

    theta0: float
    theta1: float
    pivot: np.ndarray
    offset: Callable[[np.ndarray], np.ndarray]
    offset_accel_bound: Callable[[float, float], float]

    def __post_init__(self):
        theta0 = _finite_float(self.theta0, "MotionSegment.theta0")
        theta1 = _finite_float(self.theta1, "MotionSegment.theta1")
        if not theta0 < theta1:
            raise ValueError(f"MotionSegment needs theta0 < theta1 (rad), got {theta0} and {theta1}")
        if not callable(self.offset) or not callable(self.offset_accel_bound):
            raise ValueError("MotionSegment.offset and MotionSegment.offset_accel_bound must be callables")
        object.__setattr__(self, "theta0", theta0)
        object.__setattr__(self, "theta1", theta1)
        object.__setattr__(self, "pivot", _as_vector2(self.pivot, "MotionSegment.pivot"))


@dataclass(frozen=True)
class Translation:
    """A straight corridor: the part at angle `theta` (rad) with its pivot moving on the table from X =
    `x_from` to X = `x_to` (mm) relative to the jaw (approach or release). For a convex part the swept set is
    exactly the convex hull of the two end poses."""

    theta: float
    pivot: np.ndarray
    x_from: float
    x_to: float

    def __post_init__(self):
        object.__setattr__(self, "theta", _finite_float(self.theta, "Translation.theta"))
        object.__setattr__(self, "x_from", _finite_float(self.x_from, "Translation.x_from"))
        object.__setattr__(self, "x_to", _finite_float(self.x_to, "Translation.x_to"))
        object.__setattr__(self, "pivot", _as_vector2(self.pivot, "Translation.pivot"))


@dataclass(frozen=True)
class SweptRegion:
    """Result of `swept_region`.

    polygon: conservative region (shapely Polygon, valid, hole-free, jaw frame, mm):
    it contains every point the
        part occupies during the motion, and contains `raw` dilated by `certified_error`.
    certified_error: mm; the largest distance by which `raw` may miss a swept point
    (step bound + simplification
        tolerance), ≤ tol. The polygon exceeds the exact swept set by about this much plus the (measured, not
        certified) overshoot of `raw`, which is ≤ 0.75·tol with the default steps_per_piece (docs/sweep.md),
        plus at most 3/8·tol where the dilated union was simplified (outward only: shallow notches filled,
        short edges replaced by the extensions of their neighbours).
    n_poses: number of distinct poses evaluated (angle grid points of all segments, two per translation).
    raw: union of the pieces before dilation (shapely Polygon or MultiPolygon).
    """

    polygon: Polygon
    certified_error: float
    n_poses: int
    raw: Polygon | MultiPolygon = field(repr=False)


def pose_points(outline, pivot, theta, X) -> np.ndarray:
    """Posed vertices p = Rot(θ)·(q − pivot) + (X, 0) in the jaw frame.

    outline: (n, 2) body points, mm. pivot: (2,) body point, mm. theta: (m,) or scalar rad. X: (m,) or scalar
    mm (broadcast against theta). Returns (m, n, 2) float64, mm (m = 1 for scalars).
    """
    points = _as_points(outline, "outline", "(n, 2)")
    pivot = _as_vector2(pivot, "pivot")
    theta, X = np.broadcast_arrays(np.atleast_1d(np.asarray(theta, np.float64)),
                                   np.atleast_1d(np.asarray(X, np.float64)))
    if theta.ndim != 1:
        raise ValueError(f"theta and X must be scalars or 1-D arrays, got shape {theta.shape}")
    return _pose(points - pivot, theta[:, None], X[:, None])


def _pose(rel: np.ndarray, theta: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Rot(theta)·rel + (X, 0); rel (..., 2) relative to the pivot, theta and X
    broadcast against rel[..., 0]."""
    cos, sin = np.cos(theta), np.sin(theta)
    x, z = np.broadcast_arrays(
        cos * rel[..., 0] - sin * rel[..., 1] + X, sin * rel[..., 0] + cos * rel[..., 1]
    )
    return np.stack([x, z], axis=-1)


def step_bound(r_max, accel_bound, dtheta):
    """Certified bound (mm) on how far any material point, at an angle between the two ends of one step, can
    be from the straight segment joining its two end positions (hence from the hull of the two end poses):

        r_max·(1 − cos(dθ/2)) + accel_bound·dθ²/8

    r_max: mm, the largest distance of a part point from the pivot (an outline vertex attains it);
    accel_bound: mm/rad², an upper bound of |X''| on the step; dtheta: rad, 0 ≤ dθ ≤ π. The first term is the
    rotation chord error at linear-in-angle interpolation (proof in docs/sweep.md; it equals the sagitta), the
    second the linear interpolation error of X. Arrays broadcast; scalars give a float.
    """
    r_max, accel_bound, dtheta = (np.asarray(v, dtype=np.float64) for v in (r_max, accel_bound, dtheta))
    for value, name in ((r_max, "r_max"), (accel_bound, "accel_bound")):
        if not (np.isfinite(value).all() and (value >= 0).all()):
            raise ValueError(f"{name} must be finite and >= 0")
    if not (np.isfinite(dtheta).all() and (dtheta >= 0).all() and (dtheta <= math.pi).all()):
        raise ValueError("dtheta must lie in [0, pi] rad; split larger steps")
    bound = r_max * (1.0 - np.cos(0.5 * dtheta)) + accel_bound * dtheta**2 / 8.0
    return float(bound) if bound.ndim == 0 else bound


def _radius(outline: np.ndarray, pivot: np.ndarray) -> float:
    return float(np.linalg.norm(outline - pivot, axis=1).max())


def _accel(segment: MotionSegment, a: float, b: float) -> float:
    value = segment.offset_accel_bound(a, b)
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"offset_accel_bound({a}, {b}) must return a number, got {value!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(
            f"offset_accel_bound({a}, {b}) must return a finite bound >= 0 (mm/rad^2), got {value}"
        )
    return value


def sweep_angles(outline, segment: MotionSegment, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Adaptive angle grid of one segment such that every step's `step_bound` ≤ tol.

    An interval is bisected while the halves' own accel bounds save steps; each final interval is split into
    the fewest equal steps h ≤ sqrt(8·tol / (r_max + M)) (which satisfy the bound because 1 − cos x ≤ x²/2),
    M being the accel bound on that interval (valid on each of its steps). Returns (angles (k+1,) rad
    increasing from theta0 to theta1, bounds (k,) mm, each ≤ tol).
    """
    outline = _as_points(outline, "outline", "(n, 2)")
    tol = _finite_float(tol, "tol")
    if tol <= 0:
        raise ValueError(f"tol must be > 0 mm, got {tol}")
    angles, _, bounds = _adaptive_steps(outline, segment, tol)
    return angles, bounds


def _adaptive_steps(outline: np.ndarray, segment: MotionSegment, tol: float):
    """(angles (k+1,), accel bound per step (k,), step bound per step (k,)); see `sweep_angles`.

    An interval is split in two only when the halves' own accel bounds save steps (2 bound calls a split), so
    a nearly constant |X''| costs three calls whatever the number of steps.
    """
    radius = _radius(outline, segment.pivot)
    target = tol * (1.0 - constants.tol.step_bound_margin_rel)  # rounding never pushes a bound over tol

    def n_steps(a: float, b: float, accel: float) -> int:
        h = min(math.sqrt(8.0 * target / (radius + accel)) if radius + accel > 0 else _MAX_STEP, _MAX_STEP)
        return max(1, math.ceil((b - a) / h))

    final = []  # (a, b, accel, steps) of the final intervals, in increasing order
    first = _accel(segment, segment.theta0, segment.theta1)
    stack = [(segment.theta0, segment.theta1, first, n_steps(segment.theta0, segment.theta1, first), True)]
    while stack:
        a, b, accel, n, may_split = stack.pop()
        if may_split and n > 1 and (b - a) > 64 * np.spacing(max(abs(a), abs(b))):
            mid = 0.5 * (a + b)
            accel_l, accel_r = _accel(segment, a, mid), _accel(segment, mid, b)
            n_l, n_r = n_steps(a, mid, accel_l), n_steps(mid, b, accel_r)
            # the halves save steps; split further only if they save enough to pay the calls
            if n_l + n_r < n:
                further = n_l + n_r <= n - max(1, n // 32)
                stack.append((mid, b, accel_r, n_r, further))  # left half on top: edges stay increasing
                stack.append((a, mid, accel_l, n_l, further))
                continue
        final.append((a, b, accel, n))
    a, b, accel, n = (np.array(column) for column in zip(*final, strict=True))
    # equal steps on each final interval, built at once: a + (b − a)·j/n for j = 1..n
    interval = np.repeat(np.arange(len(n)), n)
    j = np.arange(1, len(interval) + 1) - np.repeat(np.cumsum(n) - n, n)
    angles = np.concatenate([[segment.theta0], a[interval] + (b - a)[interval] * (j / n[interval])])
    angles[np.cumsum(n)] = b  # interval ends exactly, as np.linspace gives them
    accels = accel[interval]
    dtheta = np.diff(angles)
    # step_bound without its input checks (all values here are finite, ≥ 0 and dθ ≤ _MAX_STEP)
    bounds = radius * (1.0 - np.cos(0.5 * dtheta)) + accels * dtheta**2 / 8.0
    return angles, accels, bounds


def _offsets(segment: MotionSegment, angles: np.ndarray) -> np.ndarray:
    X = np.asarray(segment.offset(angles), dtype=np.float64)
    if X.shape != angles.shape or not np.isfinite(X).all():
        raise ValueError(f"MotionSegment.offset must map an angle array of shape {angles.shape} to finite X "
                         f"values of the same shape (mm), got shape {X.shape}")
    return X


def _leading_pieces(outline, segment, angles, accels, group):
    """Body points of every piece of one segment, posed at every angle of its group of steps.

    Steps are taken `group` at a time (the last group may be shorter). Returns (points (N, 2) jaw frame mm,
    grouped by piece and the pieces sorted by group; points per piece (pieces,); X at `angles` (k + 1,)).
    Pieces of a group: the leading boundary chains up to the foot of the group's estimated instantaneous
    centre, and "tails" covering the uncertainty of that foot (from the accel bound); see docs/sweep.md.
    """
    rel = outline - segment.pivot
    edge = _next(rel) - rel
    length2 = (edge * edge).sum(axis=1)
    length = np.sqrt(length2)
    X = _offsets(segment, angles)
    k = len(angles) - 1
    first = np.arange(0, k, group)
    last = np.minimum(first + group, k)
    theta_a, theta_b = angles[first], angles[last]
    span = theta_b - theta_a
    slope = (X[last] - X[first]) / span  # = X'(ξ) for some ξ in the group
    accel = np.maximum.reduceat(accels, first)
    mid = 0.5 * (theta_a + theta_b)
    # Instantaneous centre in the body frame (relative to the pivot): R(θ)·u = (0,
    # X') ⇒ u = X'·(sin θ, cos θ).
    centre = slope[:, None] * np.stack([np.sin(mid), np.cos(mid)], axis=-1)
    foot = (centre @ edge.T - (rel * edge).sum(axis=1)) / length2  # (groups, n) parameter along each edge
    # |X'(φ) − slope| ≤ M·span and |u(φ) − u(mid)| ≤ span/2 bound how far the centre moves within the group.
    centre_drift = accel * span + np.abs(slope) * span / 2
    foot_hi = foot + centre_drift[:, None] / length

    in_chain = foot >= 0
    tau = np.clip(foot, 0.0, 1.0)
    link = in_chain & (foot >= 1) & _next(in_chain.T).T
    start = in_chain & ~_prev(link.T).T
    cyclic = in_chain.any(axis=1) & ~start.any(axis=1)  # cannot happen for a rigid motion; stay safe
    if cyclic.any():
        start[cyclic, np.argmax(in_chain[cyclic], axis=1)] = True
    chain_id = np.cumsum(start, axis=1)
    n_chains = chain_id[:, -1]
    chain_id = np.where(chain_id == 0, n_chains[:, None], chain_id) - 1  # edges before the first start wrap
    tail_lo = np.where(in_chain, tau, 0.0)
    tail_hi = np.clip(foot_hi, 0.0, 1.0)
    tail = (foot_hi >= 0) & ~(in_chain & (tau >= 1)) & ((tail_hi > tail_lo) | ~in_chain)

    # Per group: chains first (ids 0..n_chains-1), then tails.
    n_tails = tail.sum(axis=1)
    base = np.concatenate([[0], np.cumsum(n_chains + n_tails)[:-1]])
    n = len(rel)
    flat = np.flatnonzero(in_chain)  # flat indices into (groups, n): cheaper than 2-D fancy indexing
    groups, cols = np.divmod(flat, n)
    chain_pieces = base[groups] + chain_id.ravel()[flat]
    chain_points = rel[cols] + tau.ravel()[flat, None] * edge[cols]
    s_flat = np.flatnonzero(start)
    s_groups, s_cols = np.divmod(s_flat, n)
    start_pieces = base[s_groups] + chain_id.ravel()[s_flat]
    t_flat = np.flatnonzero(tail)
    t_groups, t_cols = np.divmod(t_flat, n)
    tail_rank = np.cumsum(tail, axis=1).ravel()[t_flat] - 1
    tail_pieces = base[t_groups] + n_chains[t_groups] + tail_rank
    tail_lo_points = rel[t_cols] + tail_lo.ravel()[t_flat, None] * edge[t_cols]
    tail_hi_points = rel[t_cols] + tail_hi.ravel()[t_flat, None] * edge[t_cols]

    body = np.concatenate([chain_points, rel[s_cols], tail_lo_points, tail_hi_points])
    owner = np.concatenate([groups, s_groups, t_groups, t_groups])
    piece = np.concatenate([chain_pieces, start_pieces, tail_pieces, tail_pieces])
    # sort the body points, before they are posed (g + 1 times fewer)
    order = np.argsort(piece, kind="stable")
    body, owner = body[order], owner[order]
    # cos, sin and X at every angle of each group (the last group repeats its final angle to stay rectangular)
    slots = np.minimum(first[:, None] + np.arange(group + 1), last[:, None])  # (groups, group + 1)
    # (M, g + 1, 3)
    table = np.stack([np.cos(angles)[slots], np.sin(angles)[slots], X[slots]], axis=-1)[owner]
    cos, sin = table[..., 0], table[..., 1]
    bx, bz = body[:, 0, None], body[:, 1, None]
    posed = np.stack([cos * bx - sin * bz + table[..., 2], sin * bx + cos * bz], axis=-1)
    counts = np.bincount(piece, minlength=int(base[-1] + n_chains[-1] + n_tails[-1])) * (group + 1)
    return posed.reshape(-1, 2), counts, X


def _pseudo_angle(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """A strictly increasing function of the polar angle of (x, z) in [0, 2π), valued in [0, 4) (the "diamond
    angle"): orders directions like atan2 at a fraction of its cost. (0, 0) maps to 0."""
    d = z / np.maximum(np.abs(x) + np.abs(z), constants.tol.divisor_floor)
    return np.where(x >= 0, np.where(z >= 0, d, 4.0 + d), 2.0 - d)


def _wedges(rel: np.ndarray) -> tuple:
    """Precomputed wedge test of the outline rel (n, 2) (relative to the pivot, CCW, convex) for
    `_inside_pose`: (centre o (2,), vertices − o rotated to start at the smallest direction (n, 2), their
    pseudo-angles (n,) increasing, edges (n, 2), limits (n,))."""
    centre = rel.mean(axis=0)  # the vertex centroid: strictly inside a convex polygon of positive area
    v = rel - centre
    alpha = _pseudo_angle(v[:, 0], v[:, 1])
    k0 = int(np.argmin(alpha))
    v, alpha = np.concatenate((v[k0:], v[:k0])), np.concatenate((alpha[k0:], alpha[:k0]))
    edge = _next(v) - v
    # b is inside edge i iff cross(e_i, b − v_i) ≥ −slack·|e_i|, i.e. e_x·b_z − e_z·b_x ≥ limit_i
    limit = edge[:, 0] * v[:, 1] - edge[:, 1] * v[:, 0] - _COVER_SLACK * np.sqrt((edge * edge).sum(axis=1))
    return centre, alpha, edge, limit


def _inside_pose(points: np.ndarray, theta: float, X: float, wedges: tuple) -> np.ndarray:
    """Mask (N,) of the points (N, 2) (jaw frame, mm) that lie in the exact pose K(θ) (pivot at (X, 0)).

    wedges: `_wedges` of the outline. Each point is taken to the body frame around the vertex centroid o, b =
    R(−θ)(p − (X, 0)) − o; the vertices' directions from o increase around the polygon, so a binary search on
    the direction of b finds the wedge o, v_i, v_i+1 that holds b, and b is in K iff it is on the inner side
    of edge i: O(N log n) instead of N·n half-plane tests. Points up to _COVER_SLACK outside count as inside
    (rounding of points on the boundary); the grid allowance absorbs that.
    """
    centre, alpha, edge, limit = wedges
    cos, sin = math.cos(theta), math.sin(theta)
    x = points[:, 0] - (cos * centre[0] - sin * centre[1] + X)  # p − (X, 0) − R(θ)·o
    z = points[:, 1] - (sin * centre[0] + cos * centre[1])
    bx, bz = cos * x + sin * z, cos * z - sin * x
    wedge = np.searchsorted(alpha, _pseudo_angle(bx, bz), side="right") - 1  # −1: the wedge v_n−1, v_0
    return edge[wedge, 0] * bz - edge[wedge, 1] * bx >= limit[wedge]


def _pieces_inside(points: np.ndarray, starts: np.ndarray, counts: np.ndarray, test: np.ndarray, theta: float,
                   X: float, wedges: tuple) -> np.ndarray:
    """Mask (pieces,): the pieces selected by `test` whose every point (points[starts[i]:starts[i] +
    counts[i]]) lies in the pose K(θ); K(θ) is convex, so then the piece (their convex hull) lies in it."""
    if test.all():
        return np.logical_and.reduceat(_inside_pose(points, theta, X, wedges), starts)
    inside = test.copy()
    if inside.any():
        rows = np.repeat(inside, counts)
        inside[inside] = np.logical_and.reduceat(_inside_pose(points[rows], theta, X, wedges),
                                                 np.cumsum(counts[inside]) - counts[inside])
    return inside


def _hull_sections(points: np.ndarray, cuts: list) -> list:
    """One manifold3d CrossSection (convex hull) per piece points[lo:hi] for consecutive (lo, hi) in `cuts`;
    degenerate (collinear) pieces become thin diamonds."""
    sections = []
    diamond = _DEGENERATE_HALF_WIDTH * np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    hull = manifold3d.CrossSection.hull_points
    for lo, hi in cuts:  # plain slicing: np.split costs ~5 µs a piece
        group = points[lo:hi]
        section = hull(group)
        if section.is_empty():
            section = manifold3d.CrossSection.hull_points((group[:, None, :] + diamond).reshape(-1, 2))
        sections.append(section)
    return sections


def _segment_sections(outline: np.ndarray, segment: MotionSegment, angles: np.ndarray, accels: np.ndarray,
                      group: int) -> list:
    """CrossSections whose union contains the segment's swept set up to the step bound, in motion order.

    The start pose (the seed, docs/sweep.md), the leading-chain pieces and the end pose. A piece that lies
    inside the start or the end pose (both exact poses of the part, both in the union) is dropped: the union
    is unchanged, and Clipper gets 40 % (lever) / 30 % (40-gon) of the pieces. K(θ) is convex, so a piece (a
    convex hull) lies in it iff all its points do.
    """
    points, counts, X = _leading_pieces(outline, segment, angles, accels, group)
    rel = outline - segment.pivot
    ends = np.cumsum(counts)
    starts = ends - counts
    wedges = _wedges(rel)
    keep = ~_pieces_inside(points, starts, counts, np.ones(len(counts), bool), angles[0], X[0], wedges)
    keep &= ~_pieces_inside(points, starts, counts, keep, angles[-1], X[-1], wedges)  # the rest: the end pose
    sections = [manifold3d.CrossSection([_pose(rel, angles[0], X[0])])]
    sections.extend(
        _hull_sections(points, list(zip(starts[keep].tolist(), ends[keep].tolist(), strict=True)))
    )
    sections.append(manifold3d.CrossSection([_pose(rel, angles[-1], X[-1])]))
    return sections


def _tree_union(sections: list):
    """Union of CrossSections: C++ batch unions of `_BATCH` consecutive pieces (neighbours in motion order
    overlap), then batch unions of `_BATCH` of those, and so on. Measured (lever, 1 µm, 114 sections): 0.34
    ms, against 0.40 ms with a pairwise tree after the first level, 0.45 ms with batches of 32 and 1.1 ms for
    one batch of everything (which grows like N², LIBRARY-NOTES)."""
    if not sections:
        return manifold3d.CrossSection()
    while len(sections) > 1:
        sections = [manifold3d.CrossSection.batch_boolean(sections[i:i + _BATCH], manifold3d.OpType.Add)
                    for i in range(0, len(sections), _BATCH)]
    return sections[0]


def tree_union(items):
    """Union of a non-empty list of manifold3d solids or cross-sections by a pairwise tree of `+`
    (LIBRARY-NOTES: one batch boolean of everything grows as N²)."""
    while len(items) > 1:
        paired = [a + b for a, b in zip(items[0::2], items[1::2], strict=False)]
        if len(items) % 2:
            paired.append(items[-1])
        items = paired
    return items[0]


def _contours(section) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(outer contours, holes) of a CrossSection; Clipper2 orients outers
    counter-clockwise, holes clockwise."""
    outers, holes = [], []
    for contour in section.to_polygons():
        contour = np.asarray(contour, dtype=np.float64)
        if len(contour) < 3:
            continue
        (outers if _area2(contour) > 0 else holes).append(contour)
    return outers, holes


def _to_shapely(section) -> Polygon | MultiPolygon:
    outers, holes = _contours(section)
    if len(outers) == 1:
        return Polygon(outers[0], holes)
    polygons = [Polygon(outer) for outer in outers]
    # rare (disconnected pieces): give each hole to the outer contour that holds it
    assigned = [[] for _ in polygons]
    for hole in holes:
        probe = shapely.Point(hole[0])
        owner = next((i for i, poly in enumerate(polygons) if poly.covers(probe)), None)
        if owner is not None:
            assigned[owner].append(hole)
    polygons = [Polygon(outer, assigned[i]) for i, outer in enumerate(outers)]
    if not polygons:
        return Polygon()
    return MultiPolygon(polygons)


def _independent(candidate: np.ndarray) -> np.ndarray:
    """An independent subset (no two cyclic neighbours) of the `candidate` mask (m,): the candidates at even
    positions (the last one counts as odd when m is odd, it neighbours 0) and those at odd positions whose
    neighbours are no candidates."""
    m = len(candidate)
    even = (np.arange(m) & 1) == 0
    if m & 1:
        even[-1] = False
    return candidate & (even | ~(_prev(candidate) | _next(candidate)))


def _notch_move(x, z, err, budget):
    """One notch step of `_simplify_outward` on a counter-clockwise ring (x, z) with
    edge bounds err (all (m,))."""
    bx, bz, ax, az = _prev(x), _prev(z), _next(x), _next(z)
    cx, cz, ox, oz = ax - bx, az - bz, x - bx, z - bz
    chord2 = cx * cx + cz * cz
    along = ox * cx + oz * cz
    inward = cx * oz - cz * ox  # ≥ 0: v on the interior side of its chord (reflex or straight)
    depth = np.where((along >= 0) & (along <= chord2), inward / np.sqrt(chord2 + (chord2 == 0)), np.inf)
    cost = np.minimum(np.minimum(np.hypot(ox, oz), np.hypot(ax - x, az - z)), depth)
    merged = np.maximum(_prev(err), err) + cost
    take = (inward >= 0) & (chord2 > 0) & (merged <= budget)
    if not take.any():
        return None
    take = _independent(take)
    index = np.flatnonzero(take)
    err = err.copy()
    err[index - 1] = merged[index]  # the new edge a -> b starts at a, the vertex before v (index −1 wraps)
    keep = ~take
    return x[keep], z[keep], err[keep]


def _extension_move(x, z, err, budget):
    """One extension step of `_simplify_outward` (edge i = v_i -> v_i+1 replaced by the extensions of its
    neighbours to their intersection w) on a counter-clockwise ring; None when nothing is removed."""
    x1, z1 = _next(x), _next(z)
    ix, iz = x - _prev(x), z - _prev(z)  # v_i − v_i−1
    ex, ez = x1 - x, z1 - z  # v_i+1 − v_i
    kx, kz = x1 - _next(x1), z1 - _next(z1)  # v_i+1 − v_i+2
    den = ix * kz - iz * kx
    bad = den == 0
    safe = den + bad
    s = (ex * kz - ez * kx) / safe  # w = v_i + s·(v_i − v_i−1) = v_i+1 + u·(v_i+1 − v_i+2)
    u = (ex * iz - ez * ix) / safe
    wx, wz = s * ix, s * iz  # w − v_i
    length = np.hypot(ex, ez)
    height = ez * wx - ex * wz  # |e|·(distance of w outside the edge) (right of a CCW edge)
    acute = (ix * ex + iz * ez > 0) & (ex * kx + ez * kz < 0)
    cost = np.minimum(np.minimum(np.hypot(wx, wz), np.hypot(wx - ex, wz - ez)),
                      np.where(acute, height / (length + (length == 0)), np.inf))
    grown = err + cost
    take = ~bad & (s > 0) & (u > 0) & (height >= 0) & (length > 0) & (grown <= budget)
    if not take.any():
        return None
    take = _independent(take)
    index = np.flatnonzero(take)
    following = (index + 1) % len(x)
    line = err.copy()  # the neighbouring edges are extended by up to `grown` (distinct indices in each step)
    line[index - 1] = np.maximum(line[index - 1], grown[index])  # edge i − 1 (index −1 wraps)
    line[following] = np.maximum(line[following], grown[index])  # edge i + 1
    line[index] = line[following]  # v_i moves to w and starts the old edge i + 1; v_i+1 goes
    x, z = x.copy(), z.copy()
    x[index] += wx[index]
    z[index] += wz[index]
    keep = ~_prev(take)
    return x[keep], z[keep], line[keep]


def _simplify_outward(ring: np.ndarray, budget: float, moves: str = _OUTWARD_MOVES) -> np.ndarray:
    """Outward-only simplification of a closed ring (m, 2), mm, without repeated end point:
    the result contains the ring's region, and every point of the result lies within
    `budget` (mm) of it (one-sided Hausdorff).

    Two moves, each adding triangles outside the current region, applied in the order `moves` gives ("n"
    notch, "e" extension), each step on an independent set of the ring (`_independent`):
    * *notch*: a reflex vertex v between a and b goes; the region gains the triangle a, v,
      b, each point of which lies within g = min(|v − a|, |v − b|, dist(v, ab) when the foot
      of v lies on ab) of the old edges av, vb;
    * *extension*: an edge v_i v_i+1 goes and its neighbours are extended to their intersection w
      (beyond v_i and beyond v_i+1, on the outer side); the region gains the triangle v_i, w,
      v_i+1, each point of which lies within g = min(|w − v_i|, |w − v_i+1|, its height when both
      base angles are acute) of the removed edge.
    Every edge carries err, a bound on the distance of its points from the INPUT region (0 at the start); a
    move is allowed only if the largest err of the edges it replaces plus g is ≤ budget, and the new edges
    carry that value (an extended edge the larger of it and its own). So the budget is spent against the
    input ring, not per step. Returns `ring` itself when nothing is removed.
    """
    if len(ring) < 6 or budget <= 0:
        return ring
    clockwise = _area2(ring) < 0
    points = ring[::-1] if clockwise else ring
    state = (np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1]), np.zeros(len(ring)))
    changed = False
    for move in moves:
        if len(state[0]) < 6:
            break
        result = (_notch_move if move == "n" else _extension_move)(*state, budget)
        if result is not None:
            state, changed = result, True
    if not changed:
        return ring
    out = np.stack(state[:2], axis=-1)
    return out[::-1] if clockwise else out


def _validate_outline(outline) -> np.ndarray:
    points = _as_points(outline, "outline", "(n, 2)")
    if len(points) < 3:
        raise ValueError(f"outline needs at least 3 vertices, got {len(points)}")
    edge = _next(points) - points
    length = np.linalg.norm(edge, axis=1)
    scale = float(np.abs(points).max()) or 1.0
    if (length <= constants.tol.outline_repeat_rel * scale).any():
        raise ValueError("outline has repeated consecutive vertices; remove them")
    following = _next(edge)
    turn = edge[:, 0] * following[:, 1] - edge[:, 1] * following[:, 0]
    if _area2(points) <= 0:
        raise ValueError("outline must be counter-clockwise with positive area (reverse the vertex order)")
    if (turn < -constants.tol.convex_turn * length * _next(length)).any():
        raise ValueError("outline must be convex (pass its convex hull, counter-clockwise)")
    return points


def swept_region(outline, segments: Sequence[MotionSegment], translations: Sequence[Translation] = (),
                 tol: float = constants.tol.sweep_certified, simplify: float = 0.0, *,
                 steps_per_piece: int = _GROUP) -> SweptRegion:
    """Conservative region swept by a convex part over smooth motion segments and translation corridors.

    outline: (n, 2) body vertices, CCW, convex, mm. segments: MotionSegment items (pose continuity between
    them is not required). translations: Translation corridors (exact). tol: mm, the certified error budget.
    simplify: mm, optional Douglas-Peucker tolerance s (0 ≤ s < tol); the steps then meet tol − s, the raw
    union is simplified by s (moving its boundary by at most s) and the dilation is bound + s, so containment
    still holds and `certified_error` = bound + s ≤ tol.
    steps_per_piece: each piece is the hull of its boundary chain at the angles of this
    many consecutive steps. Containment holds for any value; it trades time against
    overshoot (measured raw overshoot over the exact
    sweep: 1 → ~1e-8 mm, 2 (default) → ≤ 0.75·tol, 3 → up to ~2·tol; time roughly ∝ 1/steps_per_piece).
    Returns SweptRegion (see there). Follows the paper's swept-jaw construction (Fig. 11), made conservative.
    """
    outline = _validate_outline(outline)
    tol = _finite_float(tol, "tol")
    simplify = _finite_float(simplify, "simplify")
    if tol <= 0:
        raise ValueError(f"tol must be > 0 mm, got {tol}")
    if not 0 <= simplify < tol:
        raise ValueError(f"simplify must satisfy 0 <= simplify < tol ({tol} mm), got {simplify}")
    if isinstance(steps_per_piece, (bool, np.bool_)) or not isinstance(steps_per_piece, (int, np.integer)) \
            or steps_per_piece < 1:
        raise ValueError(f"steps_per_piece must be an integer >= 1, got {steps_per_piece!r}")
    segments, translations = tuple(segments), tuple(translations)
    if not segments and not translations:
        raise ValueError("swept_region needs at least one MotionSegment or Translation")
    for item in segments:
        if not isinstance(item, MotionSegment):
            raise ValueError(f"segments must hold MotionSegment items, got {type(item).__name__}")
    for item in translations:
        if not isinstance(item, Translation):
            raise ValueError(f"translations must hold Translation items, got {type(item).__name__}")

    sections, bound, n_poses = [], 0.0, 0
    for segment in segments:
        angles, accels, bounds = _adaptive_steps(outline, segment, tol - simplify)
        bound = max(bound, float(bounds.max()))
        n_poses += len(angles)
        sections.extend(_segment_sections(outline, segment, angles, accels, int(steps_per_piece)))
    for corridor in translations:
        rel = outline - corridor.pivot
        ends = _pose(rel[None], corridor.theta, np.array([[corridor.x_from], [corridor.x_to]]))
        sections.append(manifold3d.CrossSection.hull_points(ends.reshape(-1, 2)))
        n_poses += 2

    union = _tree_union(sections)
    raw = _to_shapely(union)
    certified = bound + simplify
    radius = certified + _GRID_ALLOWANCE
    if simplify > 0:
        base = shapely.simplify(raw, simplify, preserve_topology=True)
        dilated = shapely.buffer(base, radius, join_style="mitre", mitre_limit=_MITRE_LIMIT)
        outers = list(getattr(dilated, "geoms", [dilated]))
        outers = [np.asarray(g.exterior.coords)[:-1] for g in outers if not g.is_empty]
    else:
        # Clipper2's mitre offset contains the exact round offset (measured ≤ 7e-9 mm
        # outside, the grid rounding)
        outers, _ = _contours(union.offset(radius, manifold3d.JoinType.Miter, _MITRE_LIMIT))
    if len(outers) != 1:
        raise ValueError("the segments and translations do not form one connected motion (the swept region "
                         f"has {len(outers)} separate parts); pass a continuous motion")
    ring = _simplify_outward(outers[0], _OUTWARD_BUDGET * tol)
    polygon = Polygon(ring)  # a swept convex part is simply connected: filling holes is conservative
    if ring is not outers[0] and not polygon.is_valid:  # a filled notch crossed the boundary: do without
        polygon = Polygon(outers[0])
    # e.g. a ring pinched at a point: a tiny extra dilation repairs it conservatively
    if not polygon.is_valid:
        polygon = Polygon(shapely.buffer(polygon, 10 * _GRID_ALLOWANCE, join_style="mitre").exterior)
    return SweptRegion(polygon=polygon, certified_error=certified, n_poses=n_poses, raw=raw)


def _distance_to_convex(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Distance (mm) of points (..., 2) to a convex CCW polygon (n, 2); 0 inside."""
    start, edge = polygon, np.roll(polygon, -1, axis=0) - polygon
    offset = points[..., None, :] - start
    t = np.clip((offset * edge).sum(-1) / (edge * edge).sum(-1), 0.0, 1.0)
    distance = np.linalg.norm(offset - t[..., None] * edge, axis=-1).min(axis=-1)
    inside = ((edge[:, 0] * offset[..., 1] - edge[:, 1] * offset[..., 0]) >= 0).all(axis=-1)
    return np.where(inside, 0.0, distance)


def distance_to_sweep(points, outline, segment: MotionSegment, samples: int = 2000, refine: int = 40,
                      chunk: int = 64) -> np.ndarray:
    """Reference distance (mm) from jaw-frame points (m, 2) to the exact swept set of
    one segment (no step error).

    dist(p, sweep) = min over θ of dist(body_θ(p), outline), body_θ(p) = Rot(−θ)(p − (X(θ), 0)) + pivot: the
    point is followed in the body frame, the minimum taken on `samples` angles and refined by golden-section
    search (`refine` iterations) around the best one. Every evaluated angle gives a true distance to a pose,
    so the result is an upper bound of the exact distance (tight once the minimum is bracketed). For
    verification and benchmarks, not for the design loop: costs m × samples × n work. Returns (m,).
    """
    outline = _validate_outline(outline)
    points = _as_points(points, "points", "(m, 2)")
    grid = np.linspace(segment.theta0, segment.theta1, int(samples))

    def body(p, theta):
        cos, sin = np.cos(theta), np.sin(theta)
        x, z = p[..., 0] - _offsets(segment, np.atleast_1d(theta).ravel()).reshape(np.shape(theta)), p[..., 1]
        return np.stack([cos * x + sin * z, -sin * x + cos * z], axis=-1) + segment.pivot

    best_distance = np.empty(len(points))
    best_angle = np.empty(len(points))
    for i in range(0, len(points), chunk):
        block = points[i:i + chunk]
        d = _distance_to_convex(
            body(block[:, None, :], np.broadcast_to(grid, (len(block), len(grid)))), outline
        )
        k = d.argmin(axis=1)
        best_distance[i:i + chunk] = d[np.arange(len(block)), k]
        best_angle[i:i + chunk] = grid[k]
    h = grid[1] - grid[0] if len(grid) > 1 else 0.0
    lo = np.maximum(best_angle - h, segment.theta0)
    hi = np.minimum(best_angle + h, segment.theta1)
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(int(refine)):
        a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        fa, fb = _distance_to_convex(body(points, a), outline), _distance_to_convex(body(points, b), outline)
        left = fa < fb
        hi, lo = np.where(left, b, hi), np.where(left, lo, a)
    final = _distance_to_convex(body(points, 0.5 * (lo + hi)), outline)
    return np.minimum(best_distance, final)
