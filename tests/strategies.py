"""Hypothesis strategies for random convex planar parts in jawgen's canonical frame, and a seeded sampler of
(theta, dA, dA') samples over their toppling range.

A part is drawn as follows (all lengths in mm):
1. a random convex polygon with 3-12 vertices (Valtr's algorithm: random x and y increments split into two
   chains, paired at random and sorted by angle), stretched by a random aspect ratio and scaled to a random
   size (diameter 1-200 mm);
2. near-degenerate vertices are merged away (turning angle below MIN_TURN rad, or an edge shorter than
   MIN_EDGE times the diameter) so that every vertex is a clear corner; parts left with < 3 vertices are
   rejected;
3. a random edge becomes the resting edge e1: the polygon is rotated so that it points along +X, and
   translated so that its left end v1 is at the origin (the polygon then lies above it);
4. the COM is drawn strictly inside the part, above the interior of e1 (x in 5-95 % of |e1|, z in 5-95 % of
   the part's height at that x), so the resting pose is stable;
5. mu_table and mu_tip are drawn from [0.05, 0.8].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

try:  # tests/ may or may not be a package
    from . import oracle
except ImportError:  # pragma: no cover - depends on pytest's import mode
    import oracle

MIN_TURN = 0.02     #: rad, smallest exterior (turning) angle kept at a vertex
MIN_EDGE = 0.01     #: smallest edge length kept, as a fraction of the part's diameter
MIN_REST = 0.05     #: smallest resting-edge length, as a fraction of the diameter
LANDING_GAP = 1e-6  #: rad, no theta sample this close to a landing (pivot change)


@dataclass(frozen=True)
class PartSpec:
    """A random part in the canonical frame: vertices (n, 2) CCW, v1 = (0, 0), v2 on +X; com (2,); mm."""

    vertices: np.ndarray
    com: np.ndarray
    mu_table: float
    mu_tip: float

    @property
    def size(self) -> float:
        return oracle.part_size(self.vertices)

    def as_dict(self) -> dict:
        """Plain-python description (for failure messages and reproducing a sample)."""
        return {"outline": self.vertices.tolist(), "com": self.com.tolist(),
                "mu_table": self.mu_table, "mu_tip": self.mu_tip}


def _valtr(xs, ys, x_chain, y_chain, perm) -> np.ndarray:
    """Valtr's random convex polygon from sorted coordinates; returns vertices CCW."""
    def increments(vals, chain):
        vals = sorted(vals)
        lo, hi = vals[0], vals[-1]
        out, last1, last2 = [], lo, lo
        for v, side in zip(vals[1:-1], chain, strict=True):
            if side:
                out.append(v - last1)
                last1 = v
            else:
                out.append(last2 - v)
                last2 = v
        out.append(hi - last1)
        out.append(last2 - hi)
        return out

    dx = increments(xs, x_chain)
    dy = increments(ys, y_chain)
    dy = [dy[i] for i in perm]
    vec = sorted(zip(dx, dy, strict=True), key=lambda p: math.atan2(p[1], p[0]))
    pts = np.cumsum(np.array(vec), axis=0)
    return pts


def _clean(v: np.ndarray) -> np.ndarray:
    """Drop vertices with a turning angle below MIN_TURN or edges shorter than MIN_EDGE * diameter,
    repeatedly."""
    v = np.asarray(v, dtype=float)
    changed = True
    while changed and len(v) >= 3:
        changed = False
        L = oracle.part_size(v)
        n = len(v)
        for k in range(n):
            p, q, r = v[k - 1], v[k], v[(k + 1) % n]
            e1, e2 = q - p, r - q
            turn = math.atan2(e1[0] * e2[1] - e1[1] * e2[0], e1 @ e2)
            if np.linalg.norm(e2) < MIN_EDGE * L or turn < MIN_TURN:
                v = np.delete(v, k, axis=0)
                changed = True
                break
    return v


def _top_at(v: np.ndarray, x: float) -> float:
    """Largest z of the polygon's boundary on the vertical line at x."""
    zs = []
    n = len(v)
    for k in range(n):
        a, b = v[k], v[(k + 1) % n]
        if min(a[0], b[0]) <= x <= max(a[0], b[0]) and a[0] != b[0]:
            zs.append(a[1] + (x - a[0]) / (b[0] - a[0]) * (b[1] - a[1]))
    return max(zs)


def rest_on_edge(v: np.ndarray, rest: int, size: float) -> np.ndarray | None:
    """The polygon v (n, 2), counter-clockwise, mm, turned to rest on its edge `rest` (mod n): that edge
    rotated onto +X with its left end at the origin. None when the edge is shorter than MIN_REST × size."""
    v = np.roll(v, -(rest % len(v)), axis=0)
    d = v[1] - v[0]
    if np.linalg.norm(d) < MIN_REST * size:
        return None
    ang = math.atan2(d[1], d[0])
    c, s = math.cos(-ang), math.sin(-ang)
    v = (v - v[0]) @ np.array([[c, -s], [s, c]]).T
    v[0] = 0.0
    v[1, 1] = 0.0
    return v


def build_convex_part(
    xs,
    ys,
    x_chain,
    y_chain,
    perm,
    aspect: float,
    size: float,
    rest: int,
    u: float,
    w: float,
    mu_table: float,
    mu_tip: float,
) -> PartSpec | None:
    """The part of the module doc from its random draws (n = len(xs) coordinates in [0, 1] for Valtr, chains
    of n - 2 booleans, a permutation of range(n), aspect, size (mm), the resting edge's index (mod the cleaned
    vertex count), u, w in (0, 1) placing the COM, frictions); None when the draws give no valid part
    (degenerate, fewer than 3 clear corners, a resting edge shorter than MIN_REST)."""
    v = _valtr(xs, ys, x_chain, y_chain, perm) * np.array([aspect, 1.0])
    if not (np.ptp(v[:, 0]) > 0 and np.ptp(v[:, 1]) > 0):
        return None
    v = _clean(v)
    if len(v) < 3:
        return None
    v = v * (size / oracle.part_size(v))

    v = rest_on_edge(v, rest, size)
    if v is None:
        return None
    x = u * v[1, 0]
    com = np.array([x, w * _top_at(v, x)])
    oracle.check_canonical(v, com)
    return PartSpec(vertices=v, com=com, mu_table=mu_table, mu_tip=mu_tip)


@st.composite
def convex_parts(draw, min_vertices: int = 3, max_vertices: int = 12) -> PartSpec:
    """A random convex part (see the module doc) with a stable resting pose on e1."""
    n = draw(st.integers(min_vertices, max_vertices))
    unit = st.floats(0.0, 1.0, allow_nan=False)
    xs = draw(st.lists(unit, min_size=n, max_size=n, unique=True))
    ys = draw(st.lists(unit, min_size=n, max_size=n, unique=True))
    x_chain = draw(st.lists(st.booleans(), min_size=n - 2, max_size=n - 2))
    y_chain = draw(st.lists(st.booleans(), min_size=n - 2, max_size=n - 2))
    perm = draw(st.permutations(range(n)))
    aspect = draw(st.floats(0.3, 3.0))
    size = draw(st.floats(1.0, 200.0))
    rest = draw(st.integers(0, n - 1))
    u = draw(st.floats(0.05, 0.95))
    w = draw(st.floats(0.05, 0.95))
    mu_table = draw(st.floats(0.05, 0.8))
    mu_tip = draw(st.floats(0.05, 0.8))
    spec = build_convex_part(xs, ys, x_chain, y_chain, perm, aspect, size, rest, u, w, mu_table, mu_tip)
    assume(spec is not None)
    return spec


def seeded_convex_part(rng: np.random.Generator, n: int, size: float, mu_table: float, mu_tip: float
                       ) -> PartSpec | None:
    """`build_convex_part` with its draws from a numpy Generator (for seeded benchmarks): n Valtr points,
    aspect
    0.5-2, COM at 20-80 % of the resting edge and of the height there; None as build_convex_part."""
    xs, ys = rng.random(n), rng.random(n)
    return build_convex_part(
        xs,
        ys,
        rng.random(n - 2) < 0.5,
        rng.random(n - 2) < 0.5,
        rng.permutation(n),
        float(rng.uniform(0.5, 2.0)),
        size,
        int(rng.integers(n)),
        float(rng.uniform(0.2, 0.8)),
        float(rng.uniform(0.2, 0.8)),
        mu_table,
        mu_tip,
    )


def _away_from_landings(theta: float, landings, gap: float = LANDING_GAP) -> bool:
    return all(abs(theta - t) > gap for t in landings)


def sample_poses(part: PartSpec, rng: np.random.Generator, n_rolling: int, n_settling: int,
                 above_top_fraction: float = 0.03):
    """Draw theta (rad) uniformly in the rolling phase (0, theta_t) and the settling phase (theta_t, theta_n),
    at least LANDING_GAP away from every landing, and for each theta heights dA, dA' (mm) uniform in
    (0, top(theta)); a small fraction of heights is put above the top (no contact).

    Returns a list of (phase, theta, dA, dA') with phase "rolling" or "settling"."""
    ang = oracle.toppling_angles(part.vertices, part.com)
    tt, tn = ang["theta_t"], ang["theta_n"]
    landings = ang["landings"] + [tn]
    out = []
    for phase, lo, hi, count in (("rolling", 0.0, tt, n_rolling), ("settling", tt, tn, n_settling)):
        got = 0
        while got < count:
            th = float(rng.uniform(lo, hi))
            if not (lo < th < hi) or not _away_from_landings(th, landings):
                continue
            top = oracle.pose(part.vertices, part.com, th).top
            h = []
            for _ in range(2):
                if rng.random() < above_top_fraction:
                    h.append(top * float(rng.uniform(1.001, 1.2)))
                else:
                    h.append(top * float(rng.uniform(0.0, 1.0)))
            out.append((phase, th, h[0], h[1]))
            got += 1
    return out
