"""Designs that survive the real world: the toppling verdict and form closure under
uncertainty (jawgen issue 8.1).

A design (tip heights dA, dA', dB, dB') is checked on the nominal part AND on every part the part file admits:

* friction: µ_table anywhere in `mu_table_range`, and µ at tip A and at tip A' anywhere in `mu_tip_range`;
* vertices: each vertex anywhere in the disc of radius ε about its nominal position
  (the paper's ε, Section 3);
* centre of mass: anywhere in the disc of radius `com_uncertainty` about its nominal position.

What is exact and what is sampled (derivations in docs/robustness.md):

**Friction — the corner theorem.**  At one θ the rolling mode is force-consistent iff
    a·(N_A + µ_A·S_A) + c·(N_C + µ_b·S_C) + a'·(N_A' + µ_A'·S_A') + w·G = 0,   a > 0, w > 0, c, a' >= 0,
with N the normal and S the friction wrench of each contact (friction sense fixed by the kinematics, not by
µ).  Put q_A = µ_A·a: the solutions (a, q_A, c, a', w) form a convex cone and µ_A = q_A / a, so for fixed
other parameters the feasible µ_A form an INTERVAL (the same for µ_b with q = µ_b·c, and for µ_A' with
q = µ_A'·a'; where A' sticks its force is anywhere in the cone and the feasible µ_A' form a half-line [µ_min,
∞)).  A set that is an interval along every axis-parallel line of a box and contains the box's 2^k corners
contains the whole box (edges, then faces, then the interior).  So in the rolling phase (g > 0: the verdict
there is "rolls", plus µ-free geometry) the 8 corners of (µ_b, µ_A, µ_A') decide the verdict for the whole
friction box EXACTLY.  It is not monotone: higher µ_b raises the corner T1 = (g, −g/µ_b) of the paper's
triangle (harder) but moves T0 along the A' line (easier for the usual signs), so either end of a range can be
the one that fails — both ends are checked.

With ONE tip coefficient for both tips ("shared", the part file's reading) the diagonal µ_A = µ_A' is a subset
of the box: if the 8 independent corners pass, it is certified; if only an off-diagonal corner (µ_A ≠ µ_A')
fails, the shared µ_tip is sampled densely (`n_mu_tip` values × both µ_b ends), because
µ_tip = q_A/a = q_A'/a' is not a convex condition.

**COM — exact per θ.**  Gravity is vertical, so the COM enters only through g(θ) = x_COM − x_C in the current
pose; as the COM ranges over a disc of radius r, g(θ) ranges over [g0 − r, g0 + r] at every θ, and the rolling
condition is again an interval in g (q = w·g).  ∀COM ∀θ = ∀θ ∀g, so checking g0 ± r at every θ is
exact in the rolling phase.

**Settling (g <= 0 for some COM in the disc).**  There the verdict mixes "C and A' hold" (a half-line in
µ_A'), "rolls" and "may jam" with negations, which is not convex: those θ are checked on a grid (`n_grid` per
friction axis × `n_com` COM offsets), and the result is marked not certified.

**Vertices — sampled.**  The outline enters non-linearly (contacts, edges, landings): `vertex_perturbations`
moves each vertex by ε along ±(outward bisector) and ±(tangent), all vertices out, all in, and `n_random`
seeded random moves of every vertex to a random point of its ε-circle.  A perturbed part rests on its
(perturbed) edge e1 and is re-expressed in the canonical frame (`perturbed_geometry`); each is checked at all
friction corners and COM extremes.

**Evaluation.**  The samples are checked in a few array passes, not one outline at a time: the θ grids of all
perturbed outlines are stacked into one set of rows (`_bases`: one disc_contact call per tip for all of them),
each pass over friction/COM samples (corners; the shared-µ_tip samples; the settling grid) runs on all those
rows at once, and the minima and first failures are then taken per outline (`_per_outline`).  Every term is
per row, so the results are those of the one-outline functions (`_base`, `_criteria`, `_first`; a test checks
it).  The perturbed outlines are built once per report and shared by the verdict, closure and pushing checks.

Lengths in mm and angles in radians on a Geometry; with a Part the API takes and returns the
part's units and degrees.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from itertools import product

import numpy as np

from ..constants import just_before, tol
from ..part import Geometry, Part
from . import pushing, toppling
from ._uncertainty import (
    perturbed_geometry,
    perturbed_outlines,
    range_grid,
    stack_poses,
    statics,
    vertex_perturbations,
)
from .closure import closure_margin, contact_wrenches
from .heights import disc_contact, pose
from .jamming import jamming_height
from .radius import resolve_target
from .rolling import EdgeWindows, driven_window, edge_windows, table_sign, tip_advance_rate

__all__ = ["TIP_FRICTION", "ROBUST_CRITERIA", "Sample", "Failure", "RobustVerdict",
           "RobustClosure", "statics",
           "perturbed_geometry", "vertex_perturbations", "perturbed_outlines", "robust_verdict",
           "robust_closure", "robustness_report"]

#: how the tip friction range applies: one coefficient for both tips, or each tip on its own
TIP_FRICTION = ("shared", "independent")

#: criteria a robust verdict's failures name: the toppling criteria, liftoff while settling
#: (pushing.liftoff_check) and "outline" (a perturbed outline that cannot rest on e1)
ROBUST_CRITERIA = toppling.CRITERIA + ("liftoff", "outline")


def _edge_windows(start, phi, length, ap_point, ap_phi, com, alpha_A, alpha_P, alpha_b) -> EdgeWindows:
    """rolling.edge_windows with a friction half-angle per contact (A, A', table), all broadcast."""
    return edge_windows(start, phi, length, ap_point, ap_phi, com, alpha_A, alpha_b, alpha_prime=alpha_P)


# ------------------------------------------------------------------------------------------------------------
# the robust toppling verdict

@dataclass(frozen=True)
class Sample:
    """One point of the uncertainty set: friction coefficients, the COM offset along g (mm, applied at every θ
    in the direction that moves the COM horizontally: the per-θ extreme of the COM disc) and the
    vertex perturbation."""

    mu_table: float
    mu_A: float
    mu_A_prime: float
    com_shift: float = 0.0
    vertices: str = "nominal"

    def describe(self, fmt=None, ranges=None) -> str:
        fmt = fmt or (lambda v: f"{v:.3g} mm")

        def tag(v, value_range):
            if value_range is None or value_range[0] == value_range[1]:
                return f"{v:.4g}"
            lo, hi = value_range
            return f"{v:.4g} ({'low' if np.isclose(v, lo) else 'high' if np.isclose(v, hi) else 'mid'})"

        table_range, tip_range = (ranges or (None, None))
        table = f"µ_table {tag(self.mu_table, table_range)}"
        if self.mu_A == self.mu_A_prime:
            mu = f"{table}, µ_tip {tag(self.mu_A, tip_range)}"
        else:
            mu = f"{table}, µ at A {tag(self.mu_A, tip_range)}, µ at A' {tag(self.mu_A_prime, tip_range)}"
        com = "" if self.com_shift == 0 else (f", COM {fmt(abs(self.com_shift))} "
                                              f"{'right' if self.com_shift > 0 else 'left'} of nominal")
        vertices = "" if self.vertices == "nominal" else f", vertices: {self.vertices}"
        return mu + com + vertices

    def to_dict(self, scale=1.0) -> dict:
        return {"mu_table": float(self.mu_table), "mu_A": float(self.mu_A),
                "mu_A_prime": float(self.mu_A_prime),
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

    robust: every checked sample passes (and the nominal verdict);  certified: no friction or COM sampling was
    needed — on every outline the corner theorem decided (rolling phase, independent-tip corners all passing
    or a diagonal corner failing); the vertex moves are always sampled;  worst_margins: criterion →
    smallest margin over all samples (lengths in the caller's units; closing per radian), worst_samples: which
    sample gave it;  first_failure: the failing sample whose failure comes earliest in θ;  failures: one per
    failing sample (earliest first);  checked: counts;  nominal: the nominal toppling.Verdict.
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
    """The µ- and COM-independent part of the verdict for one outline (or for many, rows stacked by `_bases`):
    contacts, windows' geometry, µ-free failures.  Arrays (m,) over the θ rows; mm, rad, C at the origin."""

    thetas: np.ndarray
    g: np.ndarray           # g(θ) = x_COM − x_C of the nominal COM
    found: np.ndarray       # both A and A' touch the part
    point_A: np.ndarray     # (m, 2) A's contact point (a placeholder where a tip misses)
    normal_A: np.ndarray    # (m, 2) the part's outward normal there
    point_P: np.ndarray     # (m, 2) A''s (P for A', as in rolling.statics) contact point
    normal_P: np.ndarray    # (m, 2) its outward normal
    h: np.ndarray           # A's contact height
    start: np.ndarray       # (m, 2) first vertex of A's edge
    phi: np.ndarray         # direction of A's edge
    length: np.ndarray      # its length
    z_top: np.ndarray       # height of its second vertex
    ap_phi: np.ndarray      # direction of A''s edge (from its normal)
    on_edge: np.ndarray     # A touches an edge (not a vertex) and both tips touch
    edge_A: np.ndarray      # A's edge, −1 where none
    fixed_fails: dict       # the µ-free criteria → (m,) bool where they fail
    closing: float | None   # smallest −ds/dθ (mm/rad) over θ, per outline
    contact: float | None   # smallest (top − h) (mm) over θ, per outline
    size: float             # the part's size (mm), (m,) when rows of many outlines are stacked
    table: np.ndarray = None     # (m,) ±1: the table force's cone edge the drive's kinematics pick (1 left)

    def take(self, mask) -> "_Base":
        kept = {}
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, np.ndarray) and value.shape[:1] == self.thetas.shape:
                value = value[mask]
            elif field.name == "fixed_fails":
                value = {k: a[mask] for k, a in value.items()}
            kept[field.name] = value
        return _Base(**kept)


def _base(geometry: Geometry, thetas, d_A, d_A_prime, tip_radius) -> _Base:
    """The _Base of one outline at `thetas`, from toppling.evaluate
    (the reference for the batched `_bases`)."""
    state = toppling.evaluate(geometry, thetas, d_A, d_A_prime, tip_radius=tip_radius)
    poses = pose(geometry, state.thetas)
    size = geometry.size
    found = state.found_A & state.found_A_prime
    point_A = np.where(found[:, None], state.point_A, np.array([size, d_A]))
    normal_A = np.where(found[:, None], state.normal_A, np.array([1.0, 0.0]))
    point_P = np.where(found[:, None], state.point_A_prime, np.array([-size, d_A_prime]))
    normal_P = np.where(found[:, None], state.normal_A_prime, np.array([-1.0, 0.0]))
    edge = np.maximum(state.edge_A, 0)
    rows = np.arange(len(edge))
    lengths = np.linalg.norm(np.roll(geometry.vertices, -1, axis=0) - geometry.vertices, axis=1)
    failures = state.failures()
    fixed = {criterion: failures[criterion] for criterion in ("contact", "constraint", "pivot_slip",
                                                              "closing")}
    closing_rate = -state.ds_dtheta
    contact_height = state.point_A[:, 1]
    return _Base(
        thetas=state.thetas, g=poses.g, found=found, point_A=point_A, normal_A=normal_A, point_P=point_P,
        normal_P=normal_P, h=contact_height,
        start=poses.vertices[rows, edge], phi=poses.phi[rows, edge], length=lengths[edge],
        z_top=poses.heights[rows, (edge + 1) % geometry.n],
        ap_phi=np.arctan2(normal_P[:, 0], -normal_P[:, 1]),
        on_edge=(state.edge_A >= 0) & found, edge_A=state.edge_A, fixed_fails=fixed,
        closing=float(np.nanmin(closing_rate)) if np.isfinite(closing_rate).any() else None,
        contact=float(np.nanmin(state.top - contact_height)) if np.isfinite(contact_height).any() else None,
        size=size,
        table=np.where(state.table < 0, -1.0, 1.0))


def _bases(outlines, theta_d, d_A, d_A_prime, tip_radius):
    """`_base` of many outlines at once: (ONE _Base whose M rows are every outline's θ grid one after the
    other, the first row of each outline starts (K,), closing [K], contact [K]).  In that _Base `size` is per
    row (M,), and closing and contact are None: they are per outline, returned beside it (float or None,
    as `_base` gives them).

    Only the part of toppling.evaluate that _base uses is computed (contacts, µ-free failures, ds/dθ, the
    part's top), from the same functions and formulas: pose per outline, then the contacts of all rows by one
    disc_contact call per vertex count (it works row by row, so every row is what evaluate computes for its
    outline).  What the robust verdict never reads (evaluate's windows and µ-dependent predicates at the
    nominal µ) is skipped."""
    rows = []                                                   # per outline: (pose, size, edge lengths)
    for outline in outlines:
        outline_pose = pose(outline, toppling.theta_grid(outline, theta_d))
        lengths = np.linalg.norm(np.roll(outline.vertices, -1, axis=0) - outline.vertices, axis=1)
        rows.append((outline_pose, outline.size, lengths))
    counts = np.array([len(outline_pose.thetas) for outline_pose, _, _ in rows])
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(int)
    groups = {}
    for k, (outline_pose, _, _) in enumerate(rows):
        groups.setdefault(outline_pose.phi.shape[1], []).append(k)
    columns = {}
    for n, members in groups.items():
        stacked = stack_poses([rows[k][0] for k in members])
        size = np.concatenate([np.full(counts[k], rows[k][1]) for k in members])
        lengths = np.concatenate([np.broadcast_to(rows[k][2], (counts[k], n)) for k in members])
        columns[n] = _group_columns(stacked, size, lengths, outlines[members[0]].drive, d_A, d_A_prime,
                                    tip_radius)
    cols = _in_outline_order(columns, groups, starts, counts)
    ds, top_gap = cols.pop("ds"), cols.pop("top_gap")
    base = _Base(**cols, closing=None, contact=None)
    # closing = the smallest −ds/dθ, contact = the smallest (top − h), per outline (None where all NaN)
    closing, contact = [], []
    for s, c in zip(starts, counts, strict=True):
        closing_rates, top_gaps = -ds[s:s + c], top_gap[s:s + c]
        closing.append(float(np.nanmin(closing_rates)) if np.isfinite(closing_rates).any() else None)
        contact.append(float(np.nanmin(top_gaps)) if np.isfinite(top_gaps).any() else None)
    return base, starts, closing, contact


def _group_columns(stacked, size, lengths, drive, d_A, d_A_prime, tip_radius) -> dict:
    """The `_Base` columns (and "ds", "top_gap") of the stacked poses of outlines with one vertex count n:
    `stacked` (M rows, n vertices; `stack_poses`), size (M,) and edge lengths (M, n) mm per row, the part's
    drive; the contacts by one disc_contact call per tip, with evaluate's placeholders where a tip misses,
    its ds/dθ and pivot slip rate (toppling.evaluate)."""
    n = stacked.phi.shape[1]
    contact_A = disc_contact(stacked, d_A, tip_radius, "right")
    contact_P = disc_contact(stacked, d_A_prime, tip_radius, "left")
    found = contact_A.found & contact_P.found
    point_A = np.where(found[:, None], contact_A.point, np.stack([size, np.full(len(size), d_A)], -1))
    normal_A = np.where(found[:, None], contact_A.normal, np.array([1.0, 0.0]))
    point_P = np.where(found[:, None], contact_P.point, np.stack([-size, np.full(len(size), d_A_prime)], -1))
    normal_P = np.where(found[:, None], contact_P.normal, np.array([-1.0, 0.0]))
    rate_A, rate_P = tip_advance_rate(point_A, normal_A), tip_advance_rate(point_P, normal_P)
    slip = -rate_P
    ds = rate_A + slip
    table = np.where(table_sign(drive, rate_A, rate_P, tol.contact_length_rel * size) < 0, -1.0, 1.0)
    slip_rate = np.where(contact_P.found, slip, np.nan)
    closes = found & (ds < 0)
    edge_A = np.where(contact_A.found, contact_A.edge, -1)
    edge = np.maximum(edge_A, 0)
    row = np.arange(len(edge))
    height_A = contact_A.point[:, 1]
    return dict(
        thetas=stacked.thetas, g=stacked.g, found=found, point_A=point_A, normal_A=normal_A,
        point_P=point_P, normal_P=normal_P, h=height_A,
        start=stacked.vertices[row, edge], phi=stacked.phi[row, edge], length=lengths[row, edge],
        z_top=stacked.heights[row, (edge + 1) % n], ap_phi=np.arctan2(normal_P[:, 0], -normal_P[:, 1]),
        on_edge=(edge_A >= 0) & found, edge_A=edge_A, size=size,
        ds=np.where(found, ds, np.nan), top_gap=stacked.heights.max(axis=1) - height_A,
        fixed_fails={"contact": ~contact_A.found, "constraint": contact_A.found & ~contact_P.found,
                     "pivot_slip": found & (slip_rate < 0) & (drive == "any"),
                     "closing": found & ~closes},
        table=table)


def _in_outline_order(columns: dict, groups: dict, starts, counts) -> dict:
    """One set of columns from the per-vertex-count `columns` {n: columns} of `_group_columns`, with the rows
    back in the outlines' order (groups {n: [outline index]}, each outline's first row `starts` and row
    `counts`): a vertex dropped out of some outlines, so their rows were stacked apart."""
    if len(columns) == 1:
        return next(iter(columns.values()))
    total_rows = int(np.sum(counts))
    order = np.concatenate([np.arange(starts[k], starts[k] + counts[k])
                            for members in groups.values() for k in members])
    inverse = np.empty(total_rows, int)
    inverse[order] = np.arange(total_rows)
    parts = list(columns.values())
    cols = {key: np.concatenate([group[key] for group in parts])[inverse]
            for key in parts[0] if key != "fixed_fails"}
    cols["fixed_fails"] = {c: np.concatenate([group["fixed_fails"][c] for group in parts])[inverse]
                           for c in parts[0]["fixed_fails"]}
    return cols


def _criteria_rows(rows: _Base, mu_b, mu_A, mu_P, com_shift):
    """Failures (S, m) per criterion and the margins' terms (S, m) for samples (S,) of friction and COM
    offset, at every row of `rows` (one outline, or many stacked by `_bases`: every term is per row, the
    minimum over θ is taken per outline by `_per_outline`)."""
    alpha_b, alpha_A, alpha_P = (np.arctan(np.asarray(x, float))[:, None] for x in (mu_b, mu_A, mu_P))
    g = rows.g[None, :] + np.asarray(com_shift, float)[:, None]                     # (S, m)
    # C slides left there: the right edge of the table's cone
    if rows.table is not None and np.any(rows.table < 0):
        alpha_b = alpha_b * rows.table[None, :]
    # () or (m,)
    stick = tol.contact_length_rel * np.asarray(rows.size, float)
    forces = statics(rows.point_A, rows.normal_A, rows.point_P, rows.normal_P, g, alpha_b, alpha_A, alpha_P,
                     stick)
    found = rows.found[None, :]
    driven = (g > 0) | forces["holds"]
    fails = {c: np.broadcast_to(f[None, :], g.shape) for c, f in rows.fixed_fails.items()}
    fails["rolling"] = found & driven & ~(found & forces["rolls"]) & ~forces["ahead"]
    fails["jamming"] = found & ~driven & forces["jam_possible"] & ~forces["holds"]
    fails["liftoff"] = found & ~driven & forces["lift"]
    # windows on A's edge (contact heights) for the margins
    com = np.zeros(g.shape + (1, 2))
    com[..., 0, 0] = g
    win = _edge_windows(rows.start[:, None], rows.phi[:, None], rows.length[:, None], rows.point_P[:, None],
                        rows.ap_phi[:, None], com, alpha_A[..., None], alpha_P[..., None],
                        alpha_b[..., None])
    lo, hi = driven_window(win, rows.point_P[:, 0][:, None], stick[..., None, None])
    lo, hi = lo[..., 0, :], hi[..., 0, :]                                              # (S, m, 2)
    valid = lo <= hi
    nan = np.where(rows.on_edge, 1.0, np.nan)
    r_lo = np.where(valid.any(-1), np.min(np.where(valid, lo, np.inf), -1), np.nan) * nan
    r_hi = np.where(valid.any(-1), np.max(np.where(valid, hi, -np.inf), -1), np.nan) * nan
    jam_top = jamming_height(win)[..., 0] * nan
    same = tol.contact_length_rel * np.asarray(rows.size, float)          # () or (m,): equal heights
    h = rows.h[None, :]
    edge_low = rows.start[:, 1][None, :]
    terms = {
        "rolling": np.where(driven & ~forces["ahead"] & (r_lo > edge_low + same), h - r_lo, np.nan),
        "rolling_top": np.where(driven & ~forces["ahead"] & (r_hi < rows.z_top[None, :] - same), r_hi - h,
                                np.nan),
        "jamming": np.where(~driven & np.isfinite(jam_top), h - jam_top, np.nan),
        "liftoff": np.where(~driven, forces["normal_C"], np.nan),
    }
    return fails, terms


def _low(x, starts):
    """(S, K): per outline (rows starts[k]:starts[k+1]) the smallest finite value of x (S, m), NaN if none."""
    m = np.minimum.reduceat(np.where(np.isfinite(x), x, np.inf), starts, axis=1)
    return np.where(m < np.inf, m, np.nan)


def _per_outline(fails, terms, starts):
    """Per sample and outline: (margins {criterion: (S, K)}, first (S, K) criterion index into _FIRST_ORDER or
    −1, at (S, K) the index of its first failing row, relative to the outline's first row)."""
    margins = {k: _low(v, starts) for k, v in terms.items()}
    S, m = next(iter(fails.values())).shape
    no_row = np.iinfo(np.int64).max
    idx = np.arange(m)
    first = np.full((S, len(starts)), -1)
    at = np.full((S, len(starts)), no_row)
    for ci, c in enumerate(_FIRST_ORDER):
        f = fails.get(c)
        if f is None:
            continue
        j = np.minimum.reduceat(np.where(f, idx, no_row), starts, axis=1)
        # strictly earlier: an equal θ keeps the earlier criterion (_first)
        better = j < at
        first = np.where(better, ci, first)
        at = np.where(better, j, at)
    return margins, first, np.where(first >= 0, at - starts[None, :], -1)


def _criteria(rows: _Base, mu_b, mu_A, mu_P, com_shift):
    """Failures (S, m) per criterion and margins (S,) for samples (S,) of
    friction and COM offset on one outline."""
    fails, terms = _criteria_rows(rows, mu_b, mu_A, mu_P, com_shift)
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
    "rolling": "the driven (rolling) mode is not force-consistent: A cannot roll the part (C would lift, or "
               "the part slide back)",
    "jamming": "the part may jam on tip A while settling",
    "liftoff": "the tips would lift the part off the table while it settles (the normal force at C would be "
               "negative)",
    "contact": "tip A passes over the part",
    "constraint": "tip A' loses the part",
    "pivot_slip": "the pivot would slide left relative to the left jaw",
    "closing": "closing the jaws would turn the part backwards",
}


def _resolve(part_or_geometry, d_A, d_A_prime, theta_d, tip_radius):
    """(geometry, dA, dA', θd, r (mm, rad), scale, fmt, sign) from the API-edge arguments."""
    if isinstance(part_or_geometry, Part):
        part = part_or_geometry
        geometry, scale = part.geometry, part.scale
        theta = resolve_target(geometry) if theta_d is None else abs(np.radians(float(theta_d)))
        r = part.gripper.tip_radius if tip_radius is None else tip_radius * scale
        fmt = lambda v: f"{v / scale:.4g} {part.units}"
        sign = -1.0 if geometry.mirrored else 1.0
        return geometry, d_A * scale, d_A_prime * scale, theta, r, scale, fmt, sign
    geometry = part_or_geometry
    theta = resolve_target(geometry) if theta_d is None else float(theta_d)
    radius = 0.0 if tip_radius is None else float(tip_radius)
    return geometry, float(d_A), float(d_A_prime), theta, radius, 1.0, None, 1.0


@dataclass(frozen=True)
class _SamplePass:
    """The samples of one pass over the rows: a friction point (µ_table, µ_A, µ_A') and a COM shift (mm) each,
    in the order their failures are listed (friction-major)."""

    frictions: list         # [(µ_table, µ_A, µ_A')] (S,)
    com_shifts: list        # [mm] (S,)


def _crossed(frictions, com_shifts) -> _SamplePass:
    """Every friction point with every COM shift, friction-major."""
    return _SamplePass([f for f in frictions for _ in com_shifts], [d for _ in frictions for d in com_shifts])


@dataclass(frozen=True)
class _SamplePlan:
    """The samples of `robust_verdict` (module docstring): the friction corners with the COM extremes (exact
    in the rolling phase by the corner theorem), the shared µ_tip sampled densely (when only an off-diagonal
    corner fails) and the settling grid (friction grid × COM offsets, where some COM of the disc settles)."""

    com_radius: float           # mm: the COM anywhere within this of its nominal position
    corners: list               # the friction corners (µ_table, µ_A, µ_A'): both ends of every range
    com_extremes: list          # COM shifts (mm) at the corners: [−r, r], or [0] without COM uncertainty
    corner_pass: _SamplePass
    on_diagonal: np.ndarray     # (S,) bool: the corner samples with µ_A = µ_A' (the shared µ_tip's)
    shared_tip: list            # (µ_table end, µ_tip, µ_tip): the shared µ_tip sampled densely
    shared_pass: _SamplePass
    settling_points: list       # the settling grid's friction points
    settling_shifts: list       # the settling grid's COM shifts (mm)
    settling_pass: _SamplePass


def _sample_plan(table_range, tip_range, com_radius, tip_friction, n_mu_tip, n_grid, n_com) -> _SamplePlan:
    """The `_SamplePlan` for µ_table in table_range, µ_tip in tip_range, the COM within com_radius (mm) of its
    nominal position; n_mu_tip shared µ_tip values, an n_grid grid per friction axis and n_com COM offsets for
    the settling grid."""
    ends = lambda value_range: sorted(set(map(float, value_range)))
    corners = list(product(ends(table_range), ends(tip_range), ends(tip_range)))          # (µ_b, µ_A, µ_A')
    com_extremes = [0.0] if com_radius <= 0 else [-com_radius, com_radius]
    corner_pass = _crossed(corners, com_extremes)
    on_diagonal = np.array([c[1] == c[2] for c in corner_pass.frictions])
    shared_tip = [(mu_b, float(mu_t), float(mu_t)) for mu_b in ends(table_range)
                  for mu_t in range_grid(tip_range, n_mu_tip)]
    table_grid, tip_grid = range_grid(table_range, n_grid), range_grid(tip_range, n_grid)
    if tip_friction == "shared":
        settling = [(float(mu_b), float(mu_t), float(mu_t)) for mu_b in table_grid for mu_t in tip_grid]
    else:
        settling = [(float(mu_b), float(mu_t), float(mu_p)) for mu_b in table_grid for mu_t in tip_grid
                    for mu_p in tip_grid]
    shifts = [float(d) for d in (np.linspace(-com_radius, com_radius, n_com) if com_radius > 0 else [0.0])]
    return _SamplePlan(com_radius, corners, com_extremes, corner_pass, on_diagonal, shared_tip,
                       _crossed(shared_tip, com_extremes), settling, shifts, _crossed(settling, shifts))


@dataclass(frozen=True, eq=False)
class _PassResult:
    """One pass of samples over the stacked rows of some outlines: `rows` (a `_Base`), `segment_of` (outline
    index in the verdict's list → its segment among the pass's outlines), `starts` (K,) the segments' first
    rows, and per sample and segment the margins {criterion: (S, K)}, `first` (S, K) the first failing
    criterion (index into _FIRST_ORDER, −1 none) and `at` (S, K) its row relative to the segment's
    start (`_per_outline`)."""

    rows: _Base
    segment_of: dict
    starts: np.ndarray
    margins: dict
    first: np.ndarray
    at: np.ndarray


def _run_pass(rows: _Base, segment_of: dict, starts, samples: _SamplePass) -> _PassResult:
    fails, terms = _criteria_rows(rows, *np.array(samples.frictions).T, samples.com_shifts)
    return _PassResult(rows, segment_of, starts, *_per_outline(fails, terms, starts))


def _row_subset(big: _Base, row_segment, keep_rows, good) -> tuple:
    """The rows `keep_rows` (M,) of the stacked `big` as a pass's (rows, segment_of, starts): the outlines
    good[s] with a kept row, their segments in order."""
    kept_per_segment = np.bincount(row_segment[keep_rows], minlength=len(good))
    has = kept_per_segment > 0
    segment_of = {good[s]: t for t, s in enumerate(np.flatnonzero(has))}
    starts = np.concatenate([[0], np.cumsum(kept_per_segment[has])[:-1]]).astype(int)
    return big.take(keep_rows), segment_of, starts


@dataclass(frozen=True, eq=False)
class _Passes:
    """The passes of a verdict ({"corners", "extra", "settling"} → `_PassResult`, those that ran), the µ-free
    margins per outline segment (closing, contact: float or None), the segment of each outline, whether the
    corner theorem decided everything (`certified`) and the friction points and COM shifts checked."""

    results: dict
    closing: list
    contact: list
    segment_of: dict
    certified: bool
    friction_points: set
    com_points: set


def _run_passes(plan: _SamplePlan, geoms, good, theta_d, d_A, d_A_prime, tip_radius, tip_friction,
                first_failure) -> _Passes:
    """Every outline geoms[k] (k in good) stacked into one set of rows (`_bases`), and each pass over the
    samples done for all of them at once: the friction corners; the shared µ_tip where only off-diagonal
    corners fail (tip_friction "shared"); the settling grid at the θ where some COM of the disc is not in the
    rolling phase (the corner theorem does not apply there).  With first_failure the later passes are skipped
    once a corner fails."""
    big, starts, closing, contact = _bases([geoms[k][1] for k in good], theta_d, d_A, d_A_prime, tip_radius)
    segment_of = {k: s for s, k in enumerate(good)}
    results = {"corners": _run_pass(big, segment_of, starts, plan.corner_pass)}
    certified, friction_points, com_points = True, set(plan.corners), set(plan.com_extremes)
    shared = tip_friction == "shared"
    failing = results["corners"].first >= 0                                               # (S, K)
    on_diagonal = plan.on_diagonal
    if not (first_failure and (failing[on_diagonal] if shared else failing).any()):
        counts = np.diff(np.append(starts, len(big.thetas)))
        row_segment = np.repeat(np.arange(len(good)), counts)
        if shared:                            # only off-diagonal corners fail: sample the shared µ_tip
            need = (failing & ~on_diagonal[:, None]).any(0) & ~(failing & on_diagonal[:, None]).any(0)
            if need.any():
                certified = False
                friction_points.update(plan.shared_tip)
                results["extra"] = _run_pass(*_row_subset(big, row_segment, need[row_segment], good),
                                             plan.shared_pass)
        settling = big.g - plan.com_radius <= 0
        if settling.any():
            certified = False
            friction_points.update(plan.settling_points)
            com_points.update(plan.settling_shifts)
            results["settling"] = _run_pass(*_row_subset(big,
                                                         row_segment, settling, good), plan.settling_pass)
    return _Passes(results, closing, contact, segment_of, certified, friction_points, com_points)


class _Tally:
    """The smallest margin per criterion with the sample that gave it (the first of equals), and the failures,
    folded in outline by outline."""

    def __init__(self, sign: float, fmt_mm, ranges):
        self.worst, self.worst_at, self.failures = {}, {}, []
        self.sign, self.fmt_mm, self.ranges = sign, fmt_mm, ranges

    def offer(self, criterion: str, margin: float, sample: Sample) -> None:
        if criterion not in self.worst or margin < self.worst[criterion]:
            self.worst[criterion], self.worst_at[criterion] = margin, sample

    def record(self, result: _PassResult, k: int, label: str, samples: _SamplePass, keep=None) -> None:
        """Fold outline k's samples of one pass into the worst margins and
        the failures (only those with keep True)."""
        s = result.segment_of[k]
        for i in range(len(samples.frictions)):
            if keep is not None and not keep[i]:
                continue
            sample = Sample(*samples.frictions[i], samples.com_shifts[i], label)
            for criterion, margins in result.margins.items():
                margin = margins[i, s]
                if np.isfinite(margin):
                    self.offer(criterion, float(margin), sample)
            if result.first[i, s] < 0:
                continue
            crit, row = _FIRST_ORDER[result.first[i, s]], result.starts[s] + result.at[i, s]
            edge = int(result.rows.edge_A[row]) + 1 if result.rows.edge_A[row] >= 0 else None
            angle = self.sign * float(np.degrees(result.rows.thetas[row]))
            self.failures.append(Failure(crit, angle, edge, sample, f"{crit} fails at {angle:.2f}°"
                                         + (f" (A on e{edge})" if edge else "")
                                         + f": {_WHY[crit]}; with "
                                         + sample.describe(self.fmt_mm, self.ranges)))


def _fold(tally: _Tally, passes: _Passes | None, geoms, plan: _SamplePlan,
          geometry: Geometry, tip_friction) -> None:
    """Fold the passes into `tally` in the order of the per-outline loop (nominal first, then the perturbed
    outlines in their order), so the worst samples and the failure list come out as that loop gives them."""
    nominal_mu = (geometry.mu_table, geometry.mu_tip, geometry.mu_tip)
    for k, (label, outline, why_not) in enumerate(geoms):
        if outline is None:
            tally.failures.append(Failure("outline", None, None, Sample(*nominal_mu, 0.0, label),
                                          f"vertices {label}: {why_not}"))
            continue
        if passes is None:
            continue
        s = passes.segment_of[k]
        for criterion, margin in (("closing", passes.closing[s]), ("contact", passes.contact[s])):
            if margin is not None:
                tally.offer(criterion, margin, Sample(*nominal_mu, 0.0, label))
        tally.record(passes.results["corners"], k, label, plan.corner_pass,
                     keep=plan.on_diagonal if tip_friction == "shared" else None)
        for name, samples in (("extra", plan.shared_pass), ("settling", plan.settling_pass)):
            if name in passes.results and k in passes.results[name].segment_of:
                tally.record(passes.results[name], k, label, samples)


def _verdict_message(tally: _Tally, checked: dict, certified: bool) -> str:
    if tally.failures:
        return f"not robust: {len(tally.failures)} sample(s) fail; the first: {tally.failures[0].message}"
    plural = lambda n, w: f"{n} {w}{'' if n == 1 else 's'}"
    msg = (f"robust: the toppling verdict holds at {plural(checked['mu_corners'], 'friction point')}, "
           f"{plural(checked['vertex_samples'], 'vertex perturbation')} and "
           f"{plural(checked['com_samples'], 'COM offset')}"
           + (" (friction and COM exact by the corner theorem; vertices sampled)" if certified else
              " (friction/COM partly sampled: settling, or a shared µ_tip off the corners)"))
    tight = [(k, tally.worst[k]) for k in ("rolling", "rolling_top", "jamming") if k in tally.worst]
    if tight:
        k, v = min(tight, key=lambda kv: kv[1])
        msg += (f"; the tightest margin is {k} {tally.fmt_mm(v)}, with "
                f"{tally.worst_at[k].describe(tally.fmt_mm, tally.ranges)}")
    return msg


def robust_verdict(part_or_geometry, d_A, d_A_prime, theta_d=None, tip_radius=None, *, tip_friction="shared",
                   mu_table_range=None, mu_tip_range=None, epsilon=None, com_uncertainty=None, n_random=24,
                   seed=0, n_mu_tip=9, n_grid=5, n_com=7, max_failures=50, first_failure=False,
                   outlines=None) -> RobustVerdict:
    """The toppling verdict over the uncertainty set (module docstring): every µ_table and µ_tip in their
    ranges, every vertex within ε, the COM anywhere in its disc.

    With a Part: d_A, d_A_prime, tip_radius in the part's units (tip-centre heights; tip_radius defaults to
    the part's gripper), theta_d in degrees (default: the part's target); margins in the part's units.  With a
    Geometry: mm and radians (tip_radius default 0, the paper's point tips).  The ranges, ε and
    com_uncertainty default to the part's (same units as the other lengths); tip_friction "shared" (one µ_tip
    for both tips) or "independent".

    first_failure: stop as soon as the verdict is known to be "not robust" (after the nominal verdict, the
    outlines that cannot rest on e1, or the friction corners of all outlines): `failures`, `worst_margins` and
    `checked` then cover only what was checked.  A robust verdict is the same either way.  (`outlines`:
    `perturbed_outlines(...)` for the same ε, n_random and seed, if the caller has them.)
    """
    if tip_friction not in TIP_FRICTION:
        raise ValueError(f"tip_friction must be one of {TIP_FRICTION}, got {tip_friction!r}")
    geometry, dA, dAp, td, radius, scale, fmt, sign = _resolve(part_or_geometry, d_A,
                                                               d_A_prime, theta_d, tip_radius)
    fmt_mm = fmt or (lambda v: f"{v:.3f} mm")
    table_range = tuple(geometry.mu_table_range if mu_table_range is None else mu_table_range)
    tip_range = tuple(geometry.mu_tip_range if mu_tip_range is None else mu_tip_range)
    eps = geometry.epsilon if epsilon is None else epsilon * scale
    com_radius = geometry.com_uncertainty if com_uncertainty is None else com_uncertainty * scale
    nominal = toppling.verdict(geometry, dA, dAp, td, tip_radius=radius, fmt=fmt)
    plan = _sample_plan(table_range, tip_range, com_radius, tip_friction, n_mu_tip, n_grid, n_com)
    if outlines is None:
        outlines = perturbed_outlines(geometry, eps, n_random, seed)
    geoms = [("nominal", geometry, None)] + list(outlines)
    good = [k for k, (_, outline, _) in enumerate(geoms) if outline is not None]
    stop = first_failure and (not nominal.ok or len(good) < len(geoms))
    passes = None
    if good and not stop:
        passes = _run_passes(plan, geoms, good, td, dA, dAp, radius, tip_friction, first_failure)
    tally = _Tally(sign, fmt_mm, (table_range, tip_range))
    _fold(tally, passes, geoms, plan, geometry, tip_friction)
    failures, worst = tally.failures, tally.worst
    if not nominal.ok:
        failures.insert(0,
                        Failure(nominal.criterion,
                                None if nominal.angle_deg is None else sign * nominal.angle_deg,
                                   nominal.edge, Sample(geometry.mu_table, geometry.mu_tip, geometry.mu_tip),
                                   "nominal part: " + nominal.message))
    failures.sort(key=lambda f: np.inf if f.angle_deg is None else abs(f.angle_deg))
    certified = passes is None or passes.certified
    friction_points = set(plan.corners) if passes is None else passes.friction_points
    com_points = set(plan.com_extremes) if passes is None else passes.com_points
    checked = {"mu_corners": len(friction_points), "vertex_samples": len(geoms) - 1,
               "com_samples": len(com_points), "failing_samples": len(failures)}
    # lengths (and closing, mm/rad) to the caller's units; liftoff is a force per unit weight
    worst_in_units = {k: (v if k == "liftoff" else v / scale) for k, v in worst.items()}
    return RobustVerdict(not failures, certified, worst_in_units,
                         {k: tally.worst_at[k] for k in worst_in_units},
                         failures[0] if failures else None, tuple(failures[:max_failures]), checked, nominal,
                         _verdict_message(tally, checked, certified))


# ------------------------------------------------------------------------------------------------------------
# form closure under vertex perturbation

@dataclass(frozen=True)
class RobustClosure:
    """Frictionless form closure of A, A', B, B' at θd on every perturbed outline (the
    contacts move with the edges).

    robust: every sample in closure;  worst_margin (dimensionless, closure.closure_margin) and worst_sample
    (label); nominal_margin;  failures: [(label, message)];  edge_changes: samples where a tip lands on
    another edge or a vertex than nominally;  checked: the number of perturbed outlines."""

    robust: bool
    worst_margin: float
    worst_sample: str
    nominal_margin: float
    failures: tuple
    edge_changes: tuple
    checked: int
    message: str


#: the sides the tips A, A', B, B' push from
_SIDES = ("right", "left", "right", "left")


def _closure_at(geometry, theta, heights, radius):
    poses = pose(geometry, [theta])
    points, normals, contacts = [], [], []
    for height, side in zip(heights, _SIDES, strict=True):
        contact = disc_contact(poses, height, radius, side)
        if not contact.found[0]:
            return None, None
        points.append(contact.point[0])
        normals.append(contact.normal[0])
        contacts.append(int(contact.edge[0]) if contact.edge[0] >= 0 else -2 - int(contact.vertex[0]))
    margin = float(closure_margin(contact_wrenches(np.stack(points), np.stack(normals), geometry.size)))
    return margin, tuple(contacts)


def _closures(outlines, theta, heights, radius):
    """`_closure_at` for many outlines (Geometry or None) at once: [(margin, contacts) or (None, None)] in
    their order.  The poses at θ of outlines with the same vertex count are stacked, so each tip's contacts
    are one disc_contact call and the margins one closure_margin call (both work row by row: each row is what
    the call on its own gives)."""
    out = [(None, None)] * len(outlines)
    groups = {}
    for i, outline in enumerate(outlines):
        if outline is not None:
            groups.setdefault(outline.n, []).append(i)
    for indices in groups.values():
        stacked = stack_poses([pose(outlines[i], [theta]) for i in indices])
        contacts = [disc_contact(stacked, height, radius, side)
                    for height, side in zip(heights, _SIDES, strict=True)]
        touching = np.all([c.found for c in contacts], axis=0)
        if not touching.any():
            continue
        # (N, 4, 2)
        points = np.stack([c.point[touching] for c in contacts], axis=1)
        normals = np.stack([c.normal[touching] for c in contacts], axis=1)
        size = np.array([outlines[i].size for i, k in zip(indices, touching, strict=True) if k])
        margins = closure_margin(contact_wrenches(points, normals, size[:, None]))
        contact_ids = np.stack([np.where(c.edge >= 0, c.edge, -2 - c.vertex) for c in contacts], axis=1)
        for row, i in enumerate(np.asarray(indices)[touching]):
            out[i] = (float(margins[row]), tuple(int(x) for x in contact_ids[np.flatnonzero(touching)[row]]))
    return out


def robust_closure(part_or_geometry, d_A, d_A_prime, d_B, d_B_prime, theta_d=None,
                   tip_radius=None, *, epsilon=None, n_random=24, seed=0, outlines=None) -> RobustClosure:
    """Form closure (frictionless, the paper's Section 5.2) of the four tips at θd on the nominal outline and
    on every sampled vertex perturbation (`vertex_perturbations`): the tips stay at their heights (tip
    centres), the contacts are where each tip's disc meets the perturbed outline at θd.  Units as
    `robust_verdict`.  (`outlines`: `perturbed_outlines(...)` for the same ε, n_random and seed, if
    the caller has them.)"""
    geometry, d_A_mm, d_A_prime_mm, target, radius, scale, _fmt, _ = _resolve(part_or_geometry, d_A,
                                                                              d_A_prime, theta_d, tip_radius)
    b_scale = scale if isinstance(part_or_geometry, Part) else 1.0
    heights = (d_A_mm, d_A_prime_mm, d_B * b_scale, d_B_prime * b_scale)
    epsilon_mm = geometry.epsilon if epsilon is None else epsilon * scale
    theta = just_before(target)
    perturbed = perturbed_outlines(geometry, epsilon_mm, n_random, seed) if outlines is None else outlines
    margins = _closures([geometry] + [G for _, G, _ in perturbed], theta, heights, radius)
    nominal_margin, nominal_contacts = margins[0]
    if nominal_margin is None:
        return RobustClosure(False, -np.inf, "nominal", -np.inf,
                             (("nominal", "a tip does not touch the part"),),
                             (), 0, "not in closure: a tip does not touch the nominal part at θd")
    worst, worst_lab, failures, changes, checked = nominal_margin, "nominal", [], [], 0
    if nominal_margin <= 0:
        failures.append(("nominal",
                         f"the nominal grasp is not in form closure (margin {nominal_margin:.3g})"))
    for (label, G, err), (margin, ids) in zip(perturbed, margins[1:], strict=True):
        checked += 1
        if G is None:
            failures.append((label, err))
            continue
        if margin is None:
            failures.append((label, "a tip does not touch the perturbed part at θd"))
            worst, worst_lab = -np.inf, label
            continue
        if ids != nominal_contacts:
            changes.append(label)
        if margin < worst:
            worst, worst_lab = margin, label
        if margin <= 0:
            failures.append((label, f"vertices {label}: not in form closure (margin {margin:.3g})"))
    robust = not failures
    msg = (f"form closure holds on all {checked} perturbed outlines; the smallest margin is {worst:.3g} "
           f"({worst_lab}), nominal {nominal_margin:.3g}" if robust else
           f"form closure fails on {len(failures)} of {checked} perturbed outlines; e.g. {failures[0][1]}")
    return RobustClosure(robust, float(worst), worst_lab, float(nominal_margin), tuple(failures),
                         tuple(changes), checked, msg)


# ------------------------------------------------------------------------------------------------------------
# design.json entry

def robustness_report(part: Part, design, *, tip_friction: str = "shared", n_random: int = 24, seed: int = 0,
                      max_failures: int = 20, first_failure: bool = False, memo: dict | None = None) -> dict:
    """The `robustness` entry of design.json for the best design of `design` (a grasp.search.Design): lengths
    in the part's units, angles in degrees (the part file's sign).  Keys: robust, certified, model,
    worst_margins, worst_samples, failures, checked {mu_corners, vertex_samples, com_samples}, closure,
    pushing, liftoff, message.

    `robust` = the toppling verdict over the uncertainty set, form closure on every perturbed outline, and no
    liftoff; the pushing phase is reported with the range of part offsets for which it works
    (`pushing.offset_range`).

    first_failure: for ranking candidates.  The checks run cheapest first (liftoff, form closure, the robust
    toppling verdict) and the report returns as soon as one fails, with "robust": False and the failures found
    so far; the checks not run are None ("closure", "pushing", "liftoff"), and worst_margins, checked cover
    what ran.  The pushing phase does not decide `robust`, so it runs only for a robust design, whose report
    is then identical to the full one.

    memo: an optional dict the caller owns, shared by the reports of several designs of the SAME part (e.g.
    ranked candidates): the perturbed outlines, and the liftoff check and robust toppling verdict of each (dA,
    dA') (they do not depend on B, B', which often are all that differs between candidates), are then computed
    once.  The reports are the same as without it."""
    model = _uncertainty_model(part, tip_friction, n_random, seed)
    if design.best is None:
        return {"robust": False, "certified": False, "model": model, "worst_margins": {}, "worst_samples": {},
                "failures": [{"criterion": None, "message": "no design to check"}],
                "checked": {"mu_corners": 0, "vertex_samples": 0, "com_samples": 0},
                "closure": None, "pushing": None, "liftoff": None, "message": "no design to check"}
    checks = _robustness_checks(part, design.best, tip_friction=tip_friction, n_random=n_random, seed=seed,
                                max_failures=max_failures, first_failure=first_failure,
                                memo={} if memo is None else memo)
    return _robustness_entry(part, checks, model, max_failures)


@dataclass(frozen=True)
class _RobustnessChecks:
    """What `robustness_report` measured for one tip design: the liftoff check (always run), the form closure
    over the perturbed outlines, the robust toppling verdict and the pushing phase's offset range (each None
    when first_failure stopped before it), and whether the design is robust."""
    liftoff: pushing.LiftoffCheck
    closure: RobustClosure | None
    verdict: RobustVerdict | None
    offsets: pushing.OffsetRange | None
    robust: bool


def _uncertainty_model(part: Part, tip_friction: str, n_random: int, seed: int) -> dict:
    """The report's `model` entry: the uncertainty set the checks cover (friction ranges, ε and the COM's
    uncertainty in the part's units, how the vertices are sampled)."""
    geometry, scale = part.geometry, part.scale
    return {"tip_friction": tip_friction, "mu_table": list(geometry.mu_table_range),
            "mu_tip": list(geometry.mu_tip_range),
            "epsilon": geometry.epsilon / scale, "com_uncertainty": geometry.com_uncertainty / scale,
            "vertex_samples": f"each vertex ±bisector/±tangent by epsilon, all out, all in, {n_random} "
                              f"random (seed {seed})"}


def _robustness_checks(part: Part, best, *, tip_friction: str, n_random: int, seed: int, max_failures: int,
                       first_failure: bool, memo: dict) -> _RobustnessChecks:
    """Run the checks of `robustness_report` on the tip design `best` (a grasp.search.TipDesign), cheapest
    first (liftoff, form closure, the robust toppling verdict; the pushing phase only when it is reported),
    each computed once per `memo` (see `robustness_report`)."""
    geometry, scale = part.geometry, part.scale
    theta_d, radius = best.traj.theta_d, best.tip_radius

    def fmt(length: float) -> str:                        # a length (mm) in the checks' messages
        return f"{length / scale:.4g} {part.units}"

    memo.setdefault(("part", id(part)), part)             # kept alive with the memo, so its id stays unique

    def cached(key, make):
        key = (id(part),) + key                           # a memo passed for another part is not used
        if key not in memo:
            memo[key] = make()
        return memo[key]

    tips = (best.d_A, best.d_A_prime, theta_d, radius)
    # the perturbed outlines, shared by all the checks
    perturbed = cached(("outlines", geometry.epsilon, n_random, seed),
                       lambda: perturbed_outlines(geometry, geometry.epsilon, n_random, seed))
    heights = (best.d_A / scale, best.d_A_prime / scale)
    theta_d_file = (-1.0 if geometry.mirrored else 1.0) * np.degrees(theta_d)
    verdict = closure = offsets = None
    lift = cached(("liftoff",) + tips,
                  lambda: pushing.liftoff_check(geometry, best.d_A, best.d_A_prime, theta_d, radius, fmt=fmt))
    if not (first_failure and not lift.ok):
        closure = cached(("closure",) + tips + (best.d_B, best.d_B_prime, n_random, seed),
                         lambda: robust_closure(part, *heights, best.d_B / scale, best.d_B_prime / scale,
                                                theta_d_file, radius / scale, n_random=n_random, seed=seed,
                                                outlines=perturbed))
    if not (first_failure and not (lift.ok and closure.robust)):
        verdict = cached(("verdict",) + tips + (tip_friction, n_random, seed, max_failures, first_failure),
                         lambda: robust_verdict(part, *heights, theta_d_file, radius / scale,
                                                tip_friction=tip_friction, n_random=n_random, seed=seed,
                                                max_failures=max_failures, first_failure=first_failure,
                                                outlines=perturbed))
    robust = bool(verdict is not None and verdict.robust and closure.robust and lift.ok)
    if robust or not first_failure:
        opening = part.gripper.stroke / 2 if part.gripper.stroke else None
        offsets = pushing.robust_offset_range(geometry, best.d_A, best.d_A_prime, tip_radius=radius,
                                              opening=opening, n_random=n_random, seed=seed, fmt=fmt,
                                              outlines=perturbed)
    return _RobustnessChecks(lift, closure, verdict, offsets, robust)


def _rounded(value):
    """A margin or angle for design.json: rounded to 9 decimals (-0.0 made 0.0), None when missing or not
    finite."""
    return None if value is None or not np.isfinite(value) else float(round(value, 9)) + 0.0


def _failures_entry(checks: _RobustnessChecks, scale: float, sign: float, max_failures: int) -> list:
    """The report's `failures`: the toppling verdict's, then form closure's (at most max_failures each), then
    the liftoff; angles in degrees with the part file's `sign`, samples in the part's units."""
    verdict, closure, lift = checks.verdict, checks.closure, checks.liftoff
    failures = [{"criterion": f.criterion, "angle_deg": _rounded(f.angle_deg), "edge": f.edge,
                 "sample": f.sample.to_dict(scale), "message": f.message}
                for f in (verdict.failures[:max_failures] if verdict else ())]
    closure_failures = closure.failures[:max_failures] if closure else ()
    failures += [{"criterion": "form_closure", "angle_deg": None, "edge": None, "sample": {"vertices": label},
                  "message": message} for label, message in closure_failures]
    if not lift.ok:
        failures.append({"criterion": "liftoff", "angle_deg": _rounded(sign * lift.angle_deg),
                         "edge": lift.edge, "sample": {"vertices": "nominal"}, "message": lift.message})
    return failures


def _pushing_entry(offsets: pushing.OffsetRange | None, scale: float, mirrored: bool) -> dict | None:
    """The report's `pushing`: each tip's sliding check and the range of part offsets (part units, the file's
    frame: negated and swapped for a mirrored part) for which the pushing phase works; None when not run."""
    if offsets is None:
        return None
    lo, hi = offsets.lo, offsets.hi
    if mirrored:
        lo, hi = -hi, -lo
    push = {
        "A": offsets.sides["A"], "A_prime": offsets.sides["A_prime"],
        "offset_range": [_rounded(lo / scale), _rounded(hi / scale)],
        "all_offsets": bool(offsets.sides["A"]["slides"] and offsets.sides["A_prime"]["slides"]),
        "message": offsets.message,
    }
    if mirrored:
        push["A"], push["A_prime"] = dict(push["A"]), dict(push["A_prime"])
        push["sides_note"] = ("A is on the right jaw of the canonical (mirrored) frame, i.e. the left "
                              "jaw in the file")
    return push


def _robustness_entry(part: Part, checks: _RobustnessChecks, model: dict, max_failures: int) -> dict:
    """design.json's `robustness` entry from the checks' results (see `robustness_report` for its keys)."""
    scale, mirrored = part.scale, part.geometry.mirrored
    sign = -1.0 if mirrored else 1.0
    verdict, closure, lift, offsets = checks.verdict, checks.closure, checks.liftoff, checks.offsets
    # part units (liftoff: per unit weight)
    worst_margins = {k: _rounded(v) for k, v in verdict.worst_margins.items()} if verdict else {}
    if closure:
        worst_margins["form_closure"] = _rounded(closure.worst_margin)
    messages = [verdict.message if verdict else None, closure.message if closure else None, lift.message]
    message = ". ".join(m for m in messages if m) + (f". Pushing: {offsets.message}." if offsets else
                                                     ". (stopped at the first failure)")
    checked = verdict.checked if verdict else {}
    return {
        "robust": checks.robust, "certified": bool(verdict is not None and verdict.certified), "model": model,
        "worst_margins": worst_margins,
        "worst_samples": {k: s.to_dict(scale) for k, s in verdict.worst_samples.items()} if verdict else {},
        "failures": _failures_entry(checks, scale, sign, max_failures),
        "checked": {"mu_corners": int(checked.get("mu_corners", 0)),
                    "vertex_samples": int(checked.get("vertex_samples", 0)),
                    "com_samples": int(checked.get("com_samples", 0)),
                    "closure_samples": int(closure.checked) if closure else 0,
                    "pushing_samples": (int(offsets.sides["A"]["checked"]
                                            + offsets.sides["A_prime"]["checked"]) if offsets else 0)},
        "closure": {"robust": closure.robust, "worst_margin": worst_margins["form_closure"],
                    "worst_sample": closure.worst_sample, "nominal_margin": _rounded(closure.nominal_margin),
                    "edge_changes": list(closure.edge_changes)} if closure else None,
        "pushing": _pushing_entry(offsets, scale, mirrored),
        "liftoff": {"ok": lift.ok,
                    "angle_deg": _rounded(None if lift.angle_deg is None else sign * lift.angle_deg),
                    "phase": lift.phase, "message": lift.message},
        "message": message,
    }
