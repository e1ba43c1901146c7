"""Certified 2D swept region of a convex part moving relative to one jaw.

The part is a convex polygon (body frame, CCW, mm). Relative to a jaw, which only translates along X, the part
rotates by θ about its pivot vertex while the pivot slides on the table z = 0 to X(θ) (DESIGN.md "Frames";
paper Figs. 4, 10, 11):

    p_jaw(θ) = Rot(θ)·(q − pivot) + (X(θ), 0),      Rot(θ) = [[cos θ, −sin θ], [sin θ, cos θ]].

`swept_region` returns a polygon that provably contains every point the part ever occupies, and that is within
`certified_error` (≤ `tol`) of a union of pieces each lying within the true swept set up to second order in the
angle step. How (derivations in docs/sweep.md):

1. Angle steps are chosen per segment so that `step_bound` ≤ tol: every material point stays within that distance
   of the straight segment between its two end positions (rotation sagitta + interpolation error of X).
2. A point enters the part only through the part's *leading* boundary (where the boundary moves outward). For a
   rigid motion with instantaneous centre c, edge j is leading before the foot of c on it and trailing after.
   So the swept set of a step is the start pose plus the sweep of the leading boundary chains, and each chain's
   sweep lies (within the step bound) in the convex hull of the chain's two end positions. Hulls of whole poses
   would also be conservative but overshoot to FIRST order in the step wherever the sweep has a reflex corner,
   e.g. at the fixed tip the part slides along (measured: 50 µm at 80 poses for the lever, at the tip A).
3. The union of all pieces (manifold3d / Clipper2, pairwise tree) is dilated by the certified error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import manifold3d
import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

__all__ = [
    "MotionSegment",
    "Translation",
    "SweptRegion",
    "pose_points",
    "step_bound",
    "sweep_angles",
    "swept_region",
]

# Clipper2 inside manifold3d rounds coordinates to a 1e-8 grid (measured: ≤ 3.7e-9 mm per vertex, any
# magnitude). The dilation adds this allowance so that the rounding can never make the region undercut.
_GRID_ALLOWANCE = 2e-8  # mm
# Half-width of the diamond that replaces a degenerate (collinear) piece, so that Clipper keeps it.
_DEGENERATE_HALF_WIDTH = 4e-8  # mm
# Mitre joins with a limit ≥ 1 contain the exact (round) Minkowski offset and add at most one vertex a corner.
_MITRE_LIMIT = 2.0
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


@dataclass(frozen=True)
class MotionSegment:
    """One smooth piece of the part's motion relative to a jaw.

    On θ ∈ [theta0, theta1] (rad) the part turns about `pivot` ((2,) body coordinates, mm), which sits on the
    table at X = offset(θ) (mm, vectorised over a (m,) array of angles). `offset_accel_bound(a, b)` must return an
    upper bound of |X''(θ)| on [a, b] in mm/rad²; the certificate is only as good as this bound.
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
    """A straight corridor: the part at angle `theta` (rad) with its pivot moving on the table from X = `x_from`
    to X = `x_to` (mm) relative to the jaw (approach or release). For a convex part the swept set is exactly the
    convex hull of the two end poses."""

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

    polygon: conservative region (shapely Polygon, valid, hole-free, jaw frame, mm): it contains every point the
        part occupies during the motion, and contains `raw` dilated by `certified_error`.
    certified_error: mm; the largest distance by which `raw` may miss a swept point (step bound + simplification
        tolerance). The polygon overshoots the true swept set by about this much (plus a mitre-corner allowance).
    n_poses: number of distinct poses evaluated (angle grid points of all segments, two per translation).
    raw: union of the pieces before dilation (shapely Polygon or MultiPolygon).
    """

    polygon: Polygon
    certified_error: float
    n_poses: int
    raw: Polygon | MultiPolygon = field(repr=False)


def pose_points(outline, pivot, theta, X) -> np.ndarray:
    """Posed vertices p = Rot(θ)·(q − pivot) + (X, 0) in the jaw frame.

    outline: (n, 2) body points, mm. pivot: (2,) body point, mm. theta: (m,) or scalar rad. X: (m,) or scalar mm
    (broadcast against theta). Returns (m, n, 2) float64, mm (m = 1 for scalars).
    """
    points = _as_points(outline, "outline", "(n, 2)")
    pivot = _as_vector2(pivot, "pivot")
    theta, X = np.broadcast_arrays(np.atleast_1d(np.asarray(theta, np.float64)),
                                   np.atleast_1d(np.asarray(X, np.float64)))
    if theta.ndim != 1:
        raise ValueError(f"theta and X must be scalars or 1-D arrays, got shape {theta.shape}")
    return _pose(points - pivot, theta[:, None], X[:, None])


def _pose(rel: np.ndarray, theta: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Rot(theta)·rel + (X, 0); rel (..., 2) relative to the pivot, theta and X broadcast against rel[..., 0]."""
    cos, sin = np.cos(theta), np.sin(theta)
    x, z = np.broadcast_arrays(cos * rel[..., 0] - sin * rel[..., 1] + X, sin * rel[..., 0] + cos * rel[..., 1])
    return np.stack([x, z], axis=-1)


def step_bound(r_max, accel_bound, dtheta):
    """Certified bound (mm) on how far any material point, at an angle between the two ends of one step, can be
    from the straight segment joining its two end positions (hence from the hull of the two end poses):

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
        raise ValueError(f"offset_accel_bound({a}, {b}) must return a finite bound >= 0 (mm/rad^2), got {value}")
    return value


def sweep_angles(outline, segment: MotionSegment, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Adaptive angle grid of one segment such that every step's `step_bound` ≤ tol.

    An interval is bisected while the halves' own accel bounds save steps; each final interval is split into the
    fewest equal steps h ≤ sqrt(8·tol / (r_max + M)) (which satisfy the bound because 1 − cos x ≤ x²/2), M being
    the accel bound on that interval (valid on each of its steps).
    Returns (angles (k+1,) rad increasing from theta0 to theta1, bounds (k,) mm, each ≤ tol).
    """
    outline = _as_points(outline, "outline", "(n, 2)")
    tol = _finite_float(tol, "tol")
    if tol <= 0:
        raise ValueError(f"tol must be > 0 mm, got {tol}")
    angles, _, bounds = _adaptive_steps(outline, segment, tol)
    return angles, bounds


def _adaptive_steps(outline: np.ndarray, segment: MotionSegment, tol: float):
    """(angles (k+1,), accel bound per step (k,), step bound per step (k,)); see `sweep_angles`.

    An interval is split in two only when the halves' own accel bounds save steps (2 bound calls a split), so a
    nearly constant |X''| costs three calls whatever the number of steps.
    """
    radius = _radius(outline, segment.pivot)
    target = tol * (1.0 - 1e-12)  # keep rounding from pushing a step bound over tol

    def n_steps(a: float, b: float, accel: float) -> int:
        h = min(math.sqrt(8.0 * target / (radius + accel)) if radius + accel > 0 else _MAX_STEP, _MAX_STEP)
        return max(1, math.ceil((b - a) / h))

    edges, accels = [segment.theta0], []
    first = _accel(segment, segment.theta0, segment.theta1)
    stack = [(segment.theta0, segment.theta1, first, n_steps(segment.theta0, segment.theta1, first))]
    while stack:
        a, b, accel, n = stack.pop()
        if n > 1 and (b - a) > 64 * np.spacing(max(abs(a), abs(b))):
            mid = 0.5 * (a + b)
            accel_l, accel_r = _accel(segment, a, mid), _accel(segment, mid, b)
            n_l, n_r = n_steps(a, mid, accel_l), n_steps(mid, b, accel_r)
            if n_l + n_r <= n - max(1, n // 32):  # worth it: recurse, left half first so edges stay increasing
                stack.append((mid, b, accel_r, n_r))
                stack.append((a, mid, accel_l, n_l))
                continue
        edges.extend(np.linspace(a, b, n + 1)[1:])
        accels.extend([accel] * n)
    angles = np.asarray(edges)
    angles[-1] = segment.theta1
    bounds = step_bound(radius, np.asarray(accels), np.diff(angles))
    return angles, np.asarray(accels), np.atleast_1d(bounds)


def _offsets(segment: MotionSegment, angles: np.ndarray) -> np.ndarray:
    X = np.asarray(segment.offset(angles), dtype=np.float64)
    if X.shape != angles.shape or not np.isfinite(X).all():
        raise ValueError(f"MotionSegment.offset must map an angle array of shape {angles.shape} to finite X "
                         f"values of the same shape (mm), got shape {X.shape}")
    return X


def _leading_pieces(outline, segment, angles, accels):
    """Body points of every piece of one segment, posed at both ends of its step.

    Returns (points (N, 2) jaw frame mm, piece index (N,) sorted by step). Pieces: for each step, the leading
    boundary chains up to the foot of the step's estimated instantaneous centre, and "tails" covering the
    uncertainty of the foot position (from the accel bound), see docs/sweep.md.
    """
    rel = outline - segment.pivot
    edge = np.roll(rel, -1, axis=0) - rel
    length2 = (edge * edge).sum(axis=1)
    length = np.sqrt(length2)
    X = _offsets(segment, angles)
    theta_a, theta_b, dtheta = angles[:-1], angles[1:], np.diff(angles)
    slope = np.diff(X) / dtheta  # = X'(ξ) for some ξ in the step
    mid = 0.5 * (theta_a + theta_b)
    # Instantaneous centre in the body frame (relative to the pivot): R(θ)·u = (0, X') ⇒ u = X'·(sin θ, cos θ).
    centre = slope[:, None] * np.stack([np.sin(mid), np.cos(mid)], axis=-1)
    foot = ((centre[:, None, :] - rel) * edge).sum(axis=-1) / length2  # (k, n) parameter along each edge
    # |X'(φ) − slope| ≤ M·dθ and |u(φ) − u(mid)| ≤ dθ/2 bound how far the centre moves within the step.
    centre_drift = accels * dtheta + np.abs(slope) * dtheta / 2
    foot_hi = foot + centre_drift[:, None] / length

    in_chain = foot >= 0
    tau = np.clip(foot, 0.0, 1.0)
    link = in_chain & (foot >= 1) & np.roll(in_chain, -1, axis=1)
    start = in_chain & ~np.roll(link, 1, axis=1)
    cyclic = in_chain.any(axis=1) & ~start.any(axis=1)  # cannot happen for a rigid motion; stay safe
    if cyclic.any():
        start[cyclic, np.argmax(in_chain[cyclic], axis=1)] = True
    chain_id = np.cumsum(start, axis=1)
    n_chains = chain_id[:, -1]
    chain_id = np.where(chain_id == 0, n_chains[:, None], chain_id) - 1  # edges before the first start wrap
    tail_lo = np.where(in_chain, tau, 0.0)
    tail_hi = np.clip(foot_hi, 0.0, 1.0)
    tail = (foot_hi >= 0) & ~(in_chain & (tau >= 1)) & ((tail_hi > tail_lo) | ~in_chain)

    # Per step: chains first (ids 0..n_chains-1), then tails.
    n_tails = tail.sum(axis=1)
    per_step = n_chains + n_tails
    base = np.concatenate([[0], np.cumsum(per_step)[:-1]])
    steps, cols = np.nonzero(in_chain)
    chain_pieces = base[steps] + chain_id[steps, cols]
    chain_points = rel[cols] + tau[steps, cols, None] * edge[cols]
    s_steps, s_cols = np.nonzero(start)
    start_pieces = base[s_steps] + chain_id[s_steps, s_cols]
    t_steps, t_cols = np.nonzero(tail)
    tail_rank = np.cumsum(tail, axis=1)[t_steps, t_cols] - 1
    tail_pieces = base[t_steps] + n_chains[t_steps] + tail_rank
    tail_lo_points = rel[t_cols] + tail_lo[t_steps, t_cols, None] * edge[t_cols]
    tail_hi_points = rel[t_cols] + tail_hi[t_steps, t_cols, None] * edge[t_cols]

    body = np.concatenate([chain_points, rel[s_cols], tail_lo_points, tail_hi_points])
    step = np.concatenate([steps, s_steps, t_steps, t_steps])
    piece = np.concatenate([chain_pieces, start_pieces, tail_pieces, tail_pieces])
    posed = np.concatenate([_pose(body, theta_a[step], X[:-1][step]), _pose(body, theta_b[step], X[1:][step])])
    piece = np.concatenate([piece, piece])
    order = np.argsort(piece, kind="stable")
    return posed[order], piece[order], X


def _hull_sections(points: np.ndarray, piece: np.ndarray) -> list:
    """One manifold3d CrossSection (convex hull) per piece; degenerate (collinear) pieces become thin diamonds."""
    cuts = np.flatnonzero(np.diff(piece)) + 1
    sections = []
    diamond = _DEGENERATE_HALF_WIDTH * np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    for group in np.split(points, cuts):
        section = manifold3d.CrossSection.hull_points(group)
        if section.is_empty():
            section = manifold3d.CrossSection.hull_points((group[:, None, :] + diamond).reshape(-1, 2))
        sections.append(section)
    return sections


def _tree_union(sections: list):
    """Pairwise tree union (neighbours in motion order overlap most; measured far faster than batch_boolean)."""
    if not sections:
        return manifold3d.CrossSection()
    while len(sections) > 1:
        paired = [a + b for a, b in zip(sections[0::2], sections[1::2])]
        if len(sections) % 2:
            paired.append(sections[-1])
        sections = paired
    return sections[0]


def _contours(section) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(outer contours, holes) of a CrossSection; Clipper2 orients outers counter-clockwise, holes clockwise."""
    outers, holes = [], []
    for contour in section.to_polygons():
        contour = np.asarray(contour, dtype=np.float64)
        if len(contour) < 3:
            continue
        area2 = float(np.dot(contour[:, 0], np.roll(contour[:, 1], -1)) - np.dot(np.roll(contour[:, 0], -1),
                                                                                   contour[:, 1]))
        (outers if area2 > 0 else holes).append(contour)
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


def _validate_outline(outline) -> np.ndarray:
    points = _as_points(outline, "outline", "(n, 2)")
    if len(points) < 3:
        raise ValueError(f"outline needs at least 3 vertices, got {len(points)}")
    edge = np.roll(points, -1, axis=0) - points
    length = np.linalg.norm(edge, axis=1)
    scale = float(np.abs(points).max()) or 1.0
    if (length <= 1e-12 * scale).any():
        raise ValueError("outline has repeated consecutive vertices; remove them")
    turn = edge[:, 0] * np.roll(edge, -1, axis=0)[:, 1] - edge[:, 1] * np.roll(edge, -1, axis=0)[:, 0]
    area2 = float((points[:, 0] * np.roll(points[:, 1], -1) - np.roll(points[:, 0], -1) * points[:, 1]).sum())
    if area2 <= 0:
        raise ValueError("outline must be counter-clockwise with positive area (reverse the vertex order)")
    if (turn < -1e-9 * length * np.roll(length, -1)).any():
        raise ValueError("outline must be convex (pass its convex hull, counter-clockwise)")
    return points


def swept_region(outline, segments: Sequence[MotionSegment], translations: Sequence[Translation] = (),
                 tol: float = 1e-3, simplify: float = 0.0) -> SweptRegion:
    """Conservative region swept by a convex part over smooth motion segments and translation corridors.

    outline: (n, 2) body vertices, CCW, convex, mm. segments: MotionSegment items (pose continuity between them
    is not required). translations: Translation corridors (exact). tol: mm, the certified error budget.
    simplify: mm, optional Douglas-Peucker tolerance s (0 ≤ s < tol); the steps then meet tol − s, the raw union is
    simplified by s (moving its boundary by at most s) and the dilation is bound + s, so containment still holds
    and `certified_error` = bound + s ≤ tol.
    Returns SweptRegion (see there). Follows the paper's swept-jaw construction (Fig. 11), made conservative.
    """
    outline = _validate_outline(outline)
    tol = _finite_float(tol, "tol")
    simplify = _finite_float(simplify, "simplify")
    if tol <= 0:
        raise ValueError(f"tol must be > 0 mm, got {tol}")
    if not 0 <= simplify < tol:
        raise ValueError(f"simplify must satisfy 0 <= simplify < tol ({tol} mm), got {simplify}")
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
        points, piece, X = _leading_pieces(outline, segment, angles, accels)
        rel = outline - segment.pivot
        # The start pose is the seed of the sweep (docs/sweep.md); the end pose only helps robustness.
        sections.append(manifold3d.CrossSection([_pose(rel, angles[0], X[0])]))
        sections.extend(_hull_sections(points, piece))
        sections.append(manifold3d.CrossSection([_pose(rel, angles[-1], X[-1])]))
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
        # Clipper2's mitre offset contains the exact round offset (measured ≤ 7e-9 mm outside, the grid rounding)
        outers, _ = _contours(union.offset(radius, manifold3d.JoinType.Miter, _MITRE_LIMIT))
    if len(outers) != 1:
        raise ValueError("the segments and translations do not form one connected motion (the swept region "
                         f"has {len(outers)} separate parts); pass a continuous motion")
    polygon = Polygon(outers[0])  # a swept convex part is simply connected: filling holes is conservative
    if not polygon.is_valid:
        polygon = shapely.make_valid(polygon)
    return SweptRegion(polygon=polygon, certified_error=certified, n_poses=n_poses, raw=raw)

