"""Constrained rolling: the force-consistency window of tip A and the rolling height
H_i(θ) (paper Section 4.1).

Derivation in docs/mechanics.md.  In short: quasi-statically the part is in force balance under four forces —
the table force at C, the A' force, the A force and gravity (weight normalised to 1).  The intended motion
(turn counter-clockwise about C, C sliding right, each tip sliding along its edge as the kinematics dictate)
fixes the direction of every friction force on the edge of its cone, so only three magnitudes are unknown,
fixed by the three balance equations.  With the A contact at distance w along its edge,

    a·W_A(w) + x1·W_1 + x2·W_2 = −G,        W_A(w) = W_A(0) + w·(0, 0, t × u_A),

and Cramer's rule gives a = N_a / D(w), x1 = N_1(w) / D(w), x2 = N_2(w) / D(w) with N_a constant and D, N_1,
N_2 affine in w.  The mode is consistent iff a > 0, x1 >= 0, x2 >= 0: three half-lines in w, so a window
[w_lo, w_hi].  This is Mason's graphical method with the paper's triangle P0 P1 P2 made exact (the three
corners are where two of the lines of action meet, and the sign tests are the moment tests about them) and
with the signs carried, so every sign pattern (A' left or right of C, A left of C, …) is handled.  H_i(θ) is
the lower end of the window expressed as a height (the lost eqs. (10)-(14)).

Friction directions (MECHANICS.md, derived in docs/mechanics.md): a point of the part at horizontal offset x
from C slips past a fixed-height tip along the edge at θ̇·x / sin φ, whatever the jaw speeds; friction opposes
it.  So the force on the part lies on the counter-clockwise cone edge (inward normal rotated by +α_t) where
x/sin φ > 0 and on the clockwise edge where x/sin φ < 0.  C slides right: the table force lies on the left
edge of its cone, (−sin α_b, cos α_b).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import tol

__all__ = ["unit", "cross2", "triple", "halfline_intersection", "pair_window", "tip_force_direction",
           "EdgeWindows", "edge_windows", "driven_window", "holding", "closing_height", "pivot_slip_rate",
           "DRIVE_SPEEDS", "pivot_drift", "table_sign", "pivot_rolls", "pivot_window_terms", "TipTerms",
           "tip_terms", "window_terms", "height_windows", "window_hull", "stacked_hull",
           "stacked_driven_window", "turns_ahead", "reversed_tip"]

#: jaw speeds (v_L, v_R) per unit speed, left jaw towards +X, right jaw towards −X, for
#: the drives that fix them
DRIVE_SPEEDS = {"symmetric": (1.0, 1.0), "left-fixed": (0.0, 1.0), "right-fixed": (1.0, 0.0)}


def pivot_drift(drive: str, rate_A, rate_P) -> np.ndarray:
    """ċ·(−ds/dθ)/v: the pivot's velocity along the table times the closing rate −ds/dθ (mm/rad per unit jaw
    speed), whose sign (where −ds/dθ > 0) is the sign of ċ (docs/mechanics.md §4, "the jaw drive").

    With the left tip's centre at x_C + x'(θ) moving at v_L and the right one's at x_C + x_A(θ) moving at
    −v_R, θ̇ = (v_L + v_R)/(−ds/dθ) and ċ = v_L + θ̇·K' with K' = −dx'/dθ, so ċ·(−ds/dθ) = v_L·K_A + v_R·K'
    with K_A = −dx_A/dθ.  rate_A = dx_A/dθ, rate_P = dx'/dθ (`tip_advance_rate`), arrays
    (...).  Not for drive "any".
    """
    v_L, v_R = DRIVE_SPEEDS[drive]
    return v_L * -np.asarray(rate_A, float) + v_R * -np.asarray(rate_P, float)


def table_sign(drive: str, rate_A, rate_P, tol: float) -> np.ndarray:
    """Which edge of its cone the table force lies on (...): +1 the left edge (C slides right, ċ > 0), −1 the
    right edge (ċ < 0), 0 anywhere in it (|ċ·(−ds/dθ)| <= tol mm/rad: C sticks).  Drive "any" (every split of
    the closing speed) keeps the left edge everywhere; its `pivot_slip` criterion rejects the angles where
    that fails. Where the jaws do not turn the part forward (−ds/dθ <= 0, the `closing` criterion fails)
    the left edge is kept."""
    shape = np.broadcast_shapes(np.shape(rate_A), np.shape(rate_P))
    if drive == "any":
        return np.ones(shape)
    drift = pivot_drift(drive, rate_A, rate_P)
    closing = np.asarray(rate_P, float) - np.asarray(rate_A, float) > 0     # −ds/dθ > 0: else `closing` fails
    return np.where(~closing | (drift > tol), 1.0, np.where(drift < -tol, -1.0, 0.0))


def pivot_rolls(point_A, normal_A, com, alpha_t, alpha_b) -> np.ndarray:
    """(m,) bool: tip A alone turns the part about a sticking pivot C (A' off the part): A's force on the cone
    edge its slip picks (`contact_force_direction`), the table force anywhere in its cone, gravity (weight 1
    at com (m, 2)) balance with a > 0 and C pressed on the table.  By Carathéodory the table force is a
    non-negative mix of its two cone edges, so this is one 3×3 system [W_A, W_C left, W_C right]·x = −G with
    x >= 0, x_A > 0 (docs/mechanics.md §4, "one jaw still")."""
    W_A = wrench(point_A, contact_force_direction(point_A, normal_A, alpha_t))
    C_l = np.broadcast_to(wrench(np.zeros(2), np.array([-np.sin(alpha_b), np.cos(alpha_b)])), W_A.shape)
    C_r = np.broadcast_to(wrench(np.zeros(2), np.array([np.sin(alpha_b), np.cos(alpha_b)])), W_A.shape)
    return _nonneg(solve_balance(W_A, C_l, C_r, com), True)


def pivot_window_terms(com, alpha_b, nd: int):
    """The `height_windows` terms (A, B, degenerate) of `pivot_rolls` for tip A on an edge: the generator pair
    is the table cone's two edges (both at C), com (..., 2); the windows (lo, hi) are the A
    heights of `pivot_rolls`."""
    tx, tz = np.sin(alpha_b), np.cos(alpha_b)
    zero = 0.0 * tz
    W1 = [np.asarray(v, float)[None] for v in (-tx, tz, zero)]
    W2 = [np.asarray(v, float)[None] for v in (tx, tz, zero)]
    return _pair_terms(W1, W2, com[..., 0], nd)


def unit(angle) -> np.ndarray:
    """(..., 2) unit vectors at `angle` (rad)."""
    angle = np.asarray(angle, dtype=float)
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def cross2(a, b) -> np.ndarray:
    """z-component of the 2D cross product a × b, (...)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def wrench(point, direction) -> np.ndarray:
    """Planar wrench (f_x, f_z, moment about C) of a unit force along
    `direction` applied at `point`, (..., 3)."""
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

    start, tangent: (..., 2) the A edge's first vertex and unit direction (relative to C); u_A (..., 2) the A
    force direction; gen1, gen2: (point (..., 2), direction (..., 2)) of the two other contact forces; com
    (..., 2). Returns (lo, hi) in w (...); empty where lo > hi.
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
    """Direction (..., 2) of a sliding tip's force on the part: the inward normal φ + π/2 rotated by +α where
    the part slips along +t (slip_sign > 0) and by −α where it slips along −t."""
    return unit(phi + np.pi / 2 + np.where(slip_sign >= 0, alpha, -alpha))


@dataclass(frozen=True, eq=False)
class EdgeWindows:
    """Force windows of tip A on candidate edges, as HEIGHT intervals, shapes (m, k, 2) — the last axis is the
    part of the edge right of C (x_A >= 0, A's force on the counter-clockwise cone edge) and
    left of C (clockwise edge).

    Three windows, one per pair of the other generators {table, A' ccw, A' cw} (Carathéodory: any balance with
    a > 0 uses A and at most two others, and the set of feasible w is an interval, so the union is its hull):
    with_ccw (table + A' on its ccw cone edge), with_cw (table + A' on its cw edge), cone_only (both A' edges,
    c = 0). Heights outside the edge or the side of C are already cut off (empty windows have lo > hi).
    """

    with_ccw: tuple
    with_cw: tuple
    cone_only: tuple


def _lead(x, nd: int) -> np.ndarray:
    """x as an array of exactly `nd` dimensions (leading axes of length 1 added)."""
    x = np.asarray(x, dtype=float)
    return x.reshape((1,) * (nd - x.ndim) + x.shape)


def _pair_terms(W1, W2, com_x, nd: int):
    """The generator-pair terms of `pair_window` for pairs of wrenches W1, W2 (3 components
    each, arrays (P, ...)).

    With −G = (0, 1, g) (g = com_x, (...)), returns (A, B, degenerate): A (3 half-lines × 3 components) and B
    (3 half-lines), arrays (P, ...), such that for tip A's wrench W_A0 = (u, start × u) and k = t × u the
    half-lines of `pair_window` are α_j + β_j w >= 0 with −α_j = W_A0 · A_j and β_j = k·B_j (the sign s = sign
    N_a folded in), and degenerate (P, ...) where N_a = 0.  Every product is the one `triple` (np.cross, then
    the sum) forms, so the windows are bit-identical to `pair_window`'s.
    """
    a0, a1, a2 = W1
    b0, b1, b2 = W2
    g = _lead(com_x, nd)[None]
    c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0       # W_1 × W_2 (np.cross's order)
    s = np.sign((0.0 * c0 + c1) + g * c2)                                    # N_a = (−G) · (W_1 × W_2)
    ms = -s
    # (−G) × W_2 = (b2 − g b1, g b0, −b0) and W_1 × (−G) = (a1 g − a2, −a0 g, a0), each
    # with np.cross's products
    A = ((ms * c0, ms * c1, ms * c2),
         (ms * (b2 - g * b1), ms * (g * b0 - 0.0 * b2), ms * (0.0 * b1 - b0)),
         (ms * (a1 * g - a2), ms * (a2 * 0.0 - a0 * g), ms * (a0 - a1 * 0.0)))
    # D1/k = u1 × u2, N11/k = −u2x, N21/k = u1x
    B = (s * c2, s * -b0, s * a0)
    return A, B, s == 0


@dataclass(frozen=True, eq=False)
class TipTerms:
    """What `pair_window` needs of tip A's edges for both cone edges of A, independent of A' (arrays (2, 1,
    ...) over side (right of C: ccw cone edge; left of C: cw edge) × pair × element; sz, tz (...)): u_A = (ux,
    uz), k = t × u_A, wm = start × u_A, and the edge's w range on each side, side_lo/side_hi (mm along the
    edge; sz the first vertex's height, tz = sin φ, so a w is the height sz + w·tz).  zero_slope: some k is
    (nearly) 0; k_positive: every k > 0. Made by `tip_terms` once per θ grid and edge set (toppling's graph
    frame) and combined with the A'-dependent `window_terms` by `height_windows`: the windows of Section 4.1
    (docs/mechanics.md) without recomputing A's part."""

    ux: np.ndarray
    uz: np.ndarray
    k: np.ndarray
    wm: np.ndarray
    sz: np.ndarray
    tz: np.ndarray
    side_lo: np.ndarray
    side_hi: np.ndarray
    zero_slope: bool
    k_positive: bool


def tip_terms(sx, sz, phi, length, alpha_t, nd: int | None = None) -> TipTerms:
    """`TipTerms` of edges with first vertex (sx, sz) (mm) relative to C, direction phi (rad) and length (mm),
    arrays (...), friction half-angle alpha_t at A (rad), broadcast to `nd` dimensions (default: theirs)."""
    if nd is None:
        nd = max(np.ndim(sx), np.ndim(sz), np.ndim(phi), np.ndim(length), np.ndim(alpha_t))
    sx, sz, phi, length, alpha_t = (_lead(v, nd) for v in (sx, sz, phi, length, alpha_t))
    tx, tz = np.cos(phi), np.sin(phi)
    base = phi + np.pi / 2
    ang = np.stack(np.broadcast_arrays(base + alpha_t, base + -alpha_t))  # tip_force_direction, slip +t / −t
    ux, uz = np.cos(ang)[:, None], np.sin(ang)[:, None]                    # (2, 1, ...)
    k = tx * uz - tz * ux                                                  # t × u_A
    wm = sx * uz - sz * ux                                                 # start × u_A
    # the edge (0 <= w <= length) and the side of C: x_A(w) = sx + w cos φ >= 0 (right) or <= 0 (left)
    with np.errstate(divide="ignore", invalid="ignore"):
        r0 = -sx / tx
    side_lo = np.stack([np.where(tx > 0, r0, -np.inf), np.where(tx < 0, r0, -np.inf)])
    side_hi = np.stack([np.where(tx < 0, r0, np.inf), np.where(tx > 0, r0, np.inf)])
    if np.any(tx == 0):
        flat = tx == 0
        cut = np.stack(np.broadcast_arrays(flat & (sx < 0), flat & (sx > 0)))
        side_lo = np.where(cut, np.inf, side_lo)
        side_hi = np.where(cut, -np.inf, side_hi)
    side_lo = np.maximum(side_lo, 0.0)[:, None]
    side_hi = np.minimum(side_hi, length)[:, None]
    # else k·B_j = 0 only where B_j = 0 (no underflow: |B_j| >= 1e-280)
    zero_slope = bool(np.any(np.abs(k) < tol.zero_slope))
    return TipTerms(ux, uz, k, wm, sz, tz, side_lo, side_hi, zero_slope, bool(np.all(k > 0)))


def reversed_tip(tip: TipTerms) -> TipTerms:
    """`tip_terms` of the same edges with A's force reversed (A pulling): `height_windows` of it are the
    heights where the balance needs A to pull (`turns_ahead` on an edge; the half-lines with
    a = N_a/D < 0)."""
    return TipTerms(-tip.ux, -tip.uz, -tip.k, -tip.wm, tip.sz, tip.tz, tip.side_lo, tip.side_hi,
                    tip.zero_slope, False)


def height_windows(tip: TipTerms, A, B, degenerate):
    """Height windows (lo, hi) (mm, contact heights), arrays (2, P, ...): side (right of C, left of
    C) × generator pair × element; empty where lo > hi.

    tip from `tip_terms`, A, B, degenerate from `_pair_terms` (`window_terms`, `pivot_window_terms`).  This is
    `pair_window` for both cone edges of A, cut to the edge and the side of C and expressed as heights — the
    arithmetic of `edge_windows`, once for all pairs.  The half-line w >= root (β_j > 0) or w <= root
    (β_j < 0) is taken where it applies (`where=`); with k = t × u_A > 0 (|k| = cos α) the sign of β_j = k·B_j
    is that of B_j, so the masks are those of the small B_j arrays.
    """
    nd = tip.ux.ndim
    big = tuple(_lead(v, nd) for row in A for v in row)
    ux, uz, k, wm = tip.ux, tip.uz, tip.k, tip.wm
    shape = np.broadcast_shapes(ux.shape, big[0].shape, tip.side_lo.shape)
    # the edge and the side of C (order-free maximum)
    lo = np.array(np.broadcast_to(tip.side_lo, shape))
    hi = np.array(np.broadcast_to(tip.side_hi, shape))
    k_positive = tip.k_positive
    num, tmp = np.empty(shape), np.empty(shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        for j in range(3):
            np.multiply(ux, big[3 * j], out=num)
            np.multiply(uz, big[3 * j + 1], out=tmp)
            num += tmp
            np.multiply(wm, big[3 * j + 2], out=tmp)
            num += tmp                                                   # −α_j = −s·(W_A0 · ...), as `triple`
            Bj = _lead(B[j], nd)
            den = np.multiply(k, Bj, out=tmp)                            # β_j
            root = np.divide(num, den, out=num)
            # β_j = 0 (or underflow) possible
            exact_zero = tip.zero_slope or np.any(np.abs(B[j]) < tol.underflow_floor)
            if k_positive and not exact_zero:
                up, down = Bj > 0, Bj < 0
            else:
                up, down = den > 0, den < 0
            np.maximum(lo, root, out=lo, where=np.broadcast_to(up, shape))
            np.minimum(hi, root, out=hi, where=np.broadcast_to(down, shape))
            if exact_zero:
                # α_j < 0 with β_j = 0: empty (num is the root now; recompute the sign of −α_j)
                n0 = (ux * big[3 * j] + uz * big[3 * j + 1]) + wm * big[3 * j + 2]
                bad = (k * Bj == 0) & (n0 > 0)
                lo = np.where(bad, np.inf, lo)
                hi = np.where(bad, -np.inf, hi)
    if np.any(degenerate):                                                  # a = 0 forced: A cannot push
        lo = np.where(degenerate, np.inf, lo)
        hi = np.where(degenerate, -np.inf, hi)
    with np.errstate(invalid="ignore"):                               # inf · 0 on a flat edge: NaN, empty
        lo *= tip.tz
        lo += tip.sz
        hi *= tip.tz
        hi += tip.sz
    return lo, hi


def window_terms(aprime_point, aprime_phi, com, alpha_t, alpha_b, alpha_prime, nd):
    """The A'-dependent terms (A, B, degenerate) of `edge_windows`' three generator pairs — (table, A' ccw),
    (table, A' cw), (A' ccw, A' cw) — as `_pair_terms` gives them, arrays (3 pairs, ...) broadcast to `nd`
    dimensions: A' contact point (..., 2) mm relative to C and its edge direction aprime_phi (...) rad, the
    COM (..., 2) mm, friction half-angles (rad) at A (alpha_t, unused: A's side is in `TipTerms`), the table
    (alpha_b, signed: < 0 the right cone edge) and A' (alpha_prime).  `height_windows(tip_terms(...),
    *window_terms(...))` is `edge_windows` (paper Section 4.1, the driven-mode balance)."""
    n_ap = aprime_phi + np.pi / 2
    ang = np.stack(np.broadcast_arrays(*(_lead(v, nd) for v in (n_ap + alpha_prime, n_ap - alpha_prime))))
    dx, dz = np.cos(ang), np.sin(ang)                                 # unit(n_ap ± α'), (2, ...)
    px, pz = _lead(aprime_point[..., 0], nd), _lead(aprime_point[..., 1], nd)
    mom = px * dz - pz * dx                                           # wrench(aprime_point, ·)
    tx, tz = _lead(-np.sin(alpha_b), nd), _lead(np.cos(alpha_b), nd)
    t2 = 0.0 * tz - 0.0 * tx                                          # the table force acts at C
    W1 = [np.stack(np.broadcast_arrays(t, t, c[0])) for t, c in ((tx, dx), (tz, dz), (t2, mom))]
    W2 = [np.stack(np.broadcast_arrays(c[0], c[1], c[1])) for c in (dx, dz, mom)]
    return _pair_terms(W1, W2, com[..., 0], nd)


def edge_windows(start, phi, length, aprime_point, aprime_phi, com, alpha_t,
                 alpha_b, alpha_prime=None) -> EdgeWindows:
    """Windows of tip A on edges (start (m, k, 2), phi (m, k), length (m, k)) given the A' contact per θ
    (aprime_point (m, 1, 2), aprime_phi (m, 1)) and the COM (m, 1, 2).  Friction half-angles in radians
    (scalars or arrays broadcast with the rest): alpha_t at A, alpha_prime at A' (default alpha_t),
    alpha_b at the table."""
    alpha_prime = alpha_t if alpha_prime is None else alpha_prime
    lo, hi = _edge_windows_stacked(start, phi, length, aprime_point, aprime_phi, com,
                                   alpha_t, alpha_b, alpha_prime)
    side = lambda x, j: np.stack([x[0, j], x[1, j]], axis=-1)
    return EdgeWindows(*((side(lo, j), side(hi, j)) for j in range(3)))


def _edge_windows_stacked(start, phi, length, aprime_point, aprime_phi, com, alpha_t, alpha_b, alpha_prime):
    """`edge_windows` as two arrays (lo, hi) (2 sides, 3 pairs, ...)."""
    start = np.asarray(start, dtype=float)
    nd = max(start.ndim - 1, np.ndim(phi), np.ndim(length), np.ndim(aprime_phi), np.ndim(com) - 1,
             np.ndim(aprime_point) - 1, np.ndim(alpha_t), np.ndim(alpha_b), np.ndim(alpha_prime))
    A, B, degenerate = window_terms(aprime_point, aprime_phi, com, alpha_t, alpha_b, alpha_prime, nd)
    return height_windows(tip_terms(start[..., 0], start[..., 1], phi, length, alpha_t, nd), A, B, degenerate)


def window_hull(*windows):
    """The hull (lo, hi) of height windows, each (lo, hi) of one shape: the lowest lo and highest hi of the
    non-empty ones (±inf, i.e. lo > hi, where all are empty).  The feasible contact heights of a balance that
    may use any of the windows' generator pairs form an interval (Carathéodory), so it is their hull
    (jamming.jam_window, the sticking A' of `driven_window`)."""
    lo = np.minimum.reduce([np.where(w[0] <= w[1], w[0], np.inf) for w in windows])
    hi = np.maximum.reduce([np.where(w[0] <= w[1], w[1], -np.inf) for w in windows])
    return lo, hi


def stacked_hull(lo, hi):
    """`window_hull` over the pair axis (axis 1) of stacked windows (lo, hi) (2 sides, 3 pairs, ...) of
    `height_windows` → (lo, hi) (2, ...), mm; empty where lo > hi: the jamming window of
    Section 4.2 per side."""
    valid = lo <= hi
    return np.min(np.where(valid, lo, np.inf), axis=1), np.max(np.where(valid, hi, -np.inf), axis=1)


def driven_window(win: EdgeWindows, aprime_x, stick_tol):
    """The rolling (driven-mode) window (lo, hi) heights (m, k, 2): A' on the cone edge its slip picks — ccw
    where the A' contact is left of C (x' < 0), cw where right of it — and anywhere in its cone where it
    sticks (|x'| <= tol)."""
    x = aprime_x[..., None]
    stick = window_hull(win.with_ccw, win.with_cw, win.cone_only)
    lo = np.where(x < -stick_tol, win.with_ccw[0], np.where(x > stick_tol, win.with_cw[0], stick[0]))
    hi = np.where(x < -stick_tol, win.with_ccw[1], np.where(x > stick_tol, win.with_cw[1], stick[1]))
    return lo, hi


def stacked_driven_window(lo, hi, hull, aprime_x, stick_tol):
    """`driven_window` on stacked windows (lo, hi) (2 sides, 3 pairs, ...) of `height_windows` with their
    `stacked_hull` (2, ...): (lo, hi) (2, ...) mm, the rolling window of Section 4.1 for the A' contact at
    horizontal offset aprime_x (...) mm from C (|x'| <= stick_tol mm: A' sticks, anywhere in its cone)."""
    left, right = aprime_x < -stick_tol, aprime_x > stick_tol
    d_lo = np.where(left, lo[:, 0], np.where(right, lo[:, 1], hull[0]))
    d_hi = np.where(left, hi[:, 0], np.where(right, hi[:, 1], hull[1]))
    return d_lo, d_hi


def holding(aprime_point, aprime_phi, com, alpha_t, alpha_b) -> np.ndarray:
    """(m,) bool: C and A' alone balance gravity (table force on its left cone edge, A' anywhere in its cone).

    Solves [W_C, W_A'ccw, W_A'cw]·x = −G and tests x >= 0.
    """
    n_ap = aprime_phi + np.pi / 2
    W_C = np.broadcast_to(wrench(np.zeros(2), np.array([-np.sin(alpha_b), np.cos(alpha_b)])),
                          aprime_point.shape[:-1] + (3,))
    W_l = wrench(aprime_point, unit(n_ap + alpha_t))
    W_r = wrench(aprime_point, unit(n_ap - alpha_t))
    M = np.stack([W_C, W_l, W_r], axis=-1)
    rhs = np.zeros(aprime_point.shape[:-1] + (3,))
    rhs[..., 1] = 1.0
    rhs[..., 2] = com[..., 0]
    det = np.linalg.det(M)
    ok = np.abs(det) > tol.holding_det
    x = np.full(rhs.shape, -1.0)
    if np.any(ok):
        x[ok] = np.linalg.solve(M[ok], rhs[ok][..., None])[..., 0]
    scale = np.max(np.abs(x), axis=-1, initial=1.0, keepdims=True)
    return ok & np.all(x >= -tol.force_sign_rel * scale, axis=-1)


def pivot_slip_rate(aprime_point, aprime_phi) -> np.ndarray:
    """K' = h' + x'·cot φ' = −dx_A'/dθ (mm/rad): how fast C moves right relative to the
    left jaw per unit turn.

    With the left jaw still or closing (+X), C slides right — the direction the table friction is assumed to
    oppose — whenever K' >= 0.  (For A' on an edge through C, K' = h'/sin²φ' > 0 always.)
    """
    return aprime_point[..., 1] + aprime_point[..., 0] / np.tan(aprime_phi)


def closing_height(start, phi, slip_rate) -> np.ndarray:
    """h_s: tip A on this edge drives the turn forward as the jaws close (ds/dθ < 0) iff its height h > h_s.

    s = x_A − x_A' is the jaw separation; ds/dθ = −h − x_A cot φ + K' with x_A = x_v + (h − z_v) cot φ, which
    is affine in h with slope −1/sin²φ, so ds/dθ < 0 ⟺ h > K' sin²φ − x_v sin φ cos φ + z_v cos²φ.
    """
    s, c = np.sin(phi), np.cos(phi)
    return slip_rate * s * s - start[..., 0] * s * c + start[..., 1] * c * c


# ------------------------------------------------------------------------------------------------------------
# Direct balance at given contacts (any contact: on an edge or, for a round tip, at a vertex)

def contact_force_direction(point, normal, alpha) -> np.ndarray:
    """Direction (..., 2) of a sliding tip's force on the part at a contact with outward normal `normal`.

    The part slips past the tip along t = (−n_z, n_x) at θ̇·x_p / n_x (x_p the contact's offset from C), so
    the friction force opposes that: the inward normal −n rotated by +α where x_p / n_x > 0, by −α where < 0.
    """
    inward = np.arctan2(-normal[..., 1], -normal[..., 0])
    slip = point[..., 0] / normal[..., 0]
    return unit(inward + np.where(slip >= 0, alpha, -alpha))


def tip_advance_rate(point, normal) -> np.ndarray:
    """dx_centre/dθ (mm/rad) of a tip (centre at fixed height) that stays in contact as the part turns about
    C: −p_z + p_x·n_z/n_x for the contact point p and outward normal n (the same for a
    flat or a round tip)."""
    return -point[..., 1] + point[..., 0] * normal[..., 1] / normal[..., 0]


def solve_balance(W1, W2, W3, com) -> np.ndarray:
    """Magnitudes x (m, 3) with x1·W1 + x2·W2 + x3·W3 = −G (weight 1 at com (m, 2)); NaN where singular."""
    M = np.stack([W1, W2, W3], axis=-1)
    rhs = np.zeros(W1.shape)
    rhs[..., 1] = 1.0
    rhs[..., 2] = com[..., 0]
    det = np.linalg.det(M)
    scale = np.prod(np.linalg.norm(M, axis=-2), axis=-1)
    ok = np.abs(det) > tol.singular_rel * np.maximum(scale, tol.divisor_floor)
    x = np.full(rhs.shape, np.nan)
    if np.any(ok):
        x[ok] = np.linalg.solve(M[ok], rhs[ok][..., None])[..., 0]
    return x


def _nonneg(x, strict_first=False):
    floor = tol.force_sign_rel * np.nanmax(np.abs(x), axis=-1, initial=1.0)
    ok = np.all(x >= -floor[..., None], axis=-1)
    if strict_first:
        ok &= x[..., 0] > floor
    return ok & np.all(np.isfinite(x), axis=-1)


#: the columns of the four systems of `contact_statics` in [W_A, W_C, W_A'ccw, W_A'cw]: with_l, with_r, cone,
#: holds
_STATICS_COLUMNS = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])


def _solve_stacked(W, columns, com_x) -> np.ndarray:
    """`solve_balance` of the systems whose columns are W[columns[s]] (W (q, m, 3),
    columns (S, 3)): x (S, m, 3).

    The same matrices, determinant test and LAPACK solve as `solve_balance` (each matrix is solved on its own,
    so the result is bit-identical), built by one gather instead of one stack per system."""
    M = np.moveaxis(W[columns], 1, -1)                                 # (S, m, 3, 3), columns last
    rhs = np.zeros(M.shape[:-1])
    rhs[..., 1] = 1.0
    rhs[..., 2] = com_x
    det = np.linalg.det(M)
    norms = np.sqrt(np.add.reduce(W * W, axis=-1))[columns]            # column norms (S, 3, m)
    scale = (norms[:, 0] * norms[:, 1]) * norms[:, 2]
    ok = np.abs(det) > tol.singular_rel * np.maximum(scale, tol.divisor_floor)
    if ok.all():
        return np.linalg.solve(M, rhs[..., None])[..., 0]
    x = np.full(rhs.shape, np.nan)
    if np.any(ok):
        x[ok] = np.linalg.solve(M[ok], rhs[ok][..., None])[..., 0]
    return x


def _nonneg_fast(x, strict_first=False):
    """`_nonneg` for x (..., 3); the NaN-aware maximum only where a system was singular."""
    ax = np.abs(x)
    finite = np.isfinite(x).all(axis=-1)
    floor = tol.force_sign_rel * (np.max(ax, axis=-1, initial=1.0) if finite.all()
                                  else np.nanmax(ax, axis=-1, initial=1.0))
    ok = (x >= -floor[..., None]).all(axis=-1)
    if strict_first:
        ok &= x[..., 0] > floor
    return ok & finite


def contact_statics(point_A, normal_A, point_P, normal_P, com, alpha_t, alpha_b, stick_tol, table=None,
                    a_sign: float = 1.0):
    """(rolls, holds, jam_possible) (m,) bools at given A and A' contacts (point, outward normal (m, 2)).

    rolls: the driven mode balances with a > 0 (A' on the cone edge its slip picks, anywhere in the cone if it
    sticks); holds: table + A' (anywhere in its cone) alone balance gravity; jam_possible: table + A' cone + A
    (a > 0) balance. table (m,): the table force's cone edge per row (`table_sign`: +1 left, the default; −1
    right; 0 anywhere in the cone, where the balances may use both edges: by Carathéodory the systems with the
    table's two edges are added). The 3×3 systems (`solve_balance`) are solved in one batch, each matrix on
    its own (bit-identical). a_sign = −1 reverses A's force (A would pull): its `rolls` is "the contacts-kept
    motion balances only with A pulling", i.e. the part turns ahead of A (`turns_ahead`).
    """
    if table is None or np.all(np.asarray(table) > 0):
        return _contact_statics(point_A, normal_A, point_P, normal_P, com, alpha_t, alpha_b, stick_tol,
                                a_sign)
    shape = np.broadcast_shapes(*(np.shape(v)[:-1] for v in (point_A, normal_A, point_P, normal_P, com)))
    table = np.broadcast_to(table, shape)
    full = lambda v: np.broadcast_to(np.asarray(v, float), shape + (2,))
    pA, nA, pP, nP, cm = (full(v) for v in (point_A, normal_A, point_P, normal_P, com))
    out = [np.zeros(shape, bool) for _ in range(3)]
    for edge, rows in ((1.0, table > 0), (-1.0, table < 0), (0.0, table == 0)):
        if not rows.any():
            continue
        args = (pA[rows], nA[rows], pP[rows], nP[rows], cm[rows], alpha_t)
        if edge != 0:
            res = _contact_statics(*args, edge * alpha_b, stick_tol, a_sign)
        else:
            res = _sticking_statics(*args, alpha_b, stick_tol, a_sign)
        for o, r in zip(out, res, strict=True):
            o[rows] = r
    return tuple(out)


def turns_ahead(point_A, normal_A, point_P, normal_P, com, alpha_t, alpha_b, stick_tol,
                table=None) -> np.ndarray:
    """(m,) bool: the contacts-kept motion (C on the table, A and A' on the part, the friction edges its
    kinematics pick) balances only with A PULLING (a < 0, c >= 0, a' >= 0): gravity turns the part faster than
    the jaws do, so it turns ahead of A — a settling part held by C and A' (`holding`) that the jaws need not
    drive (docs/mechanics.md §6).  Arguments as `contact_statics`."""
    return contact_statics(point_A, normal_A, point_P, normal_P, com, alpha_t, alpha_b, stick_tol, table,
                           a_sign=-1.0)[0]


def _sticking_statics(point_A, normal_A, point_P, normal_P, com, alpha_t, alpha_b, stick_tol, a_sign=1.0):
    """`contact_statics` with the table force anywhere in its cone (C sticks): each balance uses at most three
    of its generators (Carathéodory), so it is the union of the left-edge and right-edge systems and those
    that use both table edges: (A, C left, C right) for rolls and jams, (C left, C right, A'
    ccw / cw) for holds."""
    left = _contact_statics(point_A, normal_A, point_P, normal_P, com, alpha_t, alpha_b, stick_tol, a_sign)
    right = _contact_statics(point_A, normal_A, point_P, normal_P, com, alpha_t, -alpha_b, stick_tol, a_sign)
    W_A = wrench(point_A, a_sign * contact_force_direction(point_A, normal_A, alpha_t))
    inward_P = np.arctan2(-normal_P[..., 1], -normal_P[..., 0])
    W_l, W_r = wrench(point_P, unit(inward_P + alpha_t)), wrench(point_P, unit(inward_P - alpha_t))
    C_l = np.broadcast_to(wrench(np.zeros(2), np.array([-np.sin(alpha_b), np.cos(alpha_b)])), W_A.shape)
    C_r = np.broadcast_to(wrench(np.zeros(2), np.array([np.sin(alpha_b), np.cos(alpha_b)])), W_A.shape)
    by_A = _nonneg(solve_balance(W_A, C_l, C_r, com), True)
    by_C = _nonneg(solve_balance(C_l, C_r, W_l, com)) | _nonneg(solve_balance(C_l, C_r, W_r, com))
    rolls, holds, jams = (l | r for l, r in zip(left, right, strict=True))
    return rolls | by_A, holds | by_C, jams | by_A


def _contact_statics(point_A, normal_A, point_P, normal_P, com, alpha_t, alpha_b, stick_tol, a_sign=1.0):
    """`contact_statics` with the table force on the edge (−sin α_b, cos α_b) of its
    cone (α_b < 0: the right edge), α_b scalar or (m,); A's force reversed where a_sign < 0."""
    pA, nA, pP, nP = (np.asarray(v, dtype=float) for v in (point_A, normal_A, point_P, normal_P))
    shape = np.broadcast_shapes(pA.shape, nA.shape, pP.shape, nP.shape)
    # directions: contact_force_direction at A; the two cone edges at A' (inward normal ± α)
    slip = pA[..., 0] / nA[..., 0]
    inward_A = np.arctan2(-nA[..., 1], -nA[..., 0])
    inward_P = np.arctan2(-nP[..., 1], -nP[..., 0])
    turn = 0.0 if a_sign > 0 else np.pi                                  # A pulling: its force reversed
    ang = np.stack(np.broadcast_arrays(inward_A + np.where(slip >= 0, alpha_t, -alpha_t) + turn,
                                       inward_P + alpha_t, inward_P - alpha_t))
    dx, dz = np.cos(ang), np.sin(ang)
    px = np.stack(np.broadcast_arrays(pA[..., 0], pP[..., 0], pP[..., 0]))
    pz = np.stack(np.broadcast_arrays(pA[..., 1], pP[..., 1], pP[..., 1]))
    W = np.empty((4,) + shape[:-1] + (3,))
    W[0::2, ..., 0], W[0::2, ..., 1], W[0::2, ..., 2] = dx[:2], dz[:2], (px * dz - pz * dx)[:2]     # A, A'ccw
    W[3, ..., 0], W[3, ..., 1], W[3, ..., 2] = dx[2], dz[2], (px[2] * dz[2] - pz[2] * dx[2])         # A'cw
    W[1] = wrench(np.zeros(2), np.stack([-np.sin(alpha_b), np.cos(alpha_b)], axis=-1))               # table
    x = _solve_stacked(W, _STATICS_COLUMNS, np.asarray(com)[..., 0])
    with_l, with_r, cone = _nonneg_fast(x[:3], True)
    holds = _nonneg_fast(x[3])
    xp = pP[..., 0]
    rolls = np.where(xp < -stick_tol, with_l, np.where(xp > stick_tol, with_r, with_l | with_r | cone))
    return rolls, holds, with_l | with_r | cone
