"""Constrained rolling: the force-consistency window of tip A and the rolling height H_i(θ) (paper Section 4.1).

Derivation in docs/mechanics.md.  In short: quasi-statically the part is in force balance under four forces — the
table force at C, the A' force, the A force and gravity (weight normalised to 1).  The intended motion (turn
counter-clockwise about C, C sliding right, each tip sliding along its edge as the kinematics dictate) fixes the
direction of every friction force on the edge of its cone, so only three magnitudes are unknown, fixed by the three
balance equations.  With the A contact at distance w along its edge,

    a·W_A(w) + x1·W_1 + x2·W_2 = −G,        W_A(w) = W_A(0) + w·(0, 0, t × u_A),

and Cramer's rule gives a = N_a / D(w), x1 = N_1(w) / D(w), x2 = N_2(w) / D(w) with N_a constant and D, N_1, N_2 affine
in w.  The mode is consistent iff a > 0, x1 >= 0, x2 >= 0: three half-lines in w, so a window [w_lo, w_hi].  This is
Mason's graphical method with the paper's triangle P0 P1 P2 made exact (the three corners are where two of the lines of
action meet, and the sign tests are the moment tests about them) and with the signs carried, so every sign pattern
(A' left or right of C, A left of C, …) is handled.  H_i(θ) is the lower end of the window expressed as a height
(the lost eqs. (10)-(14)).

Friction directions (MECHANICS.md, derived in docs/mechanics.md): a point of the part at horizontal offset x from C slips
past a fixed-height tip along the edge at θ̇·x / sin φ, whatever the jaw speeds; friction opposes it.  So the force on
the part lies on the counter-clockwise cone edge (inward normal rotated by +α_t) where x/sin φ > 0 and on the clockwise
edge where x/sin φ < 0.  C slides right: the table force lies on the left edge of its cone, (−sin α_b, cos α_b).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["unit", "cross2", "triple", "halfline_intersection", "pair_window", "tip_force_direction",
           "EdgeWindows", "edge_windows", "driven_window", "holding", "closing_height", "pivot_slip_rate"]


def unit(angle) -> np.ndarray:
    """(..., 2) unit vectors at `angle` (rad)."""
    angle = np.asarray(angle, dtype=float)
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def cross2(a, b) -> np.ndarray:
    """z-component of the 2D cross product a × b, (...)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def wrench(point, direction) -> np.ndarray:
    """Planar wrench (f_x, f_z, moment about C) of a unit force along `direction` applied at `point`, (..., 3)."""
    point, direction = np.broadcast_arrays(point, direction)
    return np.concatenate([direction, cross2(point, direction)[..., None]], axis=-1)


def triple(a, b, c) -> np.ndarray:
    """det[a, b, c] (columns) = a · (b × c) for 3-vectors (..., 3)."""
    return np.sum(a * np.cross(b, c), axis=-1)


def halfline_intersection(alphas, betas):
    """{w : α_j + β_j w >= 0 for all j} as (lo, hi) arrays (...); lo > hi means empty.

    alphas, betas: sequences of arrays broadcastable to a common shape.
    """
    alphas = np.broadcast_arrays(*alphas, *betas)
    k = len(alphas) // 2
    a, b = np.stack(alphas[:k]), np.stack(alphas[k:])
    with np.errstate(divide="ignore", invalid="ignore"):
        root = -a / b
    lo = np.max(np.where(b > 0, root, -np.inf), axis=0)
    hi = np.min(np.where(b < 0, root, np.inf), axis=0)
    impossible = np.any((b == 0) & (a < 0), axis=0)
    lo = np.where(impossible, np.inf, lo)
    hi = np.where(impossible, -np.inf, hi)
    return lo, hi


def pair_window(start, tangent, u_A, gen1, gen2, com):
    """Window in w where a·W_A(w) + x1·W_1 + x2·W_2 = −G has a > 0, x1 >= 0, x2 >= 0.

    start, tangent: (..., 2) the A edge's first vertex and unit direction (relative to C); u_A (..., 2) the A force
    direction; gen1, gen2: (point (..., 2), direction (..., 2)) of the two other contact forces; com (..., 2).
    Returns (lo, hi) in w (...); empty where lo > hi.
    """
    k = cross2(tangent, u_A)
    W_A0 = wrench(start, u_A)
    W_1 = wrench(*gen1)
    W_2 = wrench(*gen2)
    minus_G = np.zeros(np.broadcast_shapes(np.shape(com)[:-1], k.shape) + (3,))
    minus_G[..., 1] = 1.0
    minus_G[..., 2] = np.broadcast_to(com[..., 0], minus_G.shape[:-1])
    u1, u2 = W_1[..., :2], W_2[..., :2]
    N_a = triple(minus_G, W_1, W_2)
    D0, D1 = triple(W_A0, W_1, W_2), k * cross2(u1, u2)
    N10, N11 = triple(W_A0, minus_G, W_2), k * (-u2[..., 0])       # (0, 1) × u2 = −u2x
    N20, N21 = triple(W_A0, W_1, minus_G), k * u1[..., 0]          # u1 × (0, 1) = u1x
    s = np.sign(N_a)
    lo, hi = halfline_intersection((s * D0, s * N10, s * N20), (s * D1, s * N11, s * N21))
    degenerate = s == 0                                              # a = 0 forced: A cannot push
    return np.where(degenerate, np.inf, lo), np.where(degenerate, -np.inf, hi)


def tip_force_direction(phi, alpha, slip_sign) -> np.ndarray:
    """Direction (..., 2) of a sliding tip's force on the part: the inward normal φ + π/2 rotated by +α where the
    part slips along +t (slip_sign > 0) and by −α where it slips along −t."""
    return unit(phi + np.pi / 2 + np.where(slip_sign >= 0, alpha, -alpha))


@dataclass(frozen=True, eq=False)
class EdgeWindows:
    """Force windows of tip A on candidate edges, as HEIGHT intervals, shapes (m, k, 2) — the last axis is the part
    of the edge right of C (x_A >= 0, A's force on the counter-clockwise cone edge) and left of C (clockwise edge).

    Three windows, one per pair of the other generators {table, A' ccw, A' cw} (Carathéodory: any balance with a > 0
    uses A and at most two others, and the set of feasible w is an interval, so the union is its hull):
    with_ccw (table + A' on its ccw cone edge), with_cw (table + A' on its cw edge), cone_only (both A' edges, c = 0).
    Heights outside the edge or the side of C are already cut off (empty windows have lo > hi).
    """

    with_ccw: tuple
    with_cw: tuple
    cone_only: tuple


def edge_windows(start, phi, length, aprime_point, aprime_phi, com, alpha_t, alpha_b, alpha_prime=None) -> EdgeWindows:
    """Windows of tip A on edges (start (m, k, 2), phi (m, k), length (m, k)) given the A' contact per θ
    (aprime_point (m, 1, 2), aprime_phi (m, 1)) and the COM (m, 1, 2).  Friction half-angles in radians (scalars or
    arrays broadcast with the rest): alpha_t at A, alpha_prime at A' (default alpha_t), alpha_b at the table."""
    alpha_prime = alpha_t if alpha_prime is None else alpha_prime
    tangent = unit(phi)
    n_ap = aprime_phi + np.pi / 2
    gen_table = (np.zeros(2), np.stack([-np.sin(alpha_b), np.cos(alpha_b)], axis=-1))
    gen_ccw = (aprime_point, unit(n_ap + alpha_prime))
    gen_cw = (aprime_point, unit(n_ap - alpha_prime))
    # Split the edge at C's vertical: x_A(w) = start_x + w cos φ >= 0 on the right part, <= 0 on the left part.
    right_lo, right_hi = halfline_intersection((start[..., 0],), (tangent[..., 0],))
    left_lo, left_hi = halfline_intersection((-start[..., 0],), (-tangent[..., 0],))
    sin_phi = tangent[..., 1]

    def windows(g1, g2):
        out_lo, out_hi = [], []
        for sign, (rlo, rhi) in ((1.0, (right_lo, right_hi)), (-1.0, (left_lo, left_hi))):
            u_A = tip_force_direction(phi, alpha_t, sign)
            lo, hi = pair_window(start, tangent, u_A, g1, g2, com[..., :])
            lo = np.maximum(np.maximum(lo, rlo), 0.0)
            hi = np.minimum(np.minimum(hi, rhi), length)
            out_lo.append(start[..., 1] + lo * sin_phi)
            out_hi.append(start[..., 1] + hi * sin_phi)
        return np.stack(out_lo, axis=-1), np.stack(out_hi, axis=-1)

    return EdgeWindows(windows(gen_table, gen_ccw), windows(gen_table, gen_cw), windows(gen_ccw, gen_cw))


def _hull(*windows):
    lo = np.minimum.reduce([np.where(w[0] <= w[1], w[0], np.inf) for w in windows])
    hi = np.maximum.reduce([np.where(w[0] <= w[1], w[1], -np.inf) for w in windows])
    return lo, hi


def driven_window(win: EdgeWindows, aprime_x, stick_tol):
    """The rolling (driven-mode) window (lo, hi) heights (m, k, 2): A' on the cone edge its slip picks — ccw where the
    A' contact is left of C (x' < 0), cw where right of it — and anywhere in its cone where it sticks (|x'| <= tol)."""
    x = aprime_x[..., None]
    stick = _hull(win.with_ccw, win.with_cw, win.cone_only)
    lo = np.where(x < -stick_tol, win.with_ccw[0], np.where(x > stick_tol, win.with_cw[0], stick[0]))
    hi = np.where(x < -stick_tol, win.with_ccw[1], np.where(x > stick_tol, win.with_cw[1], stick[1]))
    return lo, hi


def holding(aprime_point, aprime_phi, com, alpha_t, alpha_b) -> np.ndarray:
    """(m,) bool: C and A' alone balance gravity (table force on its left cone edge, A' anywhere in its cone).

    Solves [W_C, W_A'ccw, W_A'cw]·x = −G and tests x >= 0.
    """
    n_ap = aprime_phi + np.pi / 2
    W_C = np.broadcast_to(wrench(np.zeros(2), np.array([-np.sin(alpha_b), np.cos(alpha_b)])), aprime_point.shape[:-1] + (3,))
    W_l = wrench(aprime_point, unit(n_ap + alpha_t))
    W_r = wrench(aprime_point, unit(n_ap - alpha_t))
    M = np.stack([W_C, W_l, W_r], axis=-1)
    rhs = np.zeros(aprime_point.shape[:-1] + (3,))
    rhs[..., 1] = 1.0
    rhs[..., 2] = com[..., 0]
    det = np.linalg.det(M)
    ok = np.abs(det) > 1e-14
    x = np.full(rhs.shape, -1.0)
    if np.any(ok):
        x[ok] = np.linalg.solve(M[ok], rhs[ok][..., None])[..., 0]
    scale = np.max(np.abs(x), axis=-1, initial=1.0, keepdims=True)
    return ok & np.all(x >= -1e-12 * scale, axis=-1)


def pivot_slip_rate(aprime_point, aprime_phi) -> np.ndarray:
    """K' = h' + x'·cot φ' = −dx_A'/dθ (mm/rad): how fast C moves right relative to the left jaw per unit turn.

    With the left jaw still or closing (+X), C slides right — the direction the table friction is assumed to oppose —
    whenever K' >= 0.  (For A' on an edge through C, K' = h'/sin²φ' > 0 always.)
    """
    return aprime_point[..., 1] + aprime_point[..., 0] / np.tan(aprime_phi)


def closing_height(start, phi, slip_rate) -> np.ndarray:
    """h_s: tip A on this edge drives the turn forward as the jaws close (ds/dθ < 0) iff its height h > h_s.

    s = x_A − x_A' is the jaw separation; ds/dθ = −h − x_A cot φ + K' with x_A = x_v + (h − z_v) cot φ, which is
    affine in h with slope −1/sin²φ, so ds/dθ < 0 ⟺ h > K' sin²φ − x_v sin φ cos φ + z_v cos²φ.
    """
    s, c = np.sin(phi), np.cos(phi)
    return slip_rate * s * s - start[..., 0] * s * c + start[..., 1] * c * c


# ------------------------------------------------------------------------------------------------------------------
# Direct balance at given contacts (any contact: on an edge or, for a round tip, at a vertex)

def contact_force_direction(point, normal, alpha) -> np.ndarray:
    """Direction (..., 2) of a sliding tip's force on the part at a contact with outward normal `normal`.

    The part slips past the tip along t = (−n_z, n_x) at θ̇·x_p / n_x (x_p the contact's offset from C), so the
    friction force opposes that: the inward normal −n rotated by +α where x_p / n_x > 0, by −α where < 0.
    """
    inward = np.arctan2(-normal[..., 1], -normal[..., 0])
    slip = point[..., 0] / normal[..., 0]
    return unit(inward + np.where(slip >= 0, alpha, -alpha))


def tip_advance_rate(point, normal) -> np.ndarray:
    """dx_centre/dθ (mm/rad) of a tip (centre at fixed height) that stays in contact as the part turns about C:
    −p_z + p_x·n_z/n_x for the contact point p and outward normal n (the same for a flat or a round tip)."""
    return -point[..., 1] + point[..., 0] * normal[..., 1] / normal[..., 0]


def solve_balance(W1, W2, W3, com) -> np.ndarray:
    """Magnitudes x (m, 3) with x1·W1 + x2·W2 + x3·W3 = −G (weight 1 at com (m, 2)); NaN where singular."""
    M = np.stack([W1, W2, W3], axis=-1)
    rhs = np.zeros(W1.shape)
    rhs[..., 1] = 1.0
    rhs[..., 2] = com[..., 0]
    det = np.linalg.det(M)
    scale = np.prod(np.linalg.norm(M, axis=-2), axis=-1)
    ok = np.abs(det) > 1e-12 * np.maximum(scale, 1e-300)
    x = np.full(rhs.shape, np.nan)
    if np.any(ok):
        x[ok] = np.linalg.solve(M[ok], rhs[ok][..., None])[..., 0]
    return x


def _nonneg(x, strict_first=False):
    tol = 1e-12 * np.nanmax(np.abs(x), axis=-1, initial=1.0)
    ok = np.all(x >= -tol[..., None], axis=-1)
    if strict_first:
        ok &= x[..., 0] > tol
    return ok & np.all(np.isfinite(x), axis=-1)


def contact_statics(point_A, normal_A, point_P, normal_P, com, alpha_t, alpha_b, stick_tol):
    """(rolls, holds, jam_possible) (m,) bools at given A and A' contacts (point, outward normal (m, 2)).

    rolls: the driven mode balances with a > 0 (A' on the cone edge its slip picks, anywhere in the cone if it sticks);
    holds: table + A' (anywhere in its cone) alone balance gravity; jam_possible: table + A' cone + A (a > 0) balance.
    """
    W_A = wrench(point_A, contact_force_direction(point_A, normal_A, alpha_t))
    inward_P = np.arctan2(-normal_P[..., 1], -normal_P[..., 0])
    W_l = wrench(point_P, unit(inward_P + alpha_t))
    W_r = wrench(point_P, unit(inward_P - alpha_t))
    W_C = np.broadcast_to(wrench(np.zeros(2), np.array([-np.sin(alpha_b), np.cos(alpha_b)])), W_A.shape)
    with_l = _nonneg(solve_balance(W_A, W_C, W_l, com), True)
    with_r = _nonneg(solve_balance(W_A, W_C, W_r, com), True)
    cone = _nonneg(solve_balance(W_A, W_l, W_r, com), True)
    holds = _nonneg(solve_balance(W_C, W_l, W_r, com))
    x = point_P[..., 0]
    rolls = np.where(x < -stick_tol, with_l, np.where(x > stick_tol, with_r, with_l | with_r | cone))
    return rolls, holds, with_l | with_r | cone
