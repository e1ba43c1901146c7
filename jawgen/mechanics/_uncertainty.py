"""The uncertainty set the robust checks share: perturbed outlines, stacked poses and per-contact statics.

robust (the toppling verdict and form closure under uncertainty) and pushing (the pushing phase over the same
uncertainty, and liftoff) both evaluate a design on the part the part file admits — vertices anywhere within ε
(the paper's ε, Section 3), friction coefficients in their ranges, the COM in its disc — and both batch the
perturbed outlines into one Pose per vertex count.  What they share lives here, below both (robust imports
pushing), so neither imports the other's private names:

* `vertex_perturbations`, `perturbed_geometry`, `perturbed_outlines`: the sampled vertex moves and the parts
  they give, resting on e1 in the canonical frame (derivations in docs/robustness.md);
* `stack_poses`: many outlines' poses as one Pose (rows one after the other);
* `statics`: the force predicates at given contacts with a friction coefficient per contact and a COM offset
  (rolling.contact_statics generalised; docs/robustness.md, "the corner theorem").

robust re-exports the public names (they are part of its API).  Lengths in mm, angles in radians, body frame.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..constants import tol
from ..errors import InfeasibleGeometry
from ..part import Geometry, convex_hull_ccw
from .heights import Pose
from .radius import rotate
from .rolling import contact_force_direction, solve_balance, unit, wrench

__all__ = ["statics", "perturbed_geometry", "vertex_perturbations", "perturbed_outlines",
           "stack_poses", "range_grid"]


# ------------------------------------------------------------------------------------------------------------
# statics with a friction coefficient per contact and a COM offset, vectorised over any leading axes

def _nonneg(x, strict_first=False):
    floor = tol.force_sign_rel * np.nanmax(np.abs(x), axis=-1, initial=1.0)
    ok = np.all(x >= -floor[..., None], axis=-1) & np.all(np.isfinite(x), axis=-1)
    if strict_first:
        ok &= x[..., 0] > floor
    return ok


def statics(point_A, normal_A, point_P, normal_P, g, alpha_b, alpha_A, alpha_P, stick_tol) -> dict:
    """The force predicates at given A and A' contacts (points relative to C, outward normals, (..., 2)) with
    the COM at horizontal offset g (...) from C and friction half-angles alpha_b (table), alpha_A, alpha_P
    (tips A, A'), all broadcast together.  Weight 1.  Returns bool arrays

    rolls  — the driven mode balances: a > 0, c >= 0, a' >= 0 with A and A' on the cone edges their slip picks
             (A' anywhere in its cone where it sticks, |x'| <= stick_tol) and the table
             force on its left edge;
    holds  — C (left edge) and A' (anywhere in its cone) balance gravity alone;
    jam_possible — C, A' (cone) and a braking A (a > 0, its sliding edge) balance gravity;
    lift   — the tips push (a > 0, a' >= 0 in the driven mode) but only with a NEGATIVE
    normal force at C: the tips
             would lift the part off the table (see pushing.liftoff_check);
    ahead  — settling (g <= 0), C and A' hold the part and it does not roll, and the driven mode balances with
             A's force reversed: the part turns ahead of A (rolling.turns_ahead);
    and `normal_C` (float, NaN where the tips do not push): the largest normal force at C, per unit weight,
    over the driven-mode balances with a > 0, a' >= 0.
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
        floor = tol.force_sign_rel * np.nanmax(np.abs(x), axis=-1, initial=1.0)
        return np.isfinite(x).all(-1) & (x[..., 0] > floor) & (x[..., 2] >= -floor)

    cb = np.cos(alpha_b)
    c_l = np.where(pushing(x_l), x_l[..., 1] * cb, -np.inf)
    c_r = np.where(pushing(x_r), x_r[..., 1] * cb, -np.inf)
    c_cone = np.where(cone, 0.0, -np.inf)                     # A' cone only: c = 0
    c_best = np.where(left, c_l, np.where(right, c_r, np.maximum.reduce([c_l, c_r, c_cone])))
    push = np.isfinite(c_best)
    scale = tol.force_sign_rel * np.maximum(1.0, np.abs(np.where(push, c_best, 0.0)))
    lift = push & (c_best < -scale)
    # the kept motion with A pulling (rolling.turns_ahead): where C and A' hold a settling part, it turns
    # ahead of A
    ahead = np.zeros(shape[:-1], bool)
    need = (np.broadcast_to(g, shape[:-1]) <= 0) & holds & ~rolls
    if need.any():
        y_l, y_r, y_cone = (_nonneg(solve_balance(-W_A, a, b, com), True)
                            for a, b in ((W_C, W_l), (W_C, W_r), (W_l, W_r)))
        ahead = need & np.where(left, y_l, np.where(right, y_r, y_l | y_r | y_cone))
    return {"rolls": rolls, "holds": holds, "jam_possible": with_l | with_r | cone, "lift": lift,
            "normal_C": np.where(push, c_best, np.nan), "ahead": ahead}


# ------------------------------------------------------------------------------------------------------------
# perturbed parts

def perturbed_geometry(geometry: Geometry, delta=None, com_offset=None) -> Geometry:
    """The part with its vertices moved by `delta` (n, 2) and its COM by `com_offset` (2,) (mm, body frame),
    resting on its perturbed edge e1 = v1→v2 and re-expressed in the canonical frame (v1
    at the origin, v2 on +X).

    A vertex moved inside the hull of the others drops out (the part's outline is its convex hull).  Raises
    InfeasibleGeometry when the perturbed part cannot rest on e1 (e1 is no longer a hull edge, or
    the COM is not above it).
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
    if np.any(turn <= tol.part_area_rel * span * span):
        hull = convex_hull_ccw(v, tol.part_snap_rel * span)
        i0 = np.flatnonzero(np.all(np.abs(hull) <= tol.part_snap_rel * span, axis=1))
        if i0.size == 0:
            raise InfeasibleGeometry("the perturbed outline has no vertex v1 (it moved inside the hull)")
        hull = np.roll(hull, -int(i0[0]), axis=0)
        if abs(hull[1, 1]) > tol.part_snap_rel * span or hull[1, 0] <= 0:
            raise InfeasibleGeometry("the perturbed outline does not rest on e1 (v2 moved inside the hull)")
        hull[0] = 0.0
        hull[1, 1] = 0.0
        v = hull
    if np.min(v[:, 1]) < -tol.part_snap_rel * span:
        raise InfeasibleGeometry("the perturbed outline does not rest on e1")
    if not (0.0 < com[0] < v[1, 0]):
        raise InfeasibleGeometry("the perturbed part is not stable on e1 (the COM is not above it)")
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


def stack_poses(poses) -> Pose:
    """One Pose whose rows are the rows of `poses` (all with the same vertex count n), in order: arrays (Σm,
    ...) from poses of m_i rows each.  The contact functions (heights.disc_contact) work row by row, so one
    call on the stacked Pose gives every row what a call on its own pose gives."""
    fields = ("thetas", "pivot", "vertices", "com", "phi")
    return Pose(*(np.concatenate([getattr(q, f) for q in poses]) for f in fields))


def perturbed_outlines(geometry: Geometry, epsilon: float, n_random: int = 24, seed: int = 0) -> list:
    """[(label, perturbed Geometry or None, why not or None)] for every `vertex_perturbations` move
    (ε = epsilon mm, n_random random moves from default_rng(seed)): the part the move gives
    (`perturbed_geometry`), or None and the reason when that part cannot rest on e1.  Built once per report
    and shared by the robust verdict, form closure and pushing checks (their `outlines=` argument)."""
    out = []
    for label, delta in vertex_perturbations(geometry, epsilon, n_random, seed):
        try:
            out.append((label, perturbed_geometry(geometry, delta), None))
        except InfeasibleGeometry as exc:
            out.append((label, None, str(exc)))
    return out


def range_grid(value_range, n: int) -> np.ndarray:
    """n evenly spaced values (n,) of value_range (lo, hi) — a friction coefficient's range — or [lo] (1,)
    where the range is one value: the grids of the sampled checks (robust's settling grid,
    pushing's offset range)."""
    lo, hi = value_range
    return np.linspace(lo, hi, n) if hi > lo else np.array([lo])
