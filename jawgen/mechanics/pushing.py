"""The pushing phase before both first tips touch, and liftoff of the pivot (jawgen issue 8.2).

**Pushing** (Zhang & Goldberg, ICRA 2001, the lineage of the paper's [14]; Lynch's toppling manipulation).
The paper assumes A and A' touch the part at the same instant.  A real part is not centred: the jaws close
from open and ONE first tip touches first — A (right jaw, pushing towards −X) when the part sits right of the
gripper centre, A' (left jaw, pushing +X) when it sits left — and pushes the part along the table until the
other first tip arrives.  The design works only if the part SLIDES during that push: translates with both ends
of its resting edge e1 on the table, without tipping over a corner of e1 and without wedging.

Model (planar, quasi-static, rigid, Coulomb): the table contact is two point contacts at the ends of e1
(v1 = C and v2: the pressure distribution over the resting edge is represented by its two extreme points,
which is exact for the set of table wrenches a rigid edge contact can transmit); the pushing tip touches the
part where its disc meets the θ = 0 outline (`heights.disc_contact`), with friction µ_tip; weight 1 at the
COM. In the pusher's frame mirrored so that the pusher is on the right and moves at (−1, 0) (tip A as is; tip
A' mirrored in X), call L the LEADING end of e1 (the one ahead in the push direction, v1 for A, v2 for A') and
T the trailing end. A candidate motion is consistent when its kinematics are possible and a force balance
exists with each friction force on the cone edge opposing its slip, normal forces >= 0
and a pushing force a > 0:

* ``slide`` — the part translates with the tip at (−1, 0): both table contacts slide forward (friction on the
  part (+sin α_b, cos α_b) at L and T), the tip sticks (its force anywhere in its cone);
* ``tip_leading`` — the part rotates over L (T lifts).  With the contact normal n (n_x > 0) at p, the twist is
  a rotation ω about L plus a slide u of L; keeping contact gives u = −1 + ω·k_L with
  k_L = p_z − (p_x − x_L)·n_z/n_x (the height at which the contact normal crosses L's vertical), the tip slips
  along t = (−n_z, n_x) at ω·(p_x − x_L)/n_x whatever u is (friction then on the ccw cone edge if that is > 0,
  cw if < 0), and lifting T needs ω > 0.  So L sticks (u = 0) only if k_L > 0 — then L's force is anywhere in
  its cone — or slides: backwards (u < 0, always possible) or forwards (u > 0, needs k_L > 0), its
  friction on one cone edge;
* ``tip_trailing`` — the same over T with ω < 0 (L lifts): T sticks only if k_T < 0;
* ``jam`` — the tip, L and T all stick and their forces balance with NO gravity and a > 0: the table can
  resist any push, so the closing jaw stalls (or crushes the part): stick-and-jam.

For tip A, tip_leading is toppling over v1 in the intended sense but BEFORE A' is there to control it (early);
tip_trailing is toppling over v2, the wrong way.  For tip A', tip_leading is over v2 (the wrong way) and
tip_trailing over v1 (early).  The part SLIDES iff `slide` is consistent and no other mode is (the
quasi-static model cannot choose between two consistent modes, so an ambiguous push is not trusted).  Each
balance is decided exactly (Carathéodory: a balance exists iff one with at most three generators does; every
basis is solved by Cramer's rule, vectorised), and tests check every decision against a brute-force LP over
contact-force magnitudes and twists.

**Offsets** (`offset_range`). A symmetric gripper closes both jaws at equal speed about its centre. Let x0 be
the offset of the part from the centre (along +X, canonical frame) measured so that x0 = 0 is the placement at
which A and A' touch simultaneously. For x0 > 0 tip A touches first and pushes the part |x0| until A' touches
(the gap 2|x0| closes at twice the jaw speed), for x0 < 0 A' does; the part then sits exactly centred and the
compensatory grasp proceeds. On a uniform table the distance pushed does not change the quasi-static mode, so
only the side matters: the design works for all offsets if both sides slide, for x0 >= 0 (x0 <= 0) if only A
(A') does, and only for x0 = 0 if neither; each jaw's travel (`opening`, half the stroke) bounds |x0|.

**Liftoff** (`liftoff_check`).  The rolling criterion already keeps C on the table in the driven mode: its
balance requires the table magnitude c >= 0 (`rolling.pair_window`, x1 >= 0; `contact_statics` the same), so
where the tips would need the table to pull (the top of the rolling window, "C would lift") the rolling
verdict fails.  What it does not cover is settling WITHOUT the driven mode (g < 0 and C, A' cannot hold the
part), where only jamming is checked: `liftoff_check` evaluates the driven-mode balance (A and A' on the cone
edges their slip picks, table force on the edge of its cone the jaw drive's kinematics pick: the left one
where C slides right) at every θ and fails where the tips push (a > 0, a' >= 0) only with a
negative normal force at C.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ..constants import tol
from ..part import Geometry
from . import toppling
from ._uncertainty import perturbed_outlines, range_grid, stack_poses, statics
from .heights import disc_contact, pose
from .rolling import unit, wrench

__all__ = ["MODES", "push_modes", "PushSide", "PushingVerdict", "pushing_side",
           "pushing_verdict", "OffsetRange",
           "offset_range", "robust_offset_range", "LiftoffCheck", "liftoff_check"]

#: the quasi-static modes of a pushed part
MODES = ("slide", "tip_leading", "tip_trailing", "jam")


# ------------------------------------------------------------------------------------------------------------
# exact conic feasibility of small systems (vectorised)

def _conic_feasible(W, rhs, strict, rel_tol=tol.cone_rel):
    """(...) bool: ∃ x >= 0 with Σ_i x_i W_i = rhs and Σ_{i strict} x_i > 0, for generators W (..., k, 3).

    Carathéodory: if such x exists, one exists whose support is linearly independent (a vertex of the feasible
    polyhedron, which has a vertex with the strict sum > 0 when any point has), so every basis of <= 3
    generators is solved (Cramer for 3, normal equations and a residual test for fewer)."""
    k = W.shape[-2]
    strict = np.asarray(strict, bool)
    shape = np.broadcast_shapes(W.shape[:-2], rhs.shape[:-1])
    W = np.broadcast_to(W, shape + W.shape[-2:])
    rhs = np.broadcast_to(rhs, shape + (3,))
    out = np.zeros(shape, bool)
    scale_b = np.linalg.norm(rhs, axis=-1)
    for size in (3, 2, 1):
        for sub in combinations(range(k), size):
            if not strict[list(sub)].any():
                continue
            A = np.swapaxes(W[..., list(sub), :], -1, -2)                  # (..., 3, s)
            if size == 3:
                det = np.linalg.det(A)
                colsc = np.prod(np.linalg.norm(A, axis=-2), axis=-1)
                ok = np.abs(det) > tol.singular_rel * np.maximum(colsc, tol.divisor_floor)
                x = np.full(shape + (3,), np.nan)
                if ok.any():
                    x[ok] = np.linalg.solve(A[ok], rhs[ok][..., None])[..., 0]
            else:
                AtA = np.swapaxes(A, -1, -2) @ A
                det = np.linalg.det(AtA)
                diagonal = np.prod(np.diagonal(AtA, axis1=-2, axis2=-1), -1)
                ok = np.abs(det) > tol.singular_rel * np.maximum(diagonal, tol.divisor_floor)
                x = np.full(shape + (size,), np.nan)
                if ok.any():
                    x[ok] = np.linalg.solve(AtA[ok],
                                            (np.swapaxes(A[ok], -1, -2) @ rhs[ok][..., None]))[..., 0]
                res = np.linalg.norm((A @ np.where(np.isfinite(x), x, 0.0)[..., None])[..., 0] - rhs, axis=-1)
                ok &= res <= tol.residual_rel * np.maximum(scale_b, 1.0)
            mx = np.nanmax(np.abs(np.where(np.isfinite(x), x, 0.0)), axis=-1, initial=1.0)
            good = ok & np.all(x >= -rel_tol * mx[..., None], axis=-1) & \
                (np.sum(np.where(strict[list(sub)], x, 0.0), axis=-1) > rel_tol * mx)
            out |= good
    return out


def _positive_dependence(W, strict, rel_tol=tol.cone_rel):
    """(...) bool: ∃ x >= 0, x ≠ 0 with Σ x_i W_i = 0 and Σ_{i strict} x_i > 0 (generators W (..., k, 3)).

    A minimal positive dependence is a circuit: a set of at most 4 generators (in R³) whose null space is one
    line; each candidate set's null vector is the last right-singular vector, kept when it has one sign."""
    k = W.shape[-2]
    strict = np.asarray(strict, bool)
    out = np.zeros(W.shape[:-2], bool)
    for size in (2, 3, 4):
        for sub in combinations(range(k), size):
            if not strict[list(sub)].any():
                continue
            A = np.swapaxes(W[..., list(sub), :], -1, -2)                  # (..., 3, s)
            _, s, vh = np.linalg.svd(A)
            null = vh[..., -1, :]                                          # (..., s)
            top = np.maximum(s[..., 0], tol.divisor_floor)
            rank_ok = s[..., size - 2] > tol.rank_rel * top                # null space is exactly one line
            null_ok = np.ones_like(rank_ok) if size == 4 else s[..., size - 1] <= tol.null_rel * top
            null = null * np.where(np.sum(null, axis=-1, keepdims=True) < 0, -1.0, 1.0)
            strict_sum = np.sum(np.where(strict[list(sub)], null, 0.0), -1)
            pos = np.all(null >= -rel_tol, axis=-1) & (strict_sum > rel_tol)
            out |= rank_ok & null_ok & pos
    return out


# ------------------------------------------------------------------------------------------------------------
# the pushing modes

def push_modes(point, normal, com_x, x_lead, x_trail, alpha_t, alpha_b, length=1.0) -> dict:
    """Which quasi-static modes are consistent for a pusher on the RIGHT moving at (−1, 0) (module docstring).

    point, normal (..., 2): the tip's contact on the part and the part's outward normal there (n_x > 0),
    relative to any origin on the table line; com_x (...): the COM's x; x_lead < x_trail (...): the ends of
    the resting edge; alpha_t, alpha_b: friction half-angles (rad); length (...): a length scale for the
    moments (the part's size). Returns {mode: bool (...)} for MODES plus the sub-modes "lead_stick",
    "lead_slide_back", "lead_slide_fwd", "trail_stick", "trail_slide_back", "trail_slide_fwd" (back = the
    corner moves with the push, −X)."""
    point, normal = np.asarray(point, float), np.asarray(normal, float)
    com_x, x_lead, x_trail = (np.asarray(a, float) for a in (com_x, x_lead, x_trail))
    alpha_t, alpha_b, length = (np.asarray(a, float) for a in (alpha_t, alpha_b, length))
    shape = np.broadcast_shapes(point.shape[:-1], normal.shape[:-1], com_x.shape, x_lead.shape, x_trail.shape,
                                alpha_t.shape, alpha_b.shape, length.shape)
    # one scale per case: many outlines can be decided in one call
    length = np.broadcast_to(length, shape)
    p = np.broadcast_to(point, shape + (2,)) / length[..., None]
    n = np.broadcast_to(normal, shape + (2,))
    cx = np.broadcast_to(com_x, shape) / length
    xs = {"lead": np.broadcast_to(x_lead, shape) / length, "trail": np.broadcast_to(x_trail, shape) / length}
    at, ab = np.broadcast_to(alpha_t, shape), np.broadcast_to(alpha_b, shape)
    inward = np.arctan2(-n[..., 1], -n[..., 0])
    tip_ccw, tip_cw = wrench(p, unit(inward + at)), wrench(p, unit(inward - at))
    # friction +X: the corner slides −X (with the push)
    fr_plus = np.stack([np.sin(ab), np.cos(ab)], axis=-1)
    fr_minus = np.stack([-np.sin(ab), np.cos(ab)], axis=-1)
    corner = {}
    for key, x in xs.items():
        q = np.stack([x, np.zeros_like(x)], axis=-1)
        corner[key] = (wrench(q, fr_plus), wrench(q, fr_minus))
    minus_G = np.stack([np.zeros(shape), np.ones(shape), cx], axis=-1)
    out = {}
    out["slide"] = _conic_feasible(np.stack([tip_ccw, tip_cw, corner["lead"][0], corner["trail"][0]], -2),
                                   minus_G, [True, True, False, False])
    slip_tol = tol.push_slip
    for key, sigma in (("lead", 1.0), ("trail", -1.0)):
        xk = xs[key]
        k = p[..., 1] - (p[..., 0] - xk) * n[..., 1] / n[..., 0]
        slip = sigma * (p[..., 0] - xk)                                # sign of the tip slip along t
        t1 = np.where((slip >= -slip_tol)[..., None], tip_ccw, tip_cw)
        t2 = np.where((np.abs(slip) <= slip_tol)[..., None], tip_cw, t1)   # both edges where the tip sticks
        # corner may stick / slide forwards
        kin = sigma * k > slip_tol
        plus, minus = corner[key]
        stick = kin & _conic_feasible(np.stack([t1, t2, plus, minus], -2), minus_G,
                                      [True, True, False, False])
        back = _conic_feasible(np.stack([t1, t2, plus], -2), minus_G, [True, True, False])
        fwd = kin & _conic_feasible(np.stack([t1, t2, minus], -2), minus_G, [True, True, False])
        out[f"{key}_stick"], out[f"{key}_slide_back"], out[f"{key}_slide_fwd"] = stick, back, fwd
        out["tip_leading" if key == "lead" else "tip_trailing"] = stick | back | fwd
    gens = np.stack([tip_ccw, tip_cw, corner["lead"][0], corner["lead"][1],
                     corner["trail"][0], corner["trail"][1]],
                    -2)
    out["jam"] = _positive_dependence(gens, [True, True, False, False, False, False])
    return out


def _outcome(modes: dict) -> str:
    on = [m for m in MODES if bool(modes[m])]
    if on == ["slide"]:
        return "slide"
    if not on:
        return "none"
    if len(on) > 1:
        return "ambiguous"
    return on[0]


@dataclass(frozen=True)
class PushSide:
    """The push by one first tip ("A": right jaw, pushing −X; "A_prime": left jaw, pushing +X) at θ = 0.

    height: tip-centre height (mm); found: the tip touches the part; point, normal: the contact (canonical
    frame, mm) and the part's outward normal; modes: {mode: consistent}; outcome: "slide", "tip_leading",
    "tip_trailing", "jam", "ambiguous" (more than one mode consistent), "none" (no quasi-static mode) or
    "no_contact"; slides: outcome is "slide"; message: what happens, in words."""

    side: str
    height: float
    found: bool
    point: np.ndarray | None
    normal: np.ndarray | None
    modes: dict
    outcome: str
    slides: bool
    message: str

    def to_dict(self, scale: float = 1.0) -> dict:
        return {"slides": bool(self.slides), "outcome": self.outcome,
                "modes": {k: bool(v) for k, v in self.modes.items() if k in MODES}, "message": self.message}


def _describe(side, outcome, modes, fmt, h) -> str:
    tip = "A" if side == "A" else "A'"
    other = "A'" if side == "A" else "A"
    lead, trail = ("v1", "v2") if side == "A" else ("v2", "v1")
    what = {
        "slide": f"tip {tip} at {fmt(h)} pushes the part along the table until {other} touches (it slides)",
        "tip_leading": (f"tip {tip} at {fmt(h)} tips the part over its far corner {lead} before {other} "
                        "touches " + ("(early toppling, uncontrolled)" if side == "A" else
                                      "(the wrong way)")),
        "tip_trailing": (f"tip {tip} at {fmt(h)} tips the part over its near corner {trail} before {other} "
                         "touches " + ("(the wrong way)" if side == "A" else
                                       "(early toppling, uncontrolled)")),
        "jam": f"tip {tip} at {fmt(h)} wedges the part against the table (the jaw may stall or crush it)",
        "none": (f"no quasi-static motion is consistent when tip {tip} at {fmt(h)} pushes (the part moves "
                 "dynamically)"),
        "no_contact": f"tip {tip} at {fmt(h)} does not touch the part at θ = 0",
    }
    if outcome == "ambiguous":
        on = [m for m in MODES if modes[m]]
        return (f"pushing by tip {tip} at {fmt(h)} is ambiguous: the modes {', '.join(on)} are all "
                f"force-consistent, so sliding is not guaranteed")
    return what[outcome]


def _push_frame(geometry: Geometry, height, tip_radius, side):
    """Contact, COM and resting-edge ends in the pusher frame
    (pusher on the right moving −X): mirrored for A'."""
    c = disc_contact(pose(geometry, [0.0]), height, tip_radius, "right" if side == "A" else "left")
    if not c.found[0]:
        return None
    L1 = float(geometry.vertices[1, 0])
    p, n, cx = c.point[0].copy(), c.normal[0].copy(), float(geometry.com[0])
    if side == "A":
        return p, n, cx, 0.0, L1, c
    m = np.array([-1.0, 1.0])
    return p * m, n * m, -cx, -L1, 0.0, c


def pushing_side(geometry: Geometry, height: float, side: str, *, tip_radius: float = 0.0, mu_table=None,
                 mu_tip=None, fmt=None) -> PushSide:
    """The push by first tip `side` ("A" or "A_prime") with its centre
    at `height` (mm) on the resting part."""
    if side not in ("A", "A_prime"):
        raise ValueError(f"side must be 'A' or 'A_prime', got {side!r}")
    fmt = fmt or (lambda v: f"{v:.3f} mm")
    mu_b = geometry.mu_table if mu_table is None else mu_table
    mu_t = geometry.mu_tip if mu_tip is None else mu_tip
    fr = _push_frame(geometry, height, tip_radius, side)
    if fr is None:
        return PushSide(side, height, False, None, None, {m: False for m in MODES}, "no_contact", False,
                        _describe(side, "no_contact", {}, fmt, height))
    p, n, cx, xl, xt, c = fr
    modes = push_modes(p, n, cx, xl, xt, np.arctan(mu_t), np.arctan(mu_b), geometry.size)
    modes = {k: bool(v) for k, v in modes.items()}
    out = _outcome(modes)
    return PushSide(side, float(height), True, c.point[0], c.normal[0], modes, out, out == "slide",
                    _describe(side, out, modes, fmt, height))


@dataclass(frozen=True)
class PushingVerdict:
    """The pushing phase for both first-touch sides: A (part right of centre)
    and A_prime (part left of centre)."""

    A: PushSide
    A_prime: PushSide
    ok: bool
    message: str


def pushing_verdict(geometry: Geometry, d_A: float, d_A_prime: float, *,
                    tip_radius: float = 0.0, mu_table=None, mu_tip=None, fmt=None) -> PushingVerdict:
    """Does the part slide when A (centre at d_A, mm) or A' (d_A_prime)
    touches first and pushes it?  ok iff both do."""
    a = pushing_side(geometry, d_A, "A", tip_radius=tip_radius, mu_table=mu_table, mu_tip=mu_tip, fmt=fmt)
    b = pushing_side(geometry, d_A_prime, "A_prime", tip_radius=tip_radius, mu_table=mu_table, mu_tip=mu_tip,
                     fmt=fmt)
    return PushingVerdict(a, b, a.slides and b.slides, f"{a.message}; {b.message}")


@dataclass(frozen=True)
class OffsetRange:
    """Part offsets x0 (mm, along +X from the gripper centre, canonical frame; x0 > 0: A touches first) for
    which the pushing phase works: [lo, hi] (±inf when the jaws' travel is not limited); sides: {"A": ..,
    "A_prime": ..} as PushSide.to_dict(); message."""

    lo: float
    hi: float
    sides: dict
    message: str


def _range(slides_A, slides_P, opening, msgs, fmt):
    x = np.inf if opening is None else float(opening)
    lo = -x if slides_P else 0.0
    hi = x if slides_A else 0.0
    lim = "" if opening is None else f" (|x0| <= {fmt(x)}, the jaw travel)"
    if slides_A and slides_P:
        msg = f"works for every part offset{lim}: the part slides whichever first tip touches"
    elif slides_A:
        msg = (f"works only for offsets x0 >= 0 (the part nearer the right jaw, so A touches first){lim}: "
               f"{msgs['A_prime']}")
    elif slides_P:
        msg = (f"works only for offsets x0 <= 0 (the part nearer the left jaw, so A' touches first){lim}: "
               f"{msgs['A']}")
    else:
        msg = f"works only for a part exactly centred (x0 = 0): {msgs['A']}; {msgs['A_prime']}"
    return lo, hi, msg


def offset_range(geometry: Geometry, d_A: float, d_A_prime: float, *, tip_radius: float = 0.0, opening=None,
                 mu_table=None, mu_tip=None, fmt=None) -> OffsetRange:
    """The range of part offsets from the gripper centre for which the design's pushing phase works (module
    docstring), for a symmetric gripper closing both jaws at equal speed.  opening: each jaw's travel (mm;
    half the stroke) or None for unlimited."""
    fmt = fmt or (lambda v: f"{v:.3f} mm")
    v = pushing_verdict(geometry, d_A, d_A_prime, tip_radius=tip_radius, mu_table=mu_table,
                        mu_tip=mu_tip, fmt=fmt)
    lo, hi, msg = _range(v.A.slides, v.A_prime.slides, opening,
                         {"A": v.A.message, "A_prime": v.A_prime.message}, fmt)
    return OffsetRange(lo, hi, {"A": v.A.to_dict(), "A_prime": v.A_prime.to_dict()}, msg)


def _push_frames(geoms, height, tip_radius, side):
    """`_push_frame` for many outlines at once: [(p, n, cx, x_lead, x_trail) or None] in the order of `geoms`
    (Geometry or None).  The θ = 0 poses of outlines with the same vertex count are stacked into one Pose and
    their contacts found by ONE disc_contact call (it works row by row, so each row is what a
    call on its own gives)."""
    out = [None] * len(geoms)
    groups = {}
    for i, G in enumerate(geoms):
        if G is not None:
            groups.setdefault(G.n, []).append(i)
    for idx in groups.values():
        stacked = stack_poses([pose(geoms[i], [0.0]) for i in idx])
        c = disc_contact(stacked, height, tip_radius, "right" if side == "A" else "left")
        for row, i in enumerate(idx):
            if not c.found[row]:
                continue
            G = geoms[i]
            L1 = float(G.vertices[1, 0])
            p, n, cx = c.point[row].copy(), c.normal[row].copy(), float(G.com[0])
            if side == "A":
                out[i] = (p, n, cx, 0.0, L1)
            else:
                m = np.array([-1.0, 1.0])
                out[i] = (p * m, n * m, -cx, -L1, 0.0)
    return out


def robust_offset_range(geometry: Geometry, d_A: float, d_A_prime: float, *,
                        tip_radius: float = 0.0, opening=None,
                        n_grid: int = 5, n_com: int = 5, n_random: int = 24, seed: int = 0, fmt=None,
                        outlines=None) -> OffsetRange:
    """`offset_range` over the uncertainty set: a side counts as sliding only if it slides for every
    µ_table × µ_tip on an n_grid × n_grid grid of the ranges (corners included), every COM x offset in
    linspace(−r, r, n_com) (r = com_uncertainty; gravity enters only through x_COM) and every vertex
    perturbation of `robust.vertex_perturbations`.  The modes' decisions are not convex in the parameters,
    hence the grid.  The sides' dicts add `failing`: the first failing sample, if any, and `checked`: the
    number of samples. (`outlines`: robust.perturbed_outlines(geometry, ε, n_random, seed), if
    the caller has them.)"""
    fmt = fmt or (lambda v: f"{v:.3f} mm")
    table_range, tip_range = geometry.mu_table_range, geometry.mu_tip_range
    table_grid, tip_grid = range_grid(table_range, n_grid), range_grid(tip_range, n_grid)
    com_radius = geometry.com_uncertainty
    com_shifts = np.linspace(-com_radius, com_radius, n_com) if com_radius > 0 else np.array([0.0])
    grid = np.meshgrid(table_grid, tip_grid, com_shifts, indexing="ij")
    samples = _PushSamples(*(axis.ravel() for axis in grid))
    if outlines is None:
        outlines = perturbed_outlines(geometry, geometry.epsilon, n_random, seed)
    geoms = [("nominal", geometry)] + [(label, G) for label, G, _ in outlines]
    ok_at, nominal_modes = _sample_decisions(geometry, [G for _, G in geoms], d_A, d_A_prime, tip_radius,
                                             samples)
    sides = {side: _robust_side(geometry, side, h, geoms, ok_at, nominal_modes.get(side), samples,
                                tip_radius, fmt)
             for side, h in (("A", d_A), ("A_prime", d_A_prime))}
    msgs = {s: (sides[s]["failing"] or sides[s]["message"]) for s in sides}
    lo, hi, msg = _range(sides["A"]["slides"], sides["A_prime"]["slides"], opening, msgs, fmt)
    return OffsetRange(lo, hi, sides, msg)


@dataclass(frozen=True)
class _PushSamples:
    """The friction and COM samples of `robust_offset_range`, one entry per sample (S,): µ_table, µ_tip and
    the COM's x offset (mm)."""
    mu_table: np.ndarray
    mu_tip: np.ndarray
    com_shift: np.ndarray


def _sample_decisions(geometry: Geometry, geometries: list, d_A: float, d_A_prime: float, tip_radius: float,
                      samples: _PushSamples) -> tuple:
    """(ok_at {(side, outline index): (ok (S,) bool, {mode: (S,) bool})}, nominal_modes {side: {mode:
    bool}}): whether each side slides at every sample, for every (side, outline) case with a contact, all
    decided in ONE push_modes call over (case, sample) (the decisions are per element, so this is exactly
    the per-outline loop, without its per-call overhead); the nominal modes are those at the nominal µ and
    COM on geometries[0] (pushing_side on the nominal part)."""
    frames = {side: _push_frames(geometries, h, tip_radius, side) for side, h in (("A", d_A),
                                                                                  ("A_prime", d_A_prime))}
    cases = [(side, i) for side in frames for i, frame in enumerate(frames[side]) if frame is not None]
    if not cases:
        return {}, {}
    case_frames = [frames[s][i] for s, i in cases]
    points = np.array([f[0] for f in case_frames])
    normals = np.array([f[1] for f in case_frames])
    com_x, x_lead, x_trail = (np.array([f[k] for f in case_frames]) for k in (2, 3, 4))
    mirror = np.array([1.0 if s == "A" else -1.0 for s, _ in cases])
    size = np.array([geometries[i].size for _, i in cases])
    # one more sample column: the nominal µ and COM (pushing_side on the nominal part; cx ± 0.0 is cx
    # exactly)
    column_mu_table = np.append(samples.mu_table, geometry.mu_table)
    column_mu_tip = np.append(samples.mu_tip, geometry.mu_tip)
    column_shift = np.append(samples.com_shift, 0.0)
    com_at = com_x[:, None] + mirror[:, None] * column_shift[None, :]
    modes = push_modes(points[:, None], normals[:, None], com_at, x_lead[:, None], x_trail[:, None],
                       np.arctan(column_mu_tip)[None, :], np.arctan(column_mu_table)[None, :],
                       size[:, None])
    on = np.stack([modes[m][:, :-1] for m in MODES])                                 # (4, cases, samples)
    ok = on[0] & ~on[1:].any(0)
    ok_at = {c: (ok[k], {m: modes[m][k, :-1] for m in MODES}) for k, c in enumerate(cases)}
    nominal_modes = {s: {m: bool(v[k, -1]) for m, v in modes.items()}
                     for k, (s, i) in enumerate(cases) if i == 0}
    return ok_at, nominal_modes


def _robust_side(geometry: Geometry, side: str, h: float, geoms: list, ok_at: dict, nominal_modes,
                 samples: _PushSamples, tip_radius: float, fmt) -> dict:
    """One side's entry of `robust_offset_range`: the nominal `pushing_side` (from `nominal_modes` when the
    batched decisions have them), `slides` only if it slides for every sample on every outline of `geoms`
    [(label, Geometry or None)], the first failing sample (`failing`) and the number of samples checked."""
    if nominal_modes is not None:     # what pushing_side(geometry, h, side) gives, from the nominal column
        out = _outcome(nominal_modes)
        nominal = PushSide(side, float(h), True, None, None, nominal_modes, out, out == "slide",
                           _describe(side, out, nominal_modes, fmt, h))
    else:
        nominal = pushing_side(geometry, h, side, tip_radius=tip_radius, fmt=fmt)
    fail, count = None, 0
    for i, (label, G) in enumerate(geoms):
        if G is None:
            fail = fail or (label, "the perturbed outline cannot rest on e1")
            continue
        count += len(samples.mu_table)
        if (side, i) not in ok_at:
            fail = fail or (label, "the tip does not touch the perturbed part")
            continue
        ok, modes = ok_at[(side, i)]
        if not ok.all() and fail is None:
            j = int(np.argmin(ok))
            out = _outcome({m: bool(modes[m][j]) for m in MODES})
            shift = samples.com_shift[j]
            fail = (label, f"µ_table {samples.mu_table[j]:.4g}, µ_tip {samples.mu_tip[j]:.4g}, "
                           f"COM {fmt(abs(shift))} "
                           f"{'right' if shift >= 0 else 'left'}, "
                           f"vertices {label}: "
                           + _describe(side, out, {m: bool(modes[m][j]) for m in MODES}, fmt, h))
    entry = nominal.to_dict()
    entry["slides_nominal"] = entry["slides"]
    entry["slides"] = bool(nominal.slides and fail is None)
    entry["failing"] = None if fail is None else fail[1]
    entry["checked"] = count
    return entry


# ------------------------------------------------------------------------------------------------------------
# liftoff

@dataclass(frozen=True)
class LiftoffCheck:
    """Does C keep contact?  ok; the first angle (deg) and A's edge (1-based) where the tips would lift the
    part; phase there ("rolling": a driven θ, where the rolling verdict already fails; "settling": g < 0
    without the driven mode, which the toppling verdict does not check); min_normal_force: the smallest normal
    force at C (per unit weight) over the θ where the tips push; covered_by_rolling: every liftoff θ is
    a driven θ; message."""

    ok: bool
    angle_deg: float | None
    edge: int | None
    phase: str | None
    min_normal_force: float | None
    covered_by_rolling: bool
    message: str


def liftoff_check(geometry: Geometry, d_A: float, d_A_prime: float, theta_d: float,
                  tip_radius: float = 0.0, *,
                  thetas=None, mu_table=None, mu_tip=None, fmt=None) -> LiftoffCheck:
    """The liftoff criterion over θ ∈ [0, θd) for tip centres at d_A, d_A_prime (mm): wherever the tips push
    the part in the driven mode (a > 0, a' >= 0, friction as in rolling), the normal
    force at C must be >= 0."""
    fmt = fmt or (lambda v: f"{v:.3f} mm")
    thetas = toppling.theta_grid(geometry, theta_d) if thetas is None else np.asarray(thetas, float)
    st = toppling.evaluate(geometry, thetas, d_A, d_A_prime, mu_table=mu_table, mu_tip=mu_tip,
                           tip_radius=tip_radius)
    mu_b = geometry.mu_table if mu_table is None else mu_table
    mu_t = geometry.mu_tip if mu_tip is None else mu_tip
    found = st.found_A & st.found_A_prime
    size = geometry.size
    pA = np.where(found[:, None], st.point_A, np.array([size, d_A]))
    nA = np.where(found[:, None], st.normal_A, np.array([1.0, 0.0]))
    pP = np.where(found[:, None], st.point_A_prime, np.array([-size, d_A_prime]))
    nP = np.where(found[:, None], st.normal_A_prime, np.array([-1.0, 0.0]))
    # the table force on the cone edge the drive's kinematics pick (st.table: −1 where C slides left)
    alpha_b = np.arctan(mu_b) * np.where(st.table < 0, -1.0, 1.0)
    s = statics(pA, nA, pP, nP, st.g, alpha_b, np.arctan(mu_t), np.arctan(mu_t),
                tol.contact_length_rel * size)
    lift = found & s["lift"]
    driven = (st.g > 0) | st.holds
    nc = np.where(found, s["normal_C"], np.nan)
    ncmin = float(np.nanmin(nc)) if np.isfinite(nc).any() else None
    if not lift.any():
        return LiftoffCheck(True, None, None, None, ncmin, True,
                            "C keeps contact at every θ where the tips push (no liftoff)")
    i = int(np.argmax(lift))
    ang = float(np.degrees(st.thetas[i]))
    e = int(st.edge_A[i]) + 1 if st.edge_A[i] >= 0 else None
    phase = "rolling" if driven[i] else "settling"
    covered = bool(np.all(driven[lift]))
    where = f"{phase}, A on e{e}" if e else phase
    msg = (f"liftoff at {ang:.2f}° ({where}): the tips at {fmt(d_A)} and {fmt(d_A_prime)} "
           f"would push the part only with a negative normal force at C ({nc[i]:.3g} of the weight), i.e. "
           f"lift it off the table"
           + ("; the rolling criterion already rejects this" if phase == "rolling" else
                                  "; the toppling verdict does not check this (settling without the driven "
                                  "mode): raise A or lower A'"))
    return LiftoffCheck(False, ang, e, phase, ncmin, covered, msg)
