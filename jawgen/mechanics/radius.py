"""Pivots and the radius function R(θ) (paper Section 4, the first curve of the constrained toppling graph).

The part turns counter-clockwise by θ ≥ 0.  Edge k (vertex k → vertex k+1, direction ψ_k at θ = 0) lies flat
on the table when ψ_k + θ ≡ 0 (mod 2π); the part then pivots about that edge's LEFT end until the next edge
lands.  So the pivots follow v1, vn, v(n-1), … and the landing angles are the cumulative exterior
angles at those vertices.

R(θ) is the height of the COM above the table; its local minima are the stable orientations (an edge on the
table with the COM above it), its local maxima the unstable ones (the COM straight above the pivot).
g(θ) = x_COM − x_C is the COM's horizontal offset from the pivot: g > 0 is the rolling phase (gravity resists
the turn), g < 0 settling.

All angles in radians, lengths in millimetres; vertex and edge indices are 0-based here
(1-based in files/reports).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import tol
from ..part import Geometry, PartError, edge_directions  # edge_directions: re-exported (__all__)

TWO_PI = 2.0 * np.pi

__all__ = ["rotate", "edge_directions", "landing_angles", "landings_from_directions", "pivot_index",
           "pivot_from_landings", "pivot_segments", "com_offset", "radius_function", "ToppleRange",
           "toppling_range", "resolve_target", "check_target_angle", "angle_digits"]


def rotate(points, theta):
    """Rotate points (..., 2) counter-clockwise by theta (broadcast over leading axes): returns (..., 2)."""
    points = np.asarray(points, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    x, z = points[..., 0], points[..., 1]
    return np.stack([c * x - s * z, s * x + c * z], axis=-1)


def landing_angles(vertices) -> tuple[np.ndarray, np.ndarray]:
    """The pivot sequence: (angles (n,), pivots (n,)).

    angles[j] is the rotation at which the j-th pivot takes over (angles[0] = 0), pivots[j] the vertex index:
    the part pivots about vertex pivots[j] for θ in [angles[j], angles[j+1]).  Edge k
    lands at θ = (−ψ_k) mod 2π.
    """
    return landings_from_directions(edge_directions(vertices))


def landings_from_directions(psi) -> tuple[np.ndarray, np.ndarray]:
    """`landing_angles` (angles (n,) rad, pivots (n,) vertex indices) from the edge directions ψ (n,) rad of
    `edge_directions`, for callers that already have ψ (heights.pose computes it once for the pivots and φ).
    Edge k lands at θ = (−ψ_k) mod 2π (paper Section 4, the pivots of R(θ))."""
    n = len(psi)
    order = np.mod(-np.arange(n), n)            # edges e1, en, e(n-1), ...: the order they land in
    angles = np.mod(-psi[order], TWO_PI)
    angles[0] = 0.0
    return angles, order                          # edge k lands with its left end, vertex k, as the new pivot


def pivot_index(vertices, thetas) -> np.ndarray:
    """Pivot vertex (m,) at each θ: the lowest vertex, the left-most
    on a tie (paper: C stays on the table)."""
    return pivot_from_landings(landing_angles(vertices), thetas)


def pivot_from_landings(landing, thetas) -> np.ndarray:
    """`pivot_index` (m,) vertex indices at each θ (m,) rad from `landing_angles`' (angles (n,), pivots (n,)):
    the pivot whose landing angle is the last one <= θ mod 2π."""
    angles, pivots = landing
    thetas = np.asarray(thetas, dtype=float)
    j = np.searchsorted(angles, np.mod(thetas, TWO_PI), side="right") - 1
    return pivots[np.clip(j, 0, len(pivots) - 1)]


def pivot_segments(vertices, theta_max: float):
    """[(theta0, theta1, pivot), ...] covering [0, theta_max], split where an edge lands."""
    angles, pivots = landing_angles(vertices)
    out = []
    for j, (a, p) in enumerate(zip(angles, pivots, strict=True)):
        b = angles[j + 1] if j + 1 < len(angles) else TWO_PI
        if a >= theta_max:
            break
        out.append((float(a), float(min(b, theta_max)), int(p)))
    return out


def com_offset(geometry: Geometry, thetas) -> np.ndarray:
    """g(θ) (m,): horizontal offset of the COM from the current pivot
    (mm); > 0 means gravity resists the turn."""
    thetas = np.asarray(thetas, dtype=float)
    piv = geometry.vertices[pivot_index(geometry.vertices, thetas)]
    return rotate(geometry.com - piv, thetas)[..., 0]


def radius_function(geometry: Geometry, thetas) -> np.ndarray:
    """R(θ) (m,): height of the COM above the table (mm)."""
    thetas = np.asarray(thetas, dtype=float)
    piv = geometry.vertices[pivot_index(geometry.vertices, thetas)]
    return rotate(geometry.com - piv, thetas)[..., 1]


@dataclass(frozen=True)
class ToppleRange:
    """The toppling range of a part, angles in radians.

    stable: rotations of the stable orientations (local minima of R) in [0, 2π) — 0 first;
    unstable: rotations where the COM is straight above the pivot (local maxima of R);
    theta_t: the first unstable angle (the rolling phase ends, settling begins);
    theta_n: the first stable orientation after theta_t (where toppling would come to rest);
    landings: every landing angle up to theta_n with the new pivot (vertex index), in order.
    """

    stable: tuple
    unstable: tuple
    theta_t: float
    theta_n: float
    landings: tuple


def toppling_range(geometry: Geometry) -> ToppleRange:
    """Stable and unstable orientations and θt, θn from the piecewise-sinusoidal R(θ) (exact, no sampling)."""
    v, com = geometry.vertices, geometry.com
    angles, pivots = landing_angles(v)
    n = len(v)
    stable, unstable = [], []
    for j in range(n):
        a = angles[j]
        b = angles[j + 1] if j + 1 < n else TWO_PI
        rel = com - v[pivots[j]]
        # g(θ) = |rel| cos(arg(rel) + θ) on this segment: it is > 0 at the start of the segment
        # iff the COM is right of the new pivot; the landing is a local minimum of R if the COM was left of
        # the previous pivot (g_prev < 0).
        g_start = rotate(rel, a)[0]
        if j == 0:
            prev_rel = com - v[pivots[-1]]
            g_prev = rotate(prev_rel, TWO_PI)[0]
        else:
            g_prev = rotate(com - v[pivots[j - 1]], a)[0]
        if g_start > 0 and g_prev < 0:
            stable.append(float(a))
        # unstable: arg(rel) + θ = π/2 (mod 2π) inside (a, b)
        t = np.mod(np.pi / 2 - np.arctan2(rel[1], rel[0]), TWO_PI)
        if a < t < b:
            unstable.append(float(t))
    if not stable or stable[0] != 0.0:
        raise PartError("outline", "the resting pose is not stable (the COM is not above the resting edge)")
    theta_t = unstable[0] if unstable else TWO_PI
    later = [s for s in stable if s > theta_t]
    theta_n = later[0] if later else TWO_PI
    landings = tuple((float(a), int(p)) for a, p in zip(angles, pivots, strict=True) if 0 < a <= theta_n)
    return ToppleRange(tuple(stable), tuple(unstable), float(theta_t), float(theta_n), landings)


def resolve_target(geometry: Geometry, rng: ToppleRange | None = None) -> float:
    """θd in radians: the target angle, or the landing angle of `target_edge`; checked against (0, θn].

    Raises PartError("target_angle" / "target_edge") naming the reachable range when the target cannot be
    reached by toppling from the resting pose (the paper considers one stable orientation to the next).
    """
    rng = rng or toppling_range(geometry)
    if geometry.target_edge is not None:
        k = geometry.target_edge - 1
        theta = float(np.mod(-edge_directions(geometry.vertices)[k], TWO_PI))
        if not (0 < theta <= rng.theta_n + tol.target_slack):
            lands = np.mod(-edge_directions(geometry.vertices), TWO_PI)
            reachable = rng.theta_n + tol.target_slack
            on_way = [(float(a), j + 1) for j, a in enumerate(lands) if 0 < a <= reachable]
            nxt = ", ".join(f"e{j} at {np.degrees(a):.2f}°" for a, j in sorted(on_way))
            message = (f"edge {k + 1} lands at {np.degrees(theta):.2f}°, beyond the next stable orientation "
                       f"θn = {np.degrees(rng.theta_n):.2f}°; the edges that land on the way are {nxt} "
                       f"(the last is where the part comes to rest): choose one of them")
            raise PartError("target_edge", message)
        return theta
    return check_target_angle(geometry.target_angle, rng, geometry.mirrored)


def angle_digits(theta_deg: float, theta_n_deg: float) -> int:
    """Decimals (3 to 12) to print a target θ beyond θn (both in degrees) with: the fewest at which θ and θn
    print differently and θn's print is itself a target that reaches (at most `tol.target_snap_deg` beyond
    θn), so that a refusal never reads "36.163° is beyond θn = 36.163°" and its bound can be copied."""
    for digits in range(3, 13):
        shown = round(theta_n_deg, digits)
        if f"{theta_deg:.{digits}f}" != f"{theta_n_deg:.{digits}f}" \
                and shown <= theta_n_deg + tol.target_snap_deg:
            return digits
    return 12


def check_target_angle(theta: float, rng: ToppleRange, mirrored: bool = False) -> float:
    """θd in radians for a target of `theta` rad (> 0, canonical frame): `theta` when 0 < θ <= θn, θn itself
    when θ lies within `tol.target_snap_deg` beyond θn (a rounded print of θn).

    Raises PartError("target_angle") naming θn and the reachable range (printed with `angle_digits`, signed as
    the file's angle when `mirrored`) when the part would come to rest at θn first (paper: one stable
    orientation to the next).
    """
    theta = float(theta)
    if rng.theta_n < theta <= rng.theta_n + np.radians(tol.target_snap_deg):
        return float(rng.theta_n)
    if not (0 < theta <= rng.theta_n + tol.target_slack):
        sign = "-" if mirrored else ""
        t_deg, n_deg = float(np.degrees(theta)), float(np.degrees(rng.theta_n))
        d = angle_digits(t_deg, n_deg)
        message = (f"{sign}{t_deg:.{d}f}° is beyond the next stable orientation "
                   f"θn = {sign}{n_deg:.{d}f}° (the part would come to rest there first); "
                   f"choose 0 < |target_angle| <= {n_deg:.{d}f}")
        raise PartError("target_angle", message)
    return theta
