"""Benchmark (jawgen issue 9, goal 1): certified 2D sweep + jaw cut against the obvious 3D approach.

2D (jawgen): `swept_region` (union of hulls of the leading boundary chains, dilated by the certified error),
extruded along Y and subtracted from a jaw block with manifold3d.
3D (baseline): manifold3d union of the convex hulls of consecutive posed prisms (the part extruded along Y), then
the same block difference. Both use the SAME poses (the 2D adaptive grid), so both have the same step bound; the 3D
union is not dilated (it may undercut by up to that bound; the 2D region cannot).

Cases: (a) the paper's lever (DESIGN.md outline, cm → mm, thickness 6 mm) turning 0 → 37° about v1, with the pivot
offset from tip A's contact kinematics at h = 20 mm on edge v2→v3; (b) a random 40-vertex convex part, same
kinematics on its right-side edge at 40 % of its height. Run: `python bench/bench_sweep.py [--quick]`.
The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time

import manifold3d
import numpy as np

from jawgen.grasp.sweep import MotionSegment, swept_region, sweep_angles, pose_points

LEVER_CM = [[0, 0], [4.1, 0], [5.61, 2.24], [3.6, 3.75], [1.02, 3.49], [-1.02, 0.77]]
THICKNESS = 6.0  # mm, along Y
TARGET = math.radians(37.0)


# ---------------------------------------------------------------------------------------------------------------
# Tip-contact kinematics and a rigorous |X''| bound (interval arithmetic)
# ---------------------------------------------------------------------------------------------------------------
def _cos_range(lo: float, hi: float) -> tuple[float, float]:
    """Exact range of cos on [lo, hi] (rad)."""
    values = [math.cos(lo), math.cos(hi)]
    k = math.ceil(lo / math.pi)
    while k * math.pi <= hi:
        values.append(1.0 if k % 2 == 0 else -1.0)
        k += 1
    return min(values), max(values)


def _imul(a, b):
    p = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    return min(p), max(p)


def _iadd(*terms):
    return sum(t[0] for t in terms), sum(t[1] for t in terms)


def _iscale(k: float, a):
    return (k * a[0], k * a[1]) if k >= 0 else (k * a[1], k * a[0])


def _isquare(a):
    lo, hi = a
    if lo <= 0 <= hi:
        return 0.0, max(lo * lo, hi * hi)
    return min(lo * lo, hi * hi), max(lo * lo, hi * hi)


class ContactOffset:
    """X(θ) = x_A(0) − x_A(θ): the pivot's offset in the jaw frame when tip A, fixed on the jaw at height h, stays
    on the line of edge v→w of the part (v its lower vertex) while the part turns by θ about `pivot`.

    x_A(θ) = Xv + (h − Zv)·cot φ, with (Xv, Zv) = Rot(θ)(v − pivot), φ = ψ + θ, ψ the edge direction at θ = 0.
    Differentiating twice (Xv' = −Zv, Zv' = Xv, cot' = −csc², csc² = 1 + cot²) gives, with C = cot φ,
        x_A'' = Xv (1 + 2C²) + C (2h − Zv) + 2 (h − Zv) C³,        X'' = −x_A''.
    `accel_bound(a, b)` bounds |X''| on [a, b] by interval arithmetic on that formula: Xv = ρ cos(θ + β) and
    Zv = ρ sin(θ + β) get their exact ranges, C is monotone on φ ∈ (0, π); the result is a true upper bound.
    """

    def __init__(self, outline_mm: np.ndarray, pivot: np.ndarray, v: int, w: int, height: float):
        self.rel_v = np.asarray(outline_mm[v] - pivot, dtype=np.float64)
        direction = outline_mm[w] - outline_mm[v]
        self.psi = math.atan2(direction[1], direction[0])
        self.h = float(height)
        self.rho = float(np.hypot(*self.rel_v))
        self.beta = math.atan2(self.rel_v[1], self.rel_v[0])
        self.x0 = float(self.contact_x(np.array([0.0]))[0])

    def contact_x(self, theta: np.ndarray) -> np.ndarray:
        theta = np.asarray(theta, dtype=np.float64)
        Xv = self.rho * np.cos(theta + self.beta)
        Zv = self.rho * np.sin(theta + self.beta)
        return Xv + (self.h - Zv) / np.tan(self.psi + theta)

    def __call__(self, theta: np.ndarray) -> np.ndarray:
        return self.x0 - self.contact_x(theta)

    def accel(self, theta: np.ndarray) -> np.ndarray:
        """X''(θ), mm/rad² (closed form above)."""
        theta = np.asarray(theta, dtype=np.float64)
        Xv = self.rho * np.cos(theta + self.beta)
        Zv = self.rho * np.sin(theta + self.beta)
        C = 1.0 / np.tan(self.psi + theta)
        return -(Xv * (1 + 2 * C * C) + C * (2 * self.h - Zv) + 2 * (self.h - Zv) * C**3)

    def accel_bound(self, a: float, b: float) -> float:
        if not 0.0 < self.psi + a < self.psi + b < math.pi:
            raise ValueError("edge direction leaves (0, pi): the contact line turns past vertical downwards")
        Xv = _iscale(self.rho, _cos_range(a + self.beta, b + self.beta))
        Zv = _iscale(self.rho, _cos_range(a + self.beta - math.pi / 2, b + self.beta - math.pi / 2))
        C = (1.0 / math.tan(self.psi + b), 1.0 / math.tan(self.psi + a))
        C2 = _isquare(C)
        C3 = (C[0] ** 3, C[1] ** 3)
        term1 = _imul(Xv, _iadd((1.0, 1.0), _iscale(2.0, C2)))
        term2 = _imul(C, _iadd((2 * self.h, 2 * self.h), _iscale(-1.0, Zv)))
        term3 = _iscale(2.0, _imul(_iadd((self.h, self.h), _iscale(-1.0, Zv)), C3))
        lo, hi = _iadd(term1, term2, term3)
        # no directed rounding in plain floats: widen by a relative 1e-9 to stay an upper bound
        return max(abs(lo), abs(hi)) * (1 + 1e-9) + 1e-12


def random_part(n_vertices: int = 40, seed: int = 7) -> np.ndarray:
    """A random convex n-gon, mm, CCW: points at sorted random angles on an ellipse (semi-axes 32 and 22 mm,
    turned by a random angle), re-posed so that its lowest edge lies on the table with its left end (the pivot
    v1) at the origin."""
    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, n_vertices))
    tilt = rng.uniform(0, np.pi)
    pts = np.stack([32 * np.cos(angles), 22 * np.sin(angles)], axis=-1)
    c, s = math.cos(tilt), math.sin(tilt)
    pts = pts @ np.array([[c, s], [-s, c]])
    edges = np.roll(pts, -1, axis=0) - pts
    # rest on the edge whose outward normal points most nearly down: turn that edge horizontal
    normal_angle = np.arctan2(-edges[:, 0], edges[:, 1])
    j = int(np.argmin(np.abs(((normal_angle + np.pi / 2) + np.pi) % (2 * np.pi) - np.pi)))
    phi = math.atan2(edges[j, 1], edges[j, 0])
    c, s = math.cos(-phi), math.sin(-phi)
    pts = pts @ np.array([[c, s], [-s, c]])
    pts = np.roll(pts, -j, axis=0)
    return pts - pts[0]


def right_side_edge(outline: np.ndarray, height: float) -> tuple[int, int]:
    """(v, w): the edge of the rising right chain (CCW from the pivot v1) that spans `height` at θ = 0."""
    z = outline[:, 1]
    for i in range(1, len(outline) - 1):
        if z[i] <= height <= z[i + 1]:
            return i, i + 1
    raise ValueError(f"no right-chain edge spans height {height}")
