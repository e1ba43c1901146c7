"""Designs that survive the real world: the toppling verdict and form closure under uncertainty (jawgen issue 8.1).

A design (tip heights dA, dA', dB, dB') is checked on the nominal part AND on every part the part file admits:

* friction: µ_table anywhere in `mu_table_range`, and µ at tip A and at tip A' anywhere in `mu_tip_range`;
* vertices: each vertex anywhere in the disc of radius ε about its nominal position (the paper's ε, Section 3);
* centre of mass: anywhere in the disc of radius `com_uncertainty` about its nominal position.

What is exact and what is sampled (derivations in docs/robustness.md):

**Friction — the corner theorem.**  At one θ the rolling mode is force-consistent iff
    a·(N_A + µ_A·S_A) + c·(N_C + µ_b·S_C) + a'·(N_A' + µ_A'·S_A') + w·G = 0,   a > 0, w > 0, c, a' >= 0,
with N the normal and S the friction wrench of each contact (friction sense fixed by the kinematics, not by µ).  Put
q_A = µ_A·a: the solutions (a, q_A, c, a', w) form a convex cone and µ_A = q_A / a, so for fixed other parameters the
feasible µ_A form an INTERVAL (the same for µ_b with q = µ_b·c, and for µ_A' with q = µ_A'·a'; where A' sticks its force
is anywhere in the cone and the feasible µ_A' form a half-line [µ_min, ∞)).  A set that is an interval along every
axis-parallel line of a box and contains the box's 2^k corners contains the whole box (edges, then faces, then the
interior).  So in the rolling phase (g > 0: the verdict there is "rolls", plus µ-free geometry) the 8 corners of
(µ_b, µ_A, µ_A') decide the verdict for the whole friction box EXACTLY.  It is not monotone: higher µ_b raises the
corner T1 = (g, −g/µ_b) of the paper's triangle (harder) but moves T0 along the A' line (easier for the usual signs),
so either end of a range can be the one that fails — both ends are checked.

With ONE tip coefficient for both tips ("shared", the part file's reading) the diagonal µ_A = µ_A' is a subset of the
box: if the 8 independent corners pass, it is certified; if only an off-diagonal corner (µ_A ≠ µ_A') fails, the shared
µ_tip is sampled densely (`n_mu_tip` values × both µ_b ends), because µ_tip = q_A/a = q_A'/a' is not a convex condition.

**COM — exact per θ.**  Gravity is vertical, so the COM enters only through g(θ) = x_COM − x_C in the current pose; as
the COM ranges over a disc of radius r, g(θ) ranges over [g0 − r, g0 + r] at every θ, and the rolling condition is
again an interval in g (q = w·g).  ∀COM ∀θ = ∀θ ∀g, so checking g0 ± r at every θ is exact in the rolling phase.

**Settling (g <= 0 for some COM in the disc).**  There the verdict mixes "C and A' hold" (a half-line in µ_A'), "rolls"
and "may jam" with negations, which is not convex: those θ are checked on a grid (`n_grid` per friction axis × `n_com`
COM offsets), and the result is marked not certified.

**Vertices — sampled.**  The outline enters non-linearly (contacts, edges, landings): `vertex_perturbations` moves each
vertex by ε along ±(outward bisector) and ±(tangent), all vertices out, all in, and `n_random` seeded random moves of
every vertex to a random point of its ε-circle.  A perturbed part rests on its (perturbed) edge e1 and is re-expressed
in the canonical frame (`perturbed_geometry`); each is checked at all friction corners and COM extremes.

Lengths in mm and angles in radians on a Geometry; with a Part the API takes and returns the part's units and degrees.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from itertools import product

import numpy as np

from ..part import Geometry, Part, convex_hull_ccw
from . import toppling
from .heights import disc_contact, pose
from .jamming import jamming_height
from .radius import resolve_target, rotate
from .rolling import (EdgeWindows, contact_force_direction, driven_window, edge_windows, solve_balance, unit,
                      wrench)


__all__ = ["TIP_FRICTION", "ROBUST_CRITERIA", "Sample", "Failure", "RobustVerdict", "RobustClosure", "statics",
           "perturbed_geometry", "vertex_perturbations", "robust_verdict", "robust_closure", "robustness_report"]

#: how the tip friction range applies: one coefficient for both tips, or each tip on its own
TIP_FRICTION = ("shared", "independent")

#: criteria a robust verdict's failures name: the toppling criteria, liftoff while settling (pushing.liftoff_check)
#: and "outline" (a perturbed outline that cannot rest on e1)
ROBUST_CRITERIA = toppling.CRITERIA + ("liftoff", "outline")


# ------------------------------------------------------------------------------------------------------------------
# statics with a friction coefficient per contact and a COM offset, vectorised over any leading axes

def _nonneg(x, strict_first=False):
    tol = 1e-12 * np.nanmax(np.abs(x), axis=-1, initial=1.0)
    ok = np.all(x >= -tol[..., None], axis=-1) & np.all(np.isfinite(x), axis=-1)
    if strict_first:
        ok &= x[..., 0] > tol
    return ok


def statics(point_A, normal_A, point_P, normal_P, g, alpha_b, alpha_A, alpha_P, stick_tol) -> dict:
    """The force predicates at given A and A' contacts (points relative to C, outward normals, (..., 2)) with the COM
    at horizontal offset g (...) from C and friction half-angles alpha_b (table), alpha_A, alpha_P (tips A, A'), all
    broadcast together.  Weight 1.  Returns bool arrays

    rolls  — the driven mode balances: a > 0, c >= 0, a' >= 0 with A and A' on the cone edges their slip picks
             (A' anywhere in its cone where it sticks, |x'| <= stick_tol) and the table force on its left edge;
    holds  — C (left edge) and A' (anywhere in its cone) balance gravity alone;
    jam_possible — C, A' (cone) and a braking A (a > 0, its sliding edge) balance gravity;
    lift   — the tips push (a > 0, a' >= 0 in the driven mode) but only with a NEGATIVE normal force at C: the tips
             would lift the part off the table (see pushing.liftoff_check);
    and `normal_C` (float, NaN where the tips do not push): the largest normal force at C, per unit weight, over the
    driven-mode balances with a > 0, a' >= 0.
    With alpha_A = alpha_P and g = x_COM this is rolling.contact_statics.
    """
    alpha_b = np.asarray(alpha_b, float)
    W_A = wrench(point_A, contact_force_direction(point_A, normal_A, alpha_A))
    inward = np.arctan2(-normal_P[..., 1], -normal_P[..., 0])
    W_l = wrench(point_P, unit(inward + alpha_P))
    W_r = wrench(point_P, unit(inward - alpha_P))
    W_C = wrench(np.zeros(2), np.stack([-np.sin(alpha_b), np.cos(alpha_b)], axis=-1))
    g = np.asarray(g, float)
    shape = np.broadcast_shapes(W_A.shape, W_l.shape, W_C.shape, g.shape + (3,))
    W_A, W_l, W_r, W_C = (np.broadcast_to(w, shape) for w in (W_A, W_l, W_r, W_C))
    com = np.zeros(shape[:-1] + (2,))
    com[..., 0] = np.broadcast_to(g, shape[:-1])
    x_l = solve_balance(W_A, W_C, W_l, com)
    x_r = solve_balance(W_A, W_C, W_r, com)
    x_cone = solve_balance(W_A, W_l, W_r, com)
    x_hold = solve_balance(W_C, W_l, W_r, com)
    with_l, with_r, cone = _nonneg(x_l, True), _nonneg(x_r, True), _nonneg(x_cone, True)
    holds = _nonneg(x_hold)
    xp = np.broadcast_to(point_P[..., 0], shape[:-1])
    left, right = xp < -stick_tol, xp > stick_tol
    rolls = np.where(left, with_l, np.where(right, with_r, with_l | with_r | cone))

    def pushing(x):          # a > 0 and a' >= 0 (c free): the tips push in the driven mode
        tol = 1e-12 * np.nanmax(np.abs(x), axis=-1, initial=1.0)
        return np.isfinite(x).all(-1) & (x[..., 0] > tol) & (x[..., 2] >= -tol)

    cb = np.cos(alpha_b)
    c_l = np.where(pushing(x_l), x_l[..., 1] * cb, -np.inf)
    c_r = np.where(pushing(x_r), x_r[..., 1] * cb, -np.inf)
    c_cone = np.where(cone, 0.0, -np.inf)                     # A' cone only: c = 0
    c_best = np.where(left, c_l, np.where(right, c_r, np.maximum.reduce([c_l, c_r, c_cone])))
    push = np.isfinite(c_best)
    scale = 1e-12 * np.maximum(1.0, np.abs(np.where(push, c_best, 0.0)))
    lift = push & (c_best < -scale)
    return {"rolls": rolls, "holds": holds, "jam_possible": with_l | with_r | cone, "lift": lift,
            "normal_C": np.where(push, c_best, np.nan)}


def _edge_windows(start, phi, length, ap_point, ap_phi, com, alpha_A, alpha_P, alpha_b) -> EdgeWindows:
    """rolling.edge_windows with a friction half-angle per contact (A, A', table), all broadcast."""
    return edge_windows(start, phi, length, ap_point, ap_phi, com, alpha_A, alpha_b, alpha_prime=alpha_P)


# ------------------------------------------------------------------------------------------------------------------
# perturbed parts

def perturbed_geometry(geometry: Geometry, delta=None, com_offset=None) -> Geometry:
    """The part with its vertices moved by `delta` (n, 2) and its COM by `com_offset` (2,) (mm, body frame), resting on
    its perturbed edge e1 = v1→v2 and re-expressed in the canonical frame (v1 at the origin, v2 on +X).

    A vertex moved inside the hull of the others drops out (the part's outline is its convex hull).  Raises ValueError
    when the perturbed part cannot rest on e1 (e1 is no longer a hull edge, or the COM is not above it).
    """
    v = np.asarray(geometry.vertices, float) + (0.0 if delta is None else np.asarray(delta, float))
    com = np.asarray(geometry.com, float) + (0.0 if com_offset is None else np.asarray(com_offset, float))
    d = v[1] - v[0]
    ang = float(np.arctan2(d[1], d[0]))
    v = rotate(v - v[0], -ang)
    com = rotate(com - (geometry.vertices[0] + (0.0 if delta is None else np.asarray(delta, float)[0])), -ang)
    span = float(np.max(np.ptp(v, axis=0)))
    v[0] = 0.0
    v[1, 1] = 0.0
    nxt, prv = np.roll(v, -1, axis=0), np.roll(v, 1, axis=0)
    turn = (v[:, 0] - prv[:, 0]) * (nxt[:, 1] - v[:, 1]) - (v[:, 1] - prv[:, 1]) * (nxt[:, 0] - v[:, 0])
    if np.any(turn <= 1e-12 * span * span):
        hull = convex_hull_ccw(v, 1e-9 * span)
        i0 = np.flatnonzero(np.all(np.abs(hull) <= 1e-9 * span, axis=1))
        if i0.size == 0:
            raise ValueError("the perturbed outline has no vertex v1 (it moved inside the hull)")
        hull = np.roll(hull, -int(i0[0]), axis=0)
        if abs(hull[1, 1]) > 1e-9 * span or hull[1, 0] <= 0:
            raise ValueError("the perturbed outline does not rest on e1 (v2 moved inside the hull)")
        hull[0] = 0.0
        hull[1, 1] = 0.0
        v = hull
    if np.min(v[:, 1]) < -1e-9 * span:
        raise ValueError("the perturbed outline does not rest on e1")
    if not (0.0 < com[0] < v[1, 0]):
        raise ValueError("the perturbed part is not stable on e1 (the COM is not above it)")
    return dataclasses.replace(geometry, vertices=v, com=com)


def vertex_perturbations(geometry: Geometry, epsilon: float, n_random: int = 24, seed: int = 0) -> list:
    """The sampled vertex moves [(label, delta (n, 2) mm), ...], each vertex within ε of its nominal position:
    each vertex alone by ε along its outward bisector ("out"), inward ("in"), and along the tangent either way
    ("ccw", "cw"); all vertices out, all in; `n_random` moves of every vertex to a uniform random point of its
    ε-circle (numpy default_rng(seed)).  Empty when ε = 0."""
    if epsilon <= 0:
        return []
    v = np.asarray(geometry.vertices, float)
    n = len(v)
    e_in = v - np.roll(v, 1, axis=0)
    e_out = np.roll(v, -1, axis=0) - v
    out_in = np.stack([e_in[:, 1], -e_in[:, 0]], axis=-1) / np.linalg.norm(e_in, axis=1)[:, None]
    out_out = np.stack([e_out[:, 1], -e_out[:, 0]], axis=-1) / np.linalg.norm(e_out, axis=1)[:, None]
    b = out_in + out_out
    b /= np.linalg.norm(b, axis=1)[:, None]
    t = np.stack([-b[:, 1], b[:, 0]], axis=-1)                   # counter-clockwise along the outline
    moves = []
    for k in range(n):
        for name, d in (("out", b[k]), ("in", -b[k]), ("ccw", t[k]), ("cw", -t[k])):
            delta = np.zeros((n, 2))
            delta[k] = epsilon * d
            moves.append((f"v{k + 1} {name}", delta))
    moves.append(("all out", epsilon * b))
    moves.append(("all in", -epsilon * b))
    rng = np.random.default_rng(seed)
    for j in range(n_random):
        a = rng.uniform(0.0, 2 * np.pi, n)
        moves.append((f"random {j + 1}", epsilon * np.stack([np.cos(a), np.sin(a)], axis=-1)))
    return moves


# ------------------------------------------------------------------------------------------------------------------
# the robust toppling verdict

@dataclass(frozen=True)
class Sample:
    """One point of the uncertainty set: friction coefficients, the COM offset along g (mm, applied at every θ in the
    direction that moves the COM horizontally: the per-θ extreme of the COM disc) and the vertex perturbation."""

    mu_table: float
    mu_A: float
    mu_A_prime: float
    com_shift: float = 0.0
    vertices: str = "nominal"

    def describe(self, fmt=None, ranges=None) -> str:
        fmt = fmt or (lambda v: f"{v:.3g} mm")

        def tag(v, rng):
            if rng is None or rng[0] == rng[1]:
                return f"{v:.4g}"
            return f"{v:.4g} ({'low' if np.isclose(v, rng[0]) else 'high' if np.isclose(v, rng[1]) else 'mid'})"

        rb, rt = (ranges or (None, None))
        mu = (f"µ_table {tag(self.mu_table, rb)}, µ_tip {tag(self.mu_A, rt)}" if self.mu_A == self.mu_A_prime else
              f"µ_table {tag(self.mu_table, rb)}, µ at A {tag(self.mu_A, rt)}, µ at A' {tag(self.mu_A_prime, rt)}")
        com = "" if self.com_shift == 0 else (f", COM {fmt(abs(self.com_shift))} "
                                              f"{'right' if self.com_shift > 0 else 'left'} of nominal")
        vx = "" if self.vertices == "nominal" else f", vertices: {self.vertices}"
        return mu + com + vx

    def to_dict(self, scale=1.0) -> dict:
        return {"mu_table": float(self.mu_table), "mu_A": float(self.mu_A), "mu_A_prime": float(self.mu_A_prime),
                "com_shift": float(self.com_shift / scale), "vertices": self.vertices}


@dataclass(frozen=True)
class Failure:
    """One sample that fails: the criterion, the first angle (deg) and edge (1-based, of A; None for µ-free or
    outline failures), the sample, a message, and the violated margin if there is one (mm)."""

    criterion: str
    angle_deg: float | None
    edge: int | None
    sample: Sample
    message: str


@dataclass(frozen=True)
class RobustVerdict:
    """Does the toppling verdict hold over the whole uncertainty set?

    robust: every checked sample passes (and the nominal verdict);  certified: no friction or COM sampling was needed —
    on every outline the corner theorem decided (rolling phase, independent-tip corners all passing or a diagonal corner
    failing); the vertex moves are always sampled;  worst_margins: criterion →
    smallest margin over all samples (lengths in the caller's units; closing per radian), worst_samples: which sample
    gave it;  first_failure: the failing sample whose failure comes earliest in θ;  failures: one per failing sample
    (earliest first);  checked: counts;  nominal: the nominal toppling.Verdict.
    """

    robust: bool
    certified: bool
    worst_margins: dict
    worst_samples: dict
    first_failure: Failure | None
    failures: tuple
    checked: dict
    nominal: toppling.Verdict
    message: str


@dataclass(frozen=True, eq=False)
class _Base:
    """The µ- and COM-independent part of the verdict for one outline: contacts, windows' geometry, µ-free failures."""

    thetas: np.ndarray
    g: np.ndarray
    found: np.ndarray
    pA: np.ndarray
    nA: np.ndarray
    pP: np.ndarray
    nP: np.ndarray
    h: np.ndarray
    start: np.ndarray
    phi: np.ndarray
    length: np.ndarray
    z_top: np.ndarray
    ap_phi: np.ndarray
    on_edge: np.ndarray
    edge_A: np.ndarray
    fixed_fails: dict
    closing: float | None
    contact: float | None
    size: float

    def take(self, mask) -> "_Base":
        kw = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray) and v.shape[:1] == self.thetas.shape:
                v = v[mask]
            elif f.name == "fixed_fails":
                v = {k: a[mask] for k, a in v.items()}
            kw[f.name] = v
        return _Base(**kw)


def _base(geometry: Geometry, thetas, d_A, d_A_prime, tip_radius) -> _Base:
    st = toppling.evaluate(geometry, thetas, d_A, d_A_prime, tip_radius=tip_radius)
    p = pose(geometry, st.thetas)
    size = geometry.size
    found = st.found_A & st.found_A_prime
    pA = np.where(found[:, None], st.point_A, np.array([size, d_A]))
    nA = np.where(found[:, None], st.normal_A, np.array([1.0, 0.0]))
    pP = np.where(found[:, None], st.point_A_prime, np.array([-size, d_A_prime]))
    nP = np.where(found[:, None], st.normal_A_prime, np.array([-1.0, 0.0]))
    k = np.maximum(st.edge_A, 0)
    rows = np.arange(len(k))
    lengths = np.linalg.norm(np.roll(geometry.vertices, -1, axis=0) - geometry.vertices, axis=1)
    fails = st.failures()
    fixed = {c: fails[c] for c in ("contact", "constraint", "pivot_slip", "closing")}
    c = -st.ds_dtheta
    h = st.point_A[:, 1]
    return _Base(
        thetas=st.thetas, g=p.g, found=found, pA=pA, nA=nA, pP=pP, nP=nP, h=h,
        start=p.vertices[rows, k], phi=p.phi[rows, k], length=lengths[k],
        z_top=p.heights[rows, (k + 1) % geometry.n], ap_phi=np.arctan2(nP[:, 0], -nP[:, 1]),
        on_edge=(st.edge_A >= 0) & found, edge_A=st.edge_A, fixed_fails=fixed,
        closing=float(np.nanmin(c)) if np.isfinite(c).any() else None,
        contact=float(np.nanmin(st.top - h)) if np.isfinite(h).any() else None, size=size)


def _criteria(b: _Base, mu_b, mu_A, mu_P, dg):
    """Failures (S, m) per criterion and margins (S,) for samples (S,) of friction and COM offset on one outline."""
    ab, aA, aP = (np.arctan(np.asarray(x, float))[:, None] for x in (mu_b, mu_A, mu_P))
    g = b.g[None, :] + np.asarray(dg, float)[:, None]                                   # (S, m)
    stick = 1e-9 * b.size
    s = statics(b.pA, b.nA, b.pP, b.nP, g, ab, aA, aP, stick)
    found = b.found[None, :]
    driven = (g > 0) | s["holds"]
    fails = {c: np.broadcast_to(f[None, :], g.shape) for c, f in b.fixed_fails.items()}
    fails["rolling"] = found & driven & ~(found & s["rolls"])
    fails["jamming"] = found & ~driven & s["jam_possible"] & ~s["holds"]
    fails["liftoff"] = found & ~driven & s["lift"]
    # windows on A's edge (contact heights) for the margins
    com = np.zeros(g.shape + (1, 2))
    com[..., 0, 0] = g
    win = _edge_windows(b.start[:, None], b.phi[:, None], b.length[:, None], b.pP[:, None], b.ap_phi[:, None], com,
                        aA[..., None], aP[..., None], ab[..., None])
    lo, hi = driven_window(win, b.pP[:, 0][:, None], stick)
    lo, hi = lo[..., 0, :], hi[..., 0, :]                                              # (S, m, 2)
    valid = lo <= hi
    nan = np.where(b.on_edge, 1.0, np.nan)
    r_lo = np.where(valid.any(-1), np.min(np.where(valid, lo, np.inf), -1), np.nan) * nan
    r_hi = np.where(valid.any(-1), np.max(np.where(valid, hi, -np.inf), -1), np.nan) * nan
    jam_top = jamming_height(win)[..., 0] * nan
    tol = 1e-9 * b.size
    h = b.h[None, :]
    edge_low = b.start[:, 1][None, :]

    def low(x):
        with np.errstate(all="ignore"):
            return np.where(np.isfinite(x).any(-1), np.nanmin(np.where(np.isfinite(x), x, np.inf), -1), np.nan)

    margins = {
        "rolling": low(np.where(driven & (r_lo > edge_low + tol), h - r_lo, np.nan)),
        "rolling_top": low(np.where(driven & (r_hi < b.z_top[None, :] - tol), r_hi - h, np.nan)),
        "jamming": low(np.where(~driven & np.isfinite(jam_top), h - jam_top, np.nan)),
        "liftoff": low(np.where(~driven, s["normal_C"], np.nan)),
    }
    return fails, margins


def _first(fails, thetas):
    """Per sample: (criterion, index of the first failing θ) or None."""
    S = next(iter(fails.values())).shape[0]
    out = []
    for i in range(S):
        best = None
        for c in toppling.CRITERIA + ("liftoff",):
            f = fails.get(c)
            if f is None or not f[i].any():
                continue
            j = int(np.argmax(f[i]))
            if best is None or j < best[1]:
                best = (c, j)
        out.append(best)
    return out


_WHY = {
    "rolling": "the driven (rolling) mode is not force-consistent: A cannot roll the part (C would lift, or the part "
               "slide back)",
    "jamming": "the part may jam on tip A while settling",
    "liftoff": "the tips would lift the part off the table while it settles (the normal force at C would be negative)",
    "contact": "tip A passes over the part",
    "constraint": "tip A' loses the part",
    "pivot_slip": "the pivot would slide left relative to the left jaw",
    "closing": "closing the jaws would turn the part backwards",
}


def _resolve(part_or_geometry, d_A, d_A_prime, theta_d, tip_radius):
    """(geometry, dA, dA', θd, r (mm, rad), scale, fmt, sign) from the API-edge arguments."""
    if isinstance(part_or_geometry, Part):
        part = part_or_geometry
        g, sc = part.geometry, part.scale
        td = resolve_target(g) if theta_d is None else abs(np.radians(float(theta_d)))
        r = part.gripper.tip_radius if tip_radius is None else tip_radius * sc
        fmt = lambda v: f"{v / sc:.4g} {part.units}"
        return g, d_A * sc, d_A_prime * sc, td, r, sc, fmt, (-1.0 if g.mirrored else 1.0)
    g = part_or_geometry
    td = resolve_target(g) if theta_d is None else float(theta_d)
    return g, float(d_A), float(d_A_prime), td, 0.0 if tip_radius is None else float(tip_radius), 1.0, None, 1.0


def robust_verdict(part_or_geometry, d_A, d_A_prime, theta_d=None, tip_radius=None, *, tip_friction="shared",
                   mu_table_range=None, mu_tip_range=None, epsilon=None, com_uncertainty=None, n_random=24,
                   seed=0, n_mu_tip=9, n_grid=5, n_com=7, max_failures=50) -> RobustVerdict:
    """The toppling verdict over the uncertainty set (module docstring): every µ_table and µ_tip in their ranges, every
    vertex within ε, the COM anywhere in its disc.

    With a Part: d_A, d_A_prime, tip_radius in the part's units (tip-centre heights; tip_radius defaults to the part's
    gripper), theta_d in degrees (default: the part's target); margins in the part's units.  With a Geometry: mm and
    radians (tip_radius default 0, the paper's point tips).  The ranges, ε and com_uncertainty default to the part's
    (same units as the other lengths); tip_friction "shared" (one µ_tip for both tips) or "independent".
    """
    if tip_friction not in TIP_FRICTION:
        raise ValueError(f"tip_friction must be one of {TIP_FRICTION}, got {tip_friction!r}")
    g, dA, dAp, td, r, sc, fmt, sign = _resolve(part_or_geometry, d_A, d_A_prime, theta_d, tip_radius)
    fmt_mm = fmt or (lambda v: f"{v:.3f} mm")
    rb = tuple(g.mu_table_range if mu_table_range is None else mu_table_range)
    rt = tuple(g.mu_tip_range if mu_tip_range is None else mu_tip_range)
    eps = g.epsilon if epsilon is None else epsilon * sc
    rc = g.com_uncertainty if com_uncertainty is None else com_uncertainty * sc
    nominal = toppling.verdict(g, dA, dAp, td, tip_radius=r, fmt=fmt)
    ends = lambda rng: sorted(set(map(float, rng)))
    corners = list(product(ends(rb), ends(rt), ends(rt)))                # (µ_b, µ_A, µ_A')
    dgs = [0.0] if rc <= 0 else [-rc, rc]
    geoms = [("nominal", g, None)]
    for label, delta in vertex_perturbations(g, eps, n_random, seed):
        try:
            geoms.append((label, perturbed_geometry(g, delta), None))
        except ValueError as exc:
            geoms.append((label, None, str(exc)))
    failures, worst, worst_at = [], {}, {}
    certified = True
    mu_points, com_points = set(corners), set(dgs)

    def record(label, base, mus, dgv, fails, margins, keep=None):
        """Fold samples into the worst margins and the failure list (only those with keep True)."""
        firsts = _first(fails, base.thetas)
        for i in range(len(mus)):
            if keep is not None and not keep[i]:
                continue
            smp = Sample(*mus[i], dgv[i], label)
            for key, val in margins.items():
                v = val[i]
                if np.isfinite(v) and (key not in worst or v < worst[key]):
                    worst[key], worst_at[key] = float(v), smp
            if firsts[i] is None:
                continue
            crit, j = firsts[i]
            e = int(base.edge_A[j]) + 1 if base.edge_A[j] >= 0 else None
            ang = sign * float(np.degrees(base.thetas[j]))
            failures.append(Failure(crit, ang, e, smp, f"{crit} fails at {ang:.2f}°" + (f" (A on e{e})" if e else "")
                                    + f": {_WHY[crit]}; with {smp.describe(fmt_mm, (rb, rt))}"))

    for label, G, err in geoms:
        if G is None:
            failures.append(Failure("outline", None, None, Sample(g.mu_table, g.mu_tip, g.mu_tip, 0.0, label),
                                    f"vertices {label}: {err}"))
            continue
        base = _base(G, toppling.theta_grid(G, td), dA, dAp, r)
        for key in ("closing", "contact"):
            v = getattr(base, key)
            if v is not None and (key not in worst or v < worst[key]):
                worst[key], worst_at[key] = v, Sample(g.mu_table, g.mu_tip, g.mu_tip, 0.0, label)
        mus = [c for c in corners for _ in dgs]
        dgv = [d for _ in corners for d in dgs]
        fails, margins = _criteria(base, *np.array(mus).T, dgv)
        if tip_friction == "shared":
            diag = np.array([c[1] == c[2] for c in mus])
            failing = np.array([x is not None for x in _first(fails, base.thetas)])
            record(label, base, mus, dgv, fails, margins, keep=diag)
            if (failing & ~diag).any() and not (failing & diag).any():
                certified = False                      # only off-diagonal corners fail: sample the shared µ_tip
                if True:
                    mt = np.linspace(rt[0], rt[1], n_mu_tip) if rt[1] > rt[0] else np.array([rt[0]])
                    extra = [(b_, float(t_), float(t_)) for b_ in ends(rb) for t_ in mt]
                    mu_points.update(extra)
                    mus2 = [m for m in extra for _ in dgs]
                    dg2 = [d for _ in extra for d in dgs]
                    record(label, base, mus2, dg2, *_criteria(base, *np.array(mus2).T, dg2))
        else:
            record(label, base, mus, dgv, fails, margins)
        # θ where some COM of the disc is not in the rolling phase: the corner theorem does not apply there; a grid
        unsure = base.g - rc <= 0
        if unsure.any():
            certified = False
            sub = base.take(unsure)
            gb = np.linspace(rb[0], rb[1], n_grid) if rb[1] > rb[0] else np.array([rb[0]])
            gt = np.linspace(rt[0], rt[1], n_grid) if rt[1] > rt[0] else np.array([rt[0]])
            pts = ([(float(b_), float(t_), float(t_)) for b_ in gb for t_ in gt] if tip_friction == "shared" else
                   [(float(b_), float(t_), float(v_)) for b_ in gb for t_ in gt for v_ in gt])
            dgc = [float(d) for d in (np.linspace(-rc, rc, n_com) if rc > 0 else [0.0])]
            mu_points.update(pts)
            com_points.update(dgc)
            mus3 = [m for m in pts for _ in dgc]
            dg3 = [d for _ in pts for d in dgc]
            record(label, sub, mus3, dg3, *_criteria(sub, *np.array(mus3).T, dg3))
    if not nominal.ok:
        failures.insert(0, Failure(nominal.criterion, None if nominal.angle_deg is None else sign * nominal.angle_deg,
                                   nominal.edge, Sample(g.mu_table, g.mu_tip, g.mu_tip),
                                   "nominal part: " + nominal.message))
    failures.sort(key=lambda f: np.inf if f.angle_deg is None else abs(f.angle_deg))
    checked = {"mu_corners": len(mu_points), "vertex_samples": len(geoms) - 1, "com_samples": len(com_points),
               "failing_samples": len(failures)}
    # lengths (and closing, mm/rad) to the caller's units; liftoff is a force per unit weight
    worst_u = {k: (v if k == "liftoff" else v / sc) for k, v in worst.items()}
    robust = not failures
    if robust:
        pl = lambda n, w: f"{n} {w}{'' if n == 1 else 's'}"
        msg = (f"robust: the toppling verdict holds at {pl(checked['mu_corners'], 'friction point')}, "
               f"{pl(checked['vertex_samples'], 'vertex perturbation')} and {pl(checked['com_samples'], 'COM offset')}"
               + (" (friction and COM exact by the corner theorem; vertices sampled)" if certified else
                  " (friction/COM partly sampled: settling, or a shared µ_tip off the corners)"))
        tight = [(k, worst[k]) for k in ("rolling", "rolling_top", "jamming") if k in worst]
        if tight:
            k, v = min(tight, key=lambda kv: kv[1])
            msg += f"; the tightest margin is {k} {fmt_mm(v)}, with {worst_at[k].describe(fmt_mm, (rb, rt))}"
    else:
        msg = f"not robust: {len(failures)} sample(s) fail; the first: {failures[0].message}"
    return RobustVerdict(robust, certified, worst_u, {k: worst_at[k] for k in worst_u},
                         failures[0] if failures else None, tuple(failures[:max_failures]), checked, nominal, msg)


# ------------------------------------------------------------------------------------------------------------------
# form closure under vertex perturbation

@dataclass(frozen=True)
class RobustClosure:
    """Frictionless form closure of A, A', B, B' at θd on every perturbed outline (the contacts move with the edges).

    robust: every sample in closure;  worst_margin (dimensionless, closure.closure_margin) and worst_sample (label);
    nominal_margin;  failures: [(label, message)];  edge_changes: samples where a tip lands on another edge or a vertex
    than nominally;  checked: the number of perturbed outlines."""

    robust: bool
    worst_margin: float
    worst_sample: str
    nominal_margin: float
    failures: tuple
    edge_changes: tuple
    checked: int
    message: str


def _closure_at(G, theta, heights, r):
    from ..grasp.closure import closure_margin, contact_wrenches   # the grasp layer's closure measure (one-way use)

    p = pose(G, [theta])
    pts, nrm, ids = [], [], []
    for h, side in zip(heights, ("right", "left", "right", "left")):
        c = disc_contact(p, h, r, side)
        if not c.found[0]:
            return None, None
        pts.append(c.point[0])
        nrm.append(c.normal[0])
        ids.append(int(c.edge[0]) if c.edge[0] >= 0 else -2 - int(c.vertex[0]))
    q = float(closure_margin(contact_wrenches(np.stack(pts), np.stack(nrm), G.size)))
    return q, tuple(ids)


def robust_closure(part_or_geometry, d_A, d_A_prime, d_B, d_B_prime, theta_d=None, tip_radius=None, *, epsilon=None,
                   n_random=24, seed=0) -> RobustClosure:
    """Form closure (frictionless, the paper's Section 5.2) of the four tips at θd on the nominal outline and on every
    sampled vertex perturbation (`vertex_perturbations`): the tips stay at their heights (tip centres), the contacts
    are where each tip's disc meets the perturbed outline at θd.  Units as `robust_verdict`."""
    g, dA, dAp, td, r, sc, fmt, _ = _resolve(part_or_geometry, d_A, d_A_prime, theta_d, tip_radius)
    heights = (dA, dAp, d_B * sc, d_B_prime * sc) if isinstance(part_or_geometry, Part) else (dA, dAp, d_B, d_B_prime)
    eps = g.epsilon if epsilon is None else epsilon * sc
    th = td * (1 - 1e-12)
    q0, ids0 = _closure_at(g, th, heights, r)
    if q0 is None:
        return RobustClosure(False, -np.inf, "nominal", -np.inf, (("nominal", "a tip does not touch the part"),),
                             (), 0, "not in closure: a tip does not touch the nominal part at θd")
    worst, worst_lab, failures, changes, n = q0, "nominal", [], [], 0
    if q0 <= 0:
        failures.append(("nominal", f"the nominal grasp is not in form closure (margin {q0:.3g})"))
    for label, delta in vertex_perturbations(g, eps, n_random, seed):
        n += 1
        try:
            G = perturbed_geometry(g, delta)
        except ValueError as exc:
            failures.append((label, str(exc)))
            continue
        q, ids = _closure_at(G, th, heights, r)
        if q is None:
            failures.append((label, "a tip does not touch the perturbed part at θd"))
            worst, worst_lab = -np.inf, label
            continue
        if ids != ids0:
            changes.append(label)
        if q < worst:
            worst, worst_lab = q, label
        if q <= 0:
            failures.append((label, f"vertices {label}: not in form closure (margin {q:.3g})"))
    robust = not failures
    msg = (f"form closure holds on all {n} perturbed outlines; the smallest margin is {worst:.3g} ({worst_lab}), "
           f"nominal {q0:.3g}" if robust else
           f"form closure fails on {len(failures)} of {n} perturbed outlines; e.g. {failures[0][1]}")
    return RobustClosure(robust, float(worst), worst_lab, float(q0), tuple(failures), tuple(changes), n, msg)


# ------------------------------------------------------------------------------------------------------------------
# design.json entry

def robustness_report(part: Part, design, *, tip_friction: str = "shared", n_random: int = 24, seed: int = 0,
                      max_failures: int = 20) -> dict:
    """The `robustness` entry of design.json for the best design of `design` (a grasp.search.Design): lengths in the
    part's units, angles in degrees (the part file's sign).  Keys: robust, certified, model, worst_margins,
    worst_samples, failures, checked {mu_corners, vertex_samples, com_samples}, closure, pushing, liftoff, message.

    `robust` = the toppling verdict over the uncertainty set, form closure on every perturbed outline, and no liftoff;
    the pushing phase is reported with the range of part offsets for which it works (`pushing.offset_range`)."""
    from . import pushing

    sc, u = part.scale, part.units
    g = part.geometry
    model = {"tip_friction": tip_friction, "mu_table": list(g.mu_table_range), "mu_tip": list(g.mu_tip_range),
             "epsilon": g.epsilon / sc, "com_uncertainty": g.com_uncertainty / sc,
             "vertex_samples": f"each vertex ±bisector/±tangent by epsilon, all out, all in, {n_random} random "
                               f"(seed {seed})"}
    best = getattr(design, "best", None)
    if best is None:
        return {"robust": False, "certified": False, "model": model, "worst_margins": {}, "worst_samples": {},
                "failures": [{"criterion": None, "message": "no design to check"}],
                "checked": {"mu_corners": 0, "vertex_samples": 0, "com_samples": 0},
                "closure": None, "pushing": None, "liftoff": None, "message": "no design to check"}
    theta_d = best.traj.theta_d
    r = best.tip_radius
    sign = -1.0 if g.mirrored else 1.0
    fmt = lambda v: f"{v / sc:.4g} {u}"
    rv = robust_verdict(part, best.d_A / sc, best.d_A_prime / sc, sign * np.degrees(theta_d), r / sc,
                        tip_friction=tip_friction, n_random=n_random, seed=seed, max_failures=max_failures)
    rc = robust_closure(part, best.d_A / sc, best.d_A_prime / sc, best.d_B / sc, best.d_B_prime / sc,
                        sign * np.degrees(theta_d), r / sc, n_random=n_random, seed=seed)
    lift = pushing.liftoff_check(g, best.d_A, best.d_A_prime, theta_d, r, fmt=fmt)
    opening = part.gripper.stroke / 2 if part.gripper.stroke else None
    rp = pushing.robust_offset_range(g, best.d_A, best.d_A_prime, tip_radius=r, opening=opening, n_random=n_random,
                                     seed=seed, fmt=fmt)

    def rnd(v):
        return None if v is None or not np.isfinite(v) else float(round(v, 9)) + 0.0

    wm = {k: rnd(v) for k, v in rv.worst_margins.items()}                 # part units (liftoff: per unit weight)
    wm["form_closure"] = rnd(rc.worst_margin)
    lo, hi = rp.lo, rp.hi
    if g.mirrored:
        lo, hi = -hi, -lo
    fails = [{"criterion": f.criterion, "angle_deg": rnd(f.angle_deg), "edge": f.edge, "sample": f.sample.to_dict(sc),
              "message": f.message} for f in rv.failures[:max_failures]]
    fails += [{"criterion": "form_closure", "angle_deg": None, "edge": None, "sample": {"vertices": lab},
               "message": msg} for lab, msg in rc.failures[:max_failures]]
    if not lift.ok:
        fails.append({"criterion": "liftoff", "angle_deg": rnd(sign * lift.angle_deg), "edge": lift.edge,
                      "sample": {"vertices": "nominal"}, "message": lift.message})
    robust = rv.robust and rc.robust and lift.ok
    push = {
        "A": rp.sides["A"], "A_prime": rp.sides["A_prime"],
        "offset_range": [rnd(lo / sc), rnd(hi / sc)],
        "all_offsets": bool(rp.sides["A"]["slides"] and rp.sides["A_prime"]["slides"]),
        "message": rp.message,
    }
    if g.mirrored:
        push["A"], push["A_prime"] = dict(push["A"]), dict(push["A_prime"])
        push["sides_note"] = "A is on the right jaw of the canonical (mirrored) frame, i.e. the left jaw in the file"
    return {
        "robust": bool(robust), "certified": bool(rv.certified), "model": model, "worst_margins": wm,
        "worst_samples": {k: s.to_dict(sc) for k, s in rv.worst_samples.items()},
        "failures": fails,
        "checked": {"mu_corners": int(rv.checked["mu_corners"]), "vertex_samples": int(rv.checked["vertex_samples"]),
                    "com_samples": int(rv.checked["com_samples"]), "closure_samples": int(rc.checked),
                    "pushing_samples": int(rp.sides["A"]["checked"] + rp.sides["A_prime"]["checked"])},
        "closure": {"robust": rc.robust, "worst_margin": wm["form_closure"], "worst_sample": rc.worst_sample,
                    "nominal_margin": rnd(rc.nominal_margin), "edge_changes": list(rc.edge_changes)},
        "pushing": push,
        "liftoff": {"ok": lift.ok, "angle_deg": rnd(None if lift.angle_deg is None else sign * lift.angle_deg),
                    "phase": lift.phase, "message": lift.message},
        "message": f"{rv.message}. {rc.message}. {lift.message}. Pushing: {rp.message}.",
    }
