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

**Evaluation.**  The samples are checked in a few array passes, not one outline at a time: the θ grids of all perturbed
outlines are stacked into one set of rows (`_bases`: one disc_contact call per tip for all of them), each pass over
friction/COM samples (corners; the shared-µ_tip samples; the settling grid) runs on all those rows at once, and the
minima and first failures are then taken per outline (`_per_outline`).  Every term is per row, so the results are
those of the one-outline functions (`_base`, `_criteria`, `_first`; a test checks it).  The perturbed outlines are
built once per report and shared by the verdict, closure and pushing checks.

Lengths in mm and angles in radians on a Geometry; with a Part the API takes and returns the part's units and degrees.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from itertools import product

import numpy as np

from ..part import Geometry, Part, convex_hull_ccw
from . import toppling
from .heights import Pose, disc_contact, pose
from .jamming import jamming_height
from .radius import resolve_target, rotate
from .rolling import (EdgeWindows, contact_force_direction, driven_window, edge_windows, solve_balance,
                      table_sign, tip_advance_rate, unit, wrench)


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
    ahead  — settling (g <= 0), C and A' hold the part and it does not roll, and the driven mode balances with A's
             force reversed: the part turns ahead of A (rolling.turns_ahead);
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
    # the kept motion with A pulling (rolling.turns_ahead): where C and A' hold a settling part, it turns ahead of A
    ahead = np.zeros(shape[:-1], bool)
    need = (np.broadcast_to(g, shape[:-1]) <= 0) & holds & ~rolls
    if need.any():
        y_l, y_r, y_cone = (_nonneg(solve_balance(-W_A, a, b, com), True) for a, b in ((W_C, W_l), (W_C, W_r),
                                                                                         (W_l, W_r)))
        ahead = need & np.where(left, y_l, np.where(right, y_r, y_l | y_r | y_cone))
    return {"rolls": rolls, "holds": holds, "jam_possible": with_l | with_r | cone, "lift": lift,
            "normal_C": np.where(push, c_best, np.nan), "ahead": ahead}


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
    table: np.ndarray = None     # (m,) ±1: the table force's cone edge the drive's kinematics pick (1 left)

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
    """The _Base of one outline at `thetas`, from toppling.evaluate (the reference for the batched `_bases`)."""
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
        contact=float(np.nanmin(st.top - h)) if np.isfinite(h).any() else None, size=size,
        table=np.where(st.table < 0, -1.0, 1.0))


def _stack_poses(poses) -> Pose:
    """One Pose whose rows are the rows of `poses` (all with the same vertex count), in order."""
    fields = ("thetas", "pivot", "vertices", "com", "phi")
    return Pose(*(np.concatenate([getattr(q, f) for q in poses]) for f in fields))


def _bases(outlines, theta_d, d_A, d_A_prime, tip_radius):
    """`_base` of many outlines at once: (ONE _Base whose M rows are every outline's θ grid one after the other, the
    first row of each outline starts (K,), closing [K], contact [K]).  In that _Base `size` is per row (M,), and
    closing and contact are None: they are per outline, returned beside it (float or None, as `_base` gives them).

    Only the part of toppling.evaluate that _base uses is computed (contacts, µ-free failures, ds/dθ, the part's
    top), from the same functions and formulas: pose per outline, then the contacts of all rows by one disc_contact
    call per vertex count (it works row by row, so every row is what evaluate computes for its outline).  What the
    robust verdict never reads (evaluate's windows and µ-dependent predicates at the nominal µ) is skipped."""
    rows = []                                                   # per outline: (pose, size, edge lengths)
    for G in outlines:
        p = pose(G, toppling.theta_grid(G, theta_d))
        lengths = np.linalg.norm(np.roll(G.vertices, -1, axis=0) - G.vertices, axis=1)
        rows.append((p, G.size, lengths))
    counts = np.array([len(p.thetas) for p, _, _ in rows])
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(int)
    M = int(counts.sum())
    groups = {}
    for k, (p, _, _) in enumerate(rows):
        groups.setdefault(p.phi.shape[1], []).append(k)
    out = {}
    for n, ks in groups.items():
        P = _stack_poses([rows[k][0] for k in ks])
        size = np.concatenate([np.full(counts[k], rows[k][1]) for k in ks])
        lengths = np.concatenate([np.broadcast_to(rows[k][2], (counts[k], n)) for k in ks])
        cA = disc_contact(P, d_A, tip_radius, "right")
        cP = disc_contact(P, d_A_prime, tip_radius, "left")
        found = cA.found & cP.found
        # evaluate's placeholders where a tip misses, and its ds/dθ and pivot slip rate (toppling.evaluate)
        pA = np.where(found[:, None], cA.point, np.stack([size, np.full(len(size), d_A)], -1))
        nA = np.where(found[:, None], cA.normal, np.array([1.0, 0.0]))
        pP = np.where(found[:, None], cP.point, np.stack([-size, np.full(len(size), d_A_prime)], -1))
        nP = np.where(found[:, None], cP.normal, np.array([-1.0, 0.0]))
        rate_A, rate_P = tip_advance_rate(pA, nA), tip_advance_rate(pP, nP)
        slip = -rate_P
        ds = rate_A + slip
        drive = outlines[ks[0]].drive
        table = np.where(table_sign(drive, rate_A, rate_P, 1e-9 * size) < 0, -1.0, 1.0)
        slip_rate = np.where(cP.found, slip, np.nan)
        closes = found & (ds < 0)
        edge_A = np.where(cA.found, cA.edge, -1)
        k = np.maximum(edge_A, 0)
        r = np.arange(len(k))
        h = cA.point[:, 1]
        out[n] = dict(
            thetas=P.thetas, g=P.g, found=found, pA=pA, nA=nA, pP=pP, nP=nP, h=h,
            start=P.vertices[r, k], phi=P.phi[r, k], length=lengths[r, k],
            z_top=P.heights[r, (k + 1) % n], ap_phi=np.arctan2(nP[:, 0], -nP[:, 1]),
            on_edge=(edge_A >= 0) & found, edge_A=edge_A, size=size,
            ds=np.where(found, ds, np.nan), top_gap=P.heights.max(axis=1) - h,
            fixed_fails={"contact": ~cA.found, "constraint": cA.found & ~cP.found,
                         "pivot_slip": found & (slip_rate < 0) & (drive == "any"), "closing": found & ~closes},
            table=table)
    if len(out) == 1:
        cols = next(iter(out.values()))
    else:                                     # a vertex dropped out of some outline: put the rows back in order
        order = np.concatenate([np.arange(starts[k], starts[k] + counts[k]) for ks in groups.values() for k in ks])
        inv = np.empty(M, int)
        inv[order] = np.arange(M)
        parts = list(out.values())
        cols = {key: np.concatenate([o[key] for o in parts])[inv] for key in parts[0] if key != "fixed_fails"}
        cols["fixed_fails"] = {c: np.concatenate([o["fixed_fails"][c] for o in parts])[inv]
                               for c in parts[0]["fixed_fails"]}
    ds, top_gap = cols.pop("ds"), cols.pop("top_gap")
    big = _Base(**cols, closing=None, contact=None)
    # closing = the smallest −ds/dθ, contact = the smallest (top − h), per outline (None where all NaN)
    closing, contact = [], []
    for s, c in zip(starts, counts):
        cl, ct = -ds[s:s + c], top_gap[s:s + c]
        closing.append(float(np.nanmin(cl)) if np.isfinite(cl).any() else None)
        contact.append(float(np.nanmin(ct)) if np.isfinite(ct).any() else None)
    return big, starts, closing, contact


def _criteria_rows(b: _Base, mu_b, mu_A, mu_P, dg):
    """Failures (S, m) per criterion and the margins' terms (S, m) for samples (S,) of friction and COM offset, at
    every row of `b` (one outline, or many stacked by `_bases`: every term is per row, the minimum over θ is taken
    per outline by `_per_outline`)."""
    ab, aA, aP = (np.arctan(np.asarray(x, float))[:, None] for x in (mu_b, mu_A, mu_P))
    g = b.g[None, :] + np.asarray(dg, float)[:, None]                                   # (S, m)
    if b.table is not None and np.any(b.table < 0):     # C slides left there: the right edge of the table's cone
        ab = ab * b.table[None, :]
    stick = 1e-9 * np.asarray(b.size, float)                                           # () or (m,)
    s = statics(b.pA, b.nA, b.pP, b.nP, g, ab, aA, aP, stick)
    found = b.found[None, :]
    driven = (g > 0) | s["holds"]
    fails = {c: np.broadcast_to(f[None, :], g.shape) for c, f in b.fixed_fails.items()}
    fails["rolling"] = found & driven & ~(found & s["rolls"]) & ~s["ahead"]
    fails["jamming"] = found & ~driven & s["jam_possible"] & ~s["holds"] & ~s["rolls"]
    fails["liftoff"] = found & ~driven & s["lift"]
    # windows on A's edge (contact heights) for the margins
    com = np.zeros(g.shape + (1, 2))
    com[..., 0, 0] = g
    win = _edge_windows(b.start[:, None], b.phi[:, None], b.length[:, None], b.pP[:, None], b.ap_phi[:, None], com,
                        aA[..., None], aP[..., None], ab[..., None])
    lo, hi = driven_window(win, b.pP[:, 0][:, None], stick[..., None, None])
    lo, hi = lo[..., 0, :], hi[..., 0, :]                                              # (S, m, 2)
    valid = lo <= hi
    nan = np.where(b.on_edge, 1.0, np.nan)
    r_lo = np.where(valid.any(-1), np.min(np.where(valid, lo, np.inf), -1), np.nan) * nan
    r_hi = np.where(valid.any(-1), np.max(np.where(valid, hi, -np.inf), -1), np.nan) * nan
    jam_top = jamming_height(win)[..., 0] * nan
    tol = 1e-9 * np.asarray(b.size, float)
    h = b.h[None, :]
    edge_low = b.start[:, 1][None, :]
    terms = {
        "rolling": np.where(driven & ~s["ahead"] & (r_lo > edge_low + tol), h - r_lo, np.nan),
        "rolling_top": np.where(driven & ~s["ahead"] & (r_hi < b.z_top[None, :] - tol), r_hi - h, np.nan),
        "jamming": np.where(~driven & ~s["rolls"] & np.isfinite(jam_top), h - jam_top, np.nan),
        "liftoff": np.where(~driven, s["normal_C"], np.nan),
    }
    return fails, terms


def _low(x, starts):
    """(S, K): per outline (rows starts[k]:starts[k+1]) the smallest finite value of x (S, m), NaN if none."""
    m = np.minimum.reduceat(np.where(np.isfinite(x), x, np.inf), starts, axis=1)
    return np.where(m < np.inf, m, np.nan)


def _per_outline(fails, terms, starts):
    """Per sample and outline: (margins {criterion: (S, K)}, first (S, K) criterion index into _FIRST_ORDER or −1,
    at (S, K) the index of its first failing row, relative to the outline's first row)."""
    margins = {k: _low(v, starts) for k, v in terms.items()}
    S, m = next(iter(fails.values())).shape
    big = np.iinfo(np.int64).max
    idx = np.arange(m)
    first = np.full((S, len(starts)), -1)
    at = np.full((S, len(starts)), big)
    for ci, c in enumerate(_FIRST_ORDER):
        f = fails.get(c)
        if f is None:
            continue
        j = np.minimum.reduceat(np.where(f, idx, big), starts, axis=1)
        better = j < at                        # strictly earlier: an equal θ keeps the earlier criterion (_first)
        first = np.where(better, ci, first)
        at = np.where(better, j, at)
    return margins, first, np.where(first >= 0, at - starts[None, :], -1)


def _criteria(b: _Base, mu_b, mu_A, mu_P, dg):
    """Failures (S, m) per criterion and margins (S,) for samples (S,) of friction and COM offset on one outline."""
    fails, terms = _criteria_rows(b, mu_b, mu_A, mu_P, dg)
    return fails, {k: v[:, 0] for k, v in _per_outline(fails, terms, np.array([0]))[0].items()}


_FIRST_ORDER = toppling.CRITERIA + ("liftoff",)


def _first(fails, thetas):
    """Per sample: (criterion, index of the first failing θ) or None."""
    S = next(iter(fails.values())).shape[0]
    out = []
    for i in range(S):
        best = None
        for c in _FIRST_ORDER:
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


def _outlines(geometry: Geometry, epsilon: float, n_random: int, seed: int) -> list:
    """[(label, perturbed Geometry or None, why not or None)] for every `vertex_perturbations` move."""
    out = []
    for label, delta in vertex_perturbations(geometry, epsilon, n_random, seed):
        try:
            out.append((label, perturbed_geometry(geometry, delta), None))
        except ValueError as exc:
            out.append((label, None, str(exc)))
    return out


def robust_verdict(part_or_geometry, d_A, d_A_prime, theta_d=None, tip_radius=None, *, tip_friction="shared",
                   mu_table_range=None, mu_tip_range=None, epsilon=None, com_uncertainty=None, n_random=24,
                   seed=0, n_mu_tip=9, n_grid=5, n_com=7, max_failures=50, first_failure=False,
                   _perturbed=None) -> RobustVerdict:
    """The toppling verdict over the uncertainty set (module docstring): every µ_table and µ_tip in their ranges, every
    vertex within ε, the COM anywhere in its disc.

    With a Part: d_A, d_A_prime, tip_radius in the part's units (tip-centre heights; tip_radius defaults to the part's
    gripper), theta_d in degrees (default: the part's target); margins in the part's units.  With a Geometry: mm and
    radians (tip_radius default 0, the paper's point tips).  The ranges, ε and com_uncertainty default to the part's
    (same units as the other lengths); tip_friction "shared" (one µ_tip for both tips) or "independent".

    first_failure: stop as soon as the verdict is known to be "not robust" (after the nominal verdict, the outlines
    that cannot rest on e1, or the friction corners of all outlines): `failures`, `worst_margins` and `checked` then
    cover only what was checked.  A robust verdict is the same either way.  (`_perturbed`: `_outlines(...)` for the
    same ε, n_random and seed, if the caller has them.)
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
    geoms = [("nominal", g, None)] + list(_outlines(g, eps, n_random, seed) if _perturbed is None else _perturbed)
    failures, worst, worst_at = [], {}, {}
    certified = True
    mu_points, com_points = set(corners), set(dgs)
    mus = [c for c in corners for _ in dgs]
    dgv = [d for _ in corners for d in dgs]
    diag = np.array([c[1] == c[2] for c in mus])
    mt = np.linspace(rt[0], rt[1], n_mu_tip) if rt[1] > rt[0] else np.array([rt[0]])
    extra = [(b_, float(t_), float(t_)) for b_ in ends(rb) for t_ in mt]     # the shared µ_tip, sampled
    mus2 = [m for m in extra for _ in dgs]
    dg2 = [d for _ in extra for d in dgs]
    gb = np.linspace(rb[0], rb[1], n_grid) if rb[1] > rb[0] else np.array([rb[0]])
    gt = np.linspace(rt[0], rt[1], n_grid) if rt[1] > rt[0] else np.array([rt[0]])
    pts = ([(float(b_), float(t_), float(t_)) for b_ in gb for t_ in gt] if tip_friction == "shared" else
           [(float(b_), float(t_), float(v_)) for b_ in gb for t_ in gt for v_ in gt])       # the settling grid
    dgc = [float(d) for d in (np.linspace(-rc, rc, n_com) if rc > 0 else [0.0])]
    mus3 = [m for m in pts for _ in dgc]
    dg3 = [d for _ in pts for d in dgc]

    # Every outline's θ grid stacked into one set of rows (`_bases`), and each pass over the samples done for all
    # outlines at once: every term is per row, the minima and first failures are taken per outline (`_per_outline`),
    # and the results are then folded in in the order of the per-outline loop, so worst samples (first of equals)
    # and the failure list come out as that loop gives them.
    good = [k for k, (_, G, _) in enumerate(geoms) if G is not None]
    stop = first_failure and (not nominal.ok or len(good) < len(geoms))
    passes = {}                                   # name -> (rows' _Base, outline -> segment, margins, first, at)

    def run(name, b, seg_of, starts, mus_, dg_):
        if len(starts):
            fl, terms = _criteria_rows(b, *np.array(mus_).T, dg_)
            passes[name] = (b, seg_of, starts) + _per_outline(fl, terms, starts)

    if good and not stop:
        big, starts, closing, contact = _bases([geoms[k][1] for k in good], td, dA, dAp, r)
        seg = {k: s for s, k in enumerate(good)}
        run("corners", big, seg, starts, mus, dgv)
        failing = passes["corners"][4] >= 0                                                  # (S, K)
        fails_now = (failing[diag] if tip_friction == "shared" else failing).any()
        if not (first_failure and fails_now):
            counts = np.diff(np.append(starts, len(big.thetas)))
            row_seg = np.repeat(np.arange(len(good)), counts)
            if tip_friction == "shared":          # only off-diagonal corners fail: sample the shared µ_tip
                need = (failing & ~diag[:, None]).any(0) & ~(failing & diag[:, None]).any(0)
                if need.any():
                    certified = False
                    mu_points.update(extra)
                    keep = need[row_seg]
                    n_k = np.bincount(row_seg[keep], minlength=len(good))
                    run("extra", big.take(keep), {good[s]: t for t, s in enumerate(np.flatnonzero(need))},
                        np.concatenate([[0], np.cumsum(n_k[need])[:-1]]).astype(int), mus2, dg2)
            # θ where some COM of the disc is not in the rolling phase: the corner theorem does not apply there; a grid
            unsure = big.g - rc <= 0
            if unsure.any():
                certified = False
                mu_points.update(pts)
                com_points.update(dgc)
                n_k = np.bincount(row_seg[unsure], minlength=len(good))
                has = n_k > 0
                run("settling", big.take(unsure), {good[s]: t for t, s in enumerate(np.flatnonzero(has))},
                    np.concatenate([[0], np.cumsum(n_k[has])[:-1]]).astype(int), mus3, dg3)

    def record(name, k, label, mus_, dgv_, keep=None):
        """Fold outline k's samples of pass `name` into the worst margins and the failure list (only those with keep
        True)."""
        b, seg_of, starts, margins, first, at = passes[name]
        s = seg_of[k]
        for i in range(len(mus_)):
            if keep is not None and not keep[i]:
                continue
            smp = Sample(*mus_[i], dgv_[i], label)
            for key, val in margins.items():
                v = val[i, s]
                if np.isfinite(v) and (key not in worst or v < worst[key]):
                    worst[key], worst_at[key] = float(v), smp
            if first[i, s] < 0:
                continue
            crit, j = _FIRST_ORDER[first[i, s]], starts[s] + at[i, s]
            e = int(b.edge_A[j]) + 1 if b.edge_A[j] >= 0 else None
            ang = sign * float(np.degrees(b.thetas[j]))
            failures.append(Failure(crit, ang, e, smp, f"{crit} fails at {ang:.2f}°" + (f" (A on e{e})" if e else "")
                                    + f": {_WHY[crit]}; with {smp.describe(fmt_mm, (rb, rt))}"))

    for k, (label, G, err) in enumerate(geoms):
        if G is None:
            failures.append(Failure("outline", None, None, Sample(g.mu_table, g.mu_tip, g.mu_tip, 0.0, label),
                                    f"vertices {label}: {err}"))
            continue
        if "corners" not in passes:
            continue
        for key, v in (("closing", closing[seg[k]]), ("contact", contact[seg[k]])):
            if v is not None and (key not in worst or v < worst[key]):
                worst[key], worst_at[key] = v, Sample(g.mu_table, g.mu_tip, g.mu_tip, 0.0, label)
        record("corners", k, label, mus, dgv, keep=diag if tip_friction == "shared" else None)
        for name, mus_, dg_ in (("extra", mus2, dg2), ("settling", mus3, dg3)):
            if name in passes and k in passes[name][1]:
                record(name, k, label, mus_, dg_)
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


def _closures(outlines, theta, heights, r):
    """`_closure_at` for many outlines (Geometry or None) at once: [(q, ids) or (None, None)] in their order.  The
    poses at θ of outlines with the same vertex count are stacked, so each tip's contacts are one disc_contact call
    and the margins one closure_margin call (both work row by row: each row is what the call on its own gives)."""
    from ..grasp.closure import closure_margin, contact_wrenches   # the grasp layer's closure measure (one-way use)

    out = [(None, None)] * len(outlines)
    groups = {}
    for i, G in enumerate(outlines):
        if G is not None:
            groups.setdefault(G.n, []).append(i)
    for idx in groups.values():
        P = _stack_poses([pose(outlines[i], [theta]) for i in idx])
        cs = [disc_contact(P, h, r, side) for h, side in zip(heights, ("right", "left", "right", "left"))]
        ok = np.all([c.found for c in cs], axis=0)
        if not ok.any():
            continue
        pts = np.stack([c.point[ok] for c in cs], axis=1)                                # (N, 4, 2)
        nrm = np.stack([c.normal[ok] for c in cs], axis=1)
        size = np.array([outlines[i].size for i, k in zip(idx, ok) if k])
        q = closure_margin(contact_wrenches(pts, nrm, size[:, None]))
        ids = np.stack([np.where(c.edge >= 0, c.edge, -2 - c.vertex) for c in cs], axis=1)
        for row, i in enumerate(np.asarray(idx)[ok]):
            out[i] = (float(q[row]), tuple(int(x) for x in ids[np.flatnonzero(ok)[row]]))
    return out


def robust_closure(part_or_geometry, d_A, d_A_prime, d_B, d_B_prime, theta_d=None, tip_radius=None, *, epsilon=None,
                   n_random=24, seed=0, _perturbed=None) -> RobustClosure:
    """Form closure (frictionless, the paper's Section 5.2) of the four tips at θd on the nominal outline and on every
    sampled vertex perturbation (`vertex_perturbations`): the tips stay at their heights (tip centres), the contacts
    are where each tip's disc meets the perturbed outline at θd.  Units as `robust_verdict`.  (`_perturbed`:
    `_outlines(...)` for the same ε, n_random and seed, if the caller has them.)"""
    g, dA, dAp, td, r, sc, fmt, _ = _resolve(part_or_geometry, d_A, d_A_prime, theta_d, tip_radius)
    heights = (dA, dAp, d_B * sc, d_B_prime * sc) if isinstance(part_or_geometry, Part) else (dA, dAp, d_B, d_B_prime)
    eps = g.epsilon if epsilon is None else epsilon * sc
    th = td * (1 - 1e-12)
    outl = _outlines(g, eps, n_random, seed) if _perturbed is None else _perturbed
    qs = _closures([g] + [G for _, G, _ in outl], th, heights, r)
    q0, ids0 = qs[0]
    if q0 is None:
        return RobustClosure(False, -np.inf, "nominal", -np.inf, (("nominal", "a tip does not touch the part"),),
                             (), 0, "not in closure: a tip does not touch the nominal part at θd")
    worst, worst_lab, failures, changes, n = q0, "nominal", [], [], 0
    if q0 <= 0:
        failures.append(("nominal", f"the nominal grasp is not in form closure (margin {q0:.3g})"))
    for (label, G, err), (q, ids) in zip(outl, qs[1:]):
        n += 1
        if G is None:
            failures.append((label, err))
            continue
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
                      max_failures: int = 20, first_failure: bool = False, memo: dict | None = None) -> dict:
    """The `robustness` entry of design.json for the best design of `design` (a grasp.search.Design): lengths in the
    part's units, angles in degrees (the part file's sign).  Keys: robust, certified, model, worst_margins,
    worst_samples, failures, checked {mu_corners, vertex_samples, com_samples}, closure, pushing, liftoff, message.

    `robust` = the toppling verdict over the uncertainty set, form closure on every perturbed outline, and no liftoff;
    the pushing phase is reported with the range of part offsets for which it works (`pushing.offset_range`).

    first_failure: for ranking candidates.  The checks run cheapest first (liftoff, form closure, the robust toppling
    verdict) and the report returns as soon as one fails, with "robust": False and the failures found so far; the
    checks not run are None ("closure", "pushing", "liftoff"), and worst_margins, checked cover what ran.  The
    pushing phase does not decide `robust`, so it runs only for a robust design, whose report is then identical to
    the full one.

    memo: an optional dict the caller owns, shared by the reports of several designs of the SAME part (e.g. ranked
    candidates): the perturbed outlines, and the liftoff check and robust toppling verdict of each (dA, dA') (they do
    not depend on B, B', which often are all that differs between candidates), are then computed once.  The
    reports are the same as without it."""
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
    memo = {} if memo is None else memo
    memo.setdefault(("part", id(part)), part)             # kept alive with the memo, so its id stays unique

    def cached(key, make):
        key = (id(part),) + key                           # a memo passed for another part is not used
        if key not in memo:
            memo[key] = make()
        return memo[key]

    tips = (best.d_A, best.d_A_prime, theta_d, r)
    # the perturbed outlines, shared by all the checks
    outl = cached(("outlines", g.epsilon, n_random, seed), lambda: _outlines(g, g.epsilon, n_random, seed))
    rv = rc = rp = None
    lift = cached(("liftoff",) + tips, lambda: pushing.liftoff_check(g, best.d_A, best.d_A_prime, theta_d, r, fmt=fmt))
    if not (first_failure and not lift.ok):
        rc = cached(("closure",) + tips + (best.d_B, best.d_B_prime, n_random, seed), lambda: robust_closure(
            part, best.d_A / sc, best.d_A_prime / sc, best.d_B / sc, best.d_B_prime / sc, sign * np.degrees(theta_d),
            r / sc, n_random=n_random, seed=seed, _perturbed=outl))
    if not (first_failure and not (lift.ok and rc.robust)):
        rv = cached(("verdict",) + tips + (tip_friction, n_random, seed, max_failures, first_failure),
                    lambda: robust_verdict(part, best.d_A / sc, best.d_A_prime / sc, sign * np.degrees(theta_d), r / sc,
                                           tip_friction=tip_friction, n_random=n_random, seed=seed,
                                           max_failures=max_failures, first_failure=first_failure, _perturbed=outl))
    robust = bool(rv is not None and rv.robust and rc.robust and lift.ok)
    if robust or not first_failure:
        opening = part.gripper.stroke / 2 if part.gripper.stroke else None
        rp = pushing.robust_offset_range(g, best.d_A, best.d_A_prime, tip_radius=r, opening=opening,
                                         n_random=n_random, seed=seed, fmt=fmt, _perturbed=outl)

    def rnd(v):
        return None if v is None or not np.isfinite(v) else float(round(v, 9)) + 0.0

    wm = {k: rnd(v) for k, v in rv.worst_margins.items()} if rv else {}   # part units (liftoff: per unit weight)
    if rc:
        wm["form_closure"] = rnd(rc.worst_margin)
    fails = [{"criterion": f.criterion, "angle_deg": rnd(f.angle_deg), "edge": f.edge, "sample": f.sample.to_dict(sc),
              "message": f.message} for f in (rv.failures[:max_failures] if rv else ())]
    fails += [{"criterion": "form_closure", "angle_deg": None, "edge": None, "sample": {"vertices": lab},
               "message": msg} for lab, msg in (rc.failures[:max_failures] if rc else ())]
    if not lift.ok:
        fails.append({"criterion": "liftoff", "angle_deg": rnd(sign * lift.angle_deg), "edge": lift.edge,
                      "sample": {"vertices": "nominal"}, "message": lift.message})
    push = None
    if rp is not None:
        lo, hi = rp.lo, rp.hi
        if g.mirrored:
            lo, hi = -hi, -lo
        push = {
            "A": rp.sides["A"], "A_prime": rp.sides["A_prime"],
            "offset_range": [rnd(lo / sc), rnd(hi / sc)],
            "all_offsets": bool(rp.sides["A"]["slides"] and rp.sides["A_prime"]["slides"]),
            "message": rp.message,
        }
        if g.mirrored:
            push["A"], push["A_prime"] = dict(push["A"]), dict(push["A_prime"])
            push["sides_note"] = ("A is on the right jaw of the canonical (mirrored) frame, i.e. the left jaw in the "
                                  "file")
    msgs = [rv.message if rv else None, rc.message if rc else None, lift.message]
    message = ". ".join(m for m in msgs if m) + (f". Pushing: {rp.message}." if rp else
                                                 ". (stopped at the first failure)")
    return {
        "robust": robust, "certified": bool(rv is not None and rv.certified), "model": model, "worst_margins": wm,
        "worst_samples": {k: s.to_dict(sc) for k, s in rv.worst_samples.items()} if rv else {},
        "failures": fails,
        "checked": {"mu_corners": int(rv.checked["mu_corners"]) if rv else 0,
                    "vertex_samples": int(rv.checked["vertex_samples"]) if rv else 0,
                    "com_samples": int(rv.checked["com_samples"]) if rv else 0,
                    "closure_samples": int(rc.checked) if rc else 0,
                    "pushing_samples": int(rp.sides["A"]["checked"] + rp.sides["A_prime"]["checked"]) if rp else 0},
        "closure": {"robust": rc.robust, "worst_margin": wm["form_closure"], "worst_sample": rc.worst_sample,
                    "nominal_margin": rnd(rc.nominal_margin), "edge_changes": list(rc.edge_changes)} if rc else None,
        "pushing": push,
        "liftoff": {"ok": lift.ok, "angle_deg": rnd(None if lift.angle_deg is None else sign * lift.angle_deg),
                    "phase": lift.phase, "message": lift.message},
        "message": message,
    }
