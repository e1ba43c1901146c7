"""The constrained toppling graph and its verdict (paper Section 4.3, Figure 7).

For a constraining-tip height dA' the graph combines, over θ from the resting pose to the target θd:
R(θ) (radius function), V_i(θ) (vertex heights), H_i(θ) (rolling height, lower end of the driven-mode window
on edge e_i), J_i(θ) (jamming height while settling) and h_s,i(θ) (the height below which closing the jaws
would turn the part backwards).  A toppling-tip height h is feasible when, at every θ, tip A touches the
part on some edge e_i and

1. rolling: while g > 0 (and while settling if C and A' alone could hold the part, unless the part turns
   ahead of A: the kept motion would need A to pull) h lies in the driven window;
2. jamming: while settling (g < 0), h is above J_i(θ) — also where the driven mode balances too: then the
   motion is not unique (quasi-static analysis cannot say whether the part jams or is driven on), so the
   verdict stays conservative (docs/mechanics.md §6);
3. contact: h is below the top of the part (A does not pass over it); A' touches the part (constraint);
4. closing: the jaws drive the turn forward, ds/dθ < 0 (a requirement the paper leaves implicit);
5. pivot slip: C slides right relative to the left jaw (the table-friction direction assumed by 1 and 2).

Everything here is in millimetres and radians on a `Geometry`; `jawgen.api` converts from and to the part's
units. The θ grid (default step 0.1°, plus both sides of every landing) is the resolution of the verdict.
`verdict_ok_many` answers `verdict(...).ok` for many dA at once (for grid searches over the height).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..constants import tol
from ..part import Geometry
from .heights import DiscContact, Pose, disc_contact, disc_contact_from_frame, disc_frame, pose, tip_contact
from .radius import landing_angles
from .rolling import (
    DRIVE_SPEEDS,
    TipTerms,
    closing_height,
    contact_statics,
    height_windows,
    holding,
    pivot_rolls,
    pivot_slip_rate,
    pivot_window_terms,
    reversed_tip,
    stacked_driven_window,
    stacked_hull,
    table_sign,
    tip_advance_rate,
    tip_terms,
    turns_ahead,
    window_terms,
)

__all__ = ["CRITERIA", "theta_grid", "ToppleState", "evaluate", "ToppleGraph", "toppling_graph", "Verdict",
           "verdict", "verdict_ok_many", "candidate_heights", "feasible_intervals", "PoseFrame", "pose_frame",
           "height_margin", "height_margins", "shortfall", "helpful_changes", "aprime_off", "friction_angles",
           "GraphFrame", "graph_frame", "toppling_graph_on"]

#: criterion names used in verdicts, design.json reasons and reports
CRITERIA = ("rolling", "jamming", "contact", "constraint", "closing", "pivot_slip")

DEFAULT_STEP = np.radians(0.1)


def theta_grid(geometry: Geometry, theta_d: float, step: float = DEFAULT_STEP) -> np.ndarray:
    """Sample angles (rad) in [0, θd − angle_tol]: a uniform grid plus points just either side of every
    landing in range.  The toppling criteria stop short of θd by the gripper's angle tolerance
    (`Geometry.angle_tol`), the angle from which the early-touch test lets B and B' touch the part and take
    over (docs/mechanics.md §7); with angle_tol = 0 the grid covers [0, θd)."""
    stop = max(theta_d - geometry.angle_tol, 0.0)
    n = max(int(np.ceil(stop / step)), 2)
    base = np.linspace(0.0, stop, n + 1)[:-1]
    angles, _ = landing_angles(geometry.vertices)
    near = [a + d for a in angles[1:] if 0 < a < stop for d in (-tol.landing_side, tol.landing_side)]
    last = [stop if geometry.angle_tol > 0 else theta_d * (1 - tol.grid_end_rel)]
    g = np.unique(np.concatenate([base, near, last]))
    return g[(g >= 0) & (g <= last[0])]


def friction_angles(geometry, mu_table, mu_tip):
    """(α_t, α_b) rad: the friction half-angles arctan µ at the tips and at the table, from mu_tip and
    mu_table (None: the part's µ_tip, µ_table)."""
    mu_b = geometry.mu_table if mu_table is None else mu_table
    mu_t = geometry.mu_tip if mu_tip is None else mu_tip
    return float(np.arctan(mu_t)), float(np.arctan(mu_b))


def aprime_off(drive: str, p: Pose, centre_x, tol: float) -> np.ndarray:
    """(m,) bool: where tip A' is off the part because the left jaw stands still (drive "left-fixed"), for the
    θ grid of `p` (ascending) and A's centre offset centre_x (m,) from C (mm; NaN where A' has no contact).

    With the left jaw still, the pivot only slides right, pushed through A' (the table holds it otherwise: C
    sticks and the part pivots about it, A' lifting off where K' = −dx'/dθ < 0, docs/mechanics.md §4 "one jaw
    still").  With y(θ) = x'(θ) + the shifts of the pivot at the landings passed (x' made continuous across a
    change of C), A' touches where y is at its running minimum and is off where y exceeds it by more than tol
    (mm).  Every other drive keeps A' on the part (False)."""
    m = len(p.thetas)
    if drive != "left-fixed" or m == 0:
        return np.zeros(m, bool)
    piv = np.asarray(p.pivot)
    changed = np.flatnonzero(piv[1:] != piv[:-1]) + 1
    step = np.zeros(m)
    # x of the new pivot relative to the old one
    step[changed] = -p.vertices[changed, piv[changed - 1], 0]
    y = np.asarray(centre_x, float) + np.cumsum(step)
    run = np.fmin.accumulate(np.where(np.isfinite(y), y, np.inf))
    return np.isfinite(y) & (y > run + tol)


def _edge_lengths(geometry):
    return np.linalg.norm(np.roll(geometry.vertices, -1, axis=0) - geometry.vertices, axis=1)


@dataclass(frozen=True, eq=False)
class ToppleState:
    """The mechanics at each sampled θ for fixed tip heights
    (arrays (m,), heights in mm, edges 0-based/−1)."""

    thetas: np.ndarray
    g: np.ndarray
    pivot: np.ndarray
    edge_A: np.ndarray
    edge_A_prime: np.ndarray
    point_A: np.ndarray
    point_A_prime: np.ndarray
    rolls: np.ndarray
    rolling_lo: np.ndarray
    rolling_hi: np.ndarray
    holds: np.ndarray
    jams: np.ndarray
    jam_top: np.ndarray
    closes: np.ndarray
    closing_height: np.ndarray
    slip_rate: np.ndarray
    top: np.ndarray
    found_A: np.ndarray = None
    found_A_prime: np.ndarray = None
    ds_dtheta: np.ndarray = None
    vertex_A: np.ndarray = None
    vertex_A_prime: np.ndarray = None
    centre_A: np.ndarray = None
    centre_A_prime: np.ndarray = None
    normal_A: np.ndarray = None
    normal_A_prime: np.ndarray = None
    edge_A_low: np.ndarray = None
    drive: str = "any"              # the jaw drive the verdict assumes (Geometry.drive, canonical frame)
    # (m,) the table force's cone edge (`rolling.table_sign`: +1 left, −1 right, 0 cone)
    table: np.ndarray = None
    # (m,) A' lifted off the part (left jaw still, `aprime_off`): A alone drives
    aprime_off: np.ndarray = None
    # (m,) settling, C and A' hold it, the kept motion needs A to pull (`rolling.turns_ahead`)
    ahead: np.ndarray = None

    def failures(self) -> dict:
        """criterion → (m,) bool where it fails."""
        contact = self.found_A
        constraint = self.found_A_prime
        both = contact & constraint
        driven = (self.g > 0) | self.holds
        ahead = np.zeros(len(self.thetas), bool) if self.ahead is None else self.ahead
        return {
            "contact": ~contact,
            "constraint": contact & ~constraint,
            "pivot_slip": both & (self.slip_rate < 0) & (self.drive == "any"),
            "rolling": both & driven & ~self.rolls & ~ahead,          # settling ahead of A: no drive needed
            "jamming": both & ~driven & self.jams,      # may jam (even where the driven mode balances too)
            "closing": both & ~self.closes,
        }

    @property
    def ok(self) -> np.ndarray:
        bad = np.zeros(len(self.thetas), bool)
        for f in self.failures().values():
            bad |= f
        return ~bad


class PoseFrame:
    """What evaluate / verdict / verdict_ok_many would recompute for every pair of heights on the same part
    and θ grid: the pose, the edge lengths, the part's top, the grown part per tip radius and side
    (`heights.DiscFrame`) and the tip contacts per height (memoised as they are asked for).  Make one with
    `pose_frame(geometry, thetas)` and pass it as `frame=` to the calls of one search; a frame made for
    another part or grid is not used (it is checked against copies of the vertices, COM and θ).  No state
    outlives the caller's frame."""

    def __init__(self, geometry: Geometry, thetas: np.ndarray):
        self.geometry = geometry
        self.vertices = np.array(geometry.vertices, dtype=float)
        self.com = np.array(geometry.com, dtype=float)
        self.thetas = thetas.copy()
        self.pose = pose(geometry, thetas.copy())
        self.lengths = _edge_lengths(geometry)
        self.top = self.pose.heights.max(axis=1)
        self.discs = {}
        self.contacts = {}

    def matches(self, geometry: Geometry, thetas: np.ndarray) -> bool:
        return (self.geometry is geometry and self.thetas.shape == thetas.shape
                and np.array_equal(self.thetas, thetas) and np.array_equal(self.vertices, geometry.vertices)
                and np.array_equal(self.com, geometry.com))

    def contact(self, height, radius: float, side: str) -> DiscContact:
        """heights.disc_contact(self.pose, height, radius, side) for a scalar height (memoised)."""
        if np.ndim(height) != 0:                    # heights per θ: not memoised
            return disc_contact(self.pose, height, radius, side)
        key = (side, float(height), float(radius))
        c = self.contacts.get(key)
        if c is None:
            if radius <= 0:
                c = disc_contact(self.pose, height, radius, side)
            else:
                f = self.discs.get((side, float(radius)))
                if f is None:
                    f = self.discs[(side, float(radius))] = disc_frame(self.pose, radius, side)
                c = disc_contact_from_frame(self.pose, f, height)
            if len(self.contacts) >= 256:
                self.contacts.clear()
            self.contacts[key] = c
        return c


def pose_frame(geometry: Geometry, thetas) -> PoseFrame:
    """A `PoseFrame` for the part and the θ grid (m,) rad, to pass as
    `frame=` to evaluate and the verdicts."""
    return PoseFrame(geometry, np.atleast_1d(np.asarray(thetas, dtype=float)))


def _pose_frame(geometry: Geometry, thetas, frame: PoseFrame | None) -> PoseFrame:
    """The caller's frame when it is for this part and grid, else a fresh one (used for this call only)."""
    thetas = np.atleast_1d(np.asarray(thetas, dtype=float))
    if frame is not None and frame.matches(geometry, thetas):
        return frame
    return PoseFrame(geometry, thetas)


def _copy_contact(c: DiscContact) -> DiscContact:
    return DiscContact(c.edge.copy(), c.vertex.copy(), c.point.copy(), c.normal.copy(), c.centre.copy())


def evaluate(geometry: Geometry, thetas, d_A: float, d_A_prime: float, *, mu_table=None, mu_tip=None,
             tip_radius: float = 0.0, frame: PoseFrame | None = None) -> ToppleState:
    """Evaluate every toppling criterion at angles `thetas` (m,) for tips at heights d_A, d_A_prime (mm).

    With tip_radius = 0 the heights are the contact heights (the paper's point tips); with tip_radius > 0 they
    are the heights of the tip centres and each contact is found on the part grown by the radius
    (`heights.disc_contact`), so the true contact moves with θ.  The predicates (rolls, holds, jams) come from
    a direct force balance at the contacts; the windows (rolling_lo/hi, jam_top, on the contact's edge,
    contact heights) from `rolling.edge_windows`. frame: a `pose_frame(geometry, thetas)` shared by many calls
    on the same part and grid (the same result, sooner).
    """
    alpha_t, alpha_b = friction_angles(geometry, mu_table, mu_tip)
    fr = _pose_frame(geometry, thetas, frame)
    p = fr.pose
    cA = _copy_contact(fr.contact(d_A, tip_radius, "right"))
    cP = _copy_contact(fr.contact(d_A_prime, tip_radius, "left"))
    size = geometry.size
    found = cA.found & cP.found
    dummy_n = np.array([1.0, 0.0])
    pA = np.where(found[:, None], cA.point, np.array([size, d_A]))
    nA = np.where(found[:, None], cA.normal, dummy_n)
    pP = np.where(found[:, None], cP.point, np.array([-size, d_A_prime]))
    nP = np.where(found[:, None], cP.normal, -dummy_n)
    stick_tol = tol.contact_length_rel * size
    rate_A, rate_P = tip_advance_rate(pA, nA), tip_advance_rate(pP, nP)
    table = table_sign(geometry.drive, rate_A, rate_P, stick_tol)
    rolls, holds, jam_possible = contact_statics(pA, nA, pP, nP, p.com, alpha_t, alpha_b, stick_tol, table)
    slip = -rate_P
    ds = rate_A + slip
    off = aprime_off(geometry.drive, p, np.where(cP.found, cP.centre[:, 0], np.nan), stick_tol)
    rolls, holds, jam_possible, closes = _one_jaw_still(geometry.drive, off, table, rolls, holds,
                                                        jam_possible, ds < 0,
                                                        pA, nA, p.com, alpha_t, alpha_b, rate_A)
    ahead = _ahead(found & (p.g <= 0) & holds & ~rolls, pA, nA, pP, nP, p.com, alpha_t, alpha_b, stick_tol,
                   table)
    # windows on A's edge (contact heights), for margins and reports
    lengths = fr.lengths
    k = np.maximum(cA.edge, 0)
    start = p.vertices[np.arange(len(k)), k]
    phi = p.phi[np.arange(len(k)), k]
    ap_phi = np.arctan2(nP[:, 0], -nP[:, 1])                 # edge direction φ from n = (sin φ, −cos φ)
    tip = tip_terms(start[:, 0, None], start[:, 1, None], phi[:, None], lengths[k][:, None], alpha_t, 2)
    # the windows on the table edge in use (left at 0)
    table_b = np.where(table < 0, -alpha_b, alpha_b)[:, None]
    lo, hi = height_windows(tip,
                            *window_terms(pP[:, None], ap_phi[:, None], p.com[:, None],
                                          alpha_t, table_b, alpha_t, 2))
    hull = stacked_hull(lo, hi)                              # (2 sides, m, 1): the jamming window
    lo, hi = stacked_driven_window(lo, hi, hull, pP[:, 0][:, None], stick_tol)
    lo, hi = lo[..., 0], hi[..., 0]                           # (2, m)
    valid = lo <= hi
    on_edge = (cA.edge >= 0) & found
    nan = np.where(on_edge, 1.0, np.nan)
    any_valid = valid.any(0)
    rolling_lo = np.where(any_valid, np.min(np.where(valid, lo, np.inf), axis=0), np.nan) * nan
    rolling_hi = np.where(any_valid, np.max(np.where(valid, hi, -np.inf), axis=0), np.nan) * nan
    jam_top = _jam_top(hull)[:, 0] * nan
    h_s = closing_height(start, phi, slip) * nan
    return ToppleState(
        thetas=p.thetas.copy(), g=p.g.copy(), pivot=p.pivot.copy(), edge_A=np.where(cA.found, cA.edge, -1),
        edge_A_prime=np.where(cP.found, cP.edge, -1), point_A=cA.point, point_A_prime=cP.point,
        rolls=found & rolls, rolling_lo=rolling_lo, rolling_hi=rolling_hi,
        holds=found & holds, jams=found & jam_possible & ~holds, jam_top=jam_top,
        closes=found & closes, closing_height=h_s, slip_rate=np.where(cP.found, slip, np.nan),
        top=fr.top.copy(), found_A=cA.found, found_A_prime=cP.found, ds_dtheta=np.where(found, ds, np.nan),
        vertex_A=cA.vertex, vertex_A_prime=cP.vertex, centre_A=cA.centre, centre_A_prime=cP.centre,
        normal_A=cA.normal, normal_A_prime=cP.normal, edge_A_low=start[:, 1] * nan, drive=geometry.drive,
        table=table, aprime_off=off, ahead=ahead,
    )


def _ahead(need, pA, nA, pP, nP, com, alpha_t, alpha_b, stick_tol, table) -> np.ndarray:
    """(m,) bool: `rolling.turns_ahead` on the rows `need` (m,) (settling, C and A' hold the part, the jaws
    do not roll it), False elsewhere: there the part turns ahead of A and settles, so the rolling criterion
    does not apply."""
    out = np.zeros(len(need), bool)
    if need.any():
        out[need] = turns_ahead(pA[need], nA[need], pP[need], nP[need], com[need], alpha_t, alpha_b,
                                stick_tol, table[need])
    return out


def _one_jaw_still(drive, off, table, rolls, holds, jam_possible, closes, pA, nA, com,
                   alpha_t, alpha_b, rate_A):
    """(rolls, holds, jam_possible, closes) (m,) with the left jaw still (drive "left-fixed",
    docs/mechanics.md §4): where A' is off the part (`off`) only A drives — it rolls iff `rolling.pivot_rolls`
    (C sticks) and turns the part forward iff K_A = −dx_A/dθ > 0; C and A' can neither hold nor jam it, so
    while it settles it falls towards the still jaw until A' touches again, as a settling part falls ahead of
    A; where the contacts-kept mode would slide C left (table < 0) the part may instead pivot about a sticking
    C with A' lifting off, so it rolls if either mode does.  Other drives: unchanged."""
    if drive != "left-fixed":
        return rolls, holds, jam_possible, closes
    alone = pivot_rolls(pA, nA, com, alpha_t, alpha_b) & (rate_A < 0)
    rolls = np.where(off, alone, rolls | ((table < 0) & alone))
    return rolls, holds & ~off, jam_possible & ~off, np.where(off, rate_A < 0, closes)


@dataclass(frozen=True, eq=False)
class ToppleGraph:
    """The constrained toppling graph for one dA' (Figure 7).  Arrays (m,) or (m, n) over θ and edges, mm.

    H[:, i]: rolling height on edge i (lower end of the driven window; NaN where no contact on e_i rolls or
    e_i is not on the right chain); H_top[:, i] the upper end where it is below the edge's top; J[:, i] the
    jamming height while settling; closing[:, i] h_s; V the vertex heights; right[:, i] edge i on the right
    chain; allowed_lo/hi (m, P) the feasible height pieces at each θ (empty where lo > hi); feasible: the dA
    intervals feasible at every θ.
    """

    d_A_prime: float
    thetas: np.ndarray
    R: np.ndarray
    g: np.ndarray
    V: np.ndarray
    right: np.ndarray
    H: np.ndarray
    H_top: np.ndarray
    J: np.ndarray
    closing: np.ndarray
    holds: np.ndarray
    edge_A_prime: np.ndarray
    slip_rate: np.ndarray
    allowed_lo: np.ndarray
    allowed_hi: np.ndarray
    feasible: list = field(default_factory=list)


def _jam_top(hull) -> np.ndarray:
    """`jamming.jamming_height` from the stacked hull (lo, hi) (2 sides, ...):
    the top over both sides, NaN if none."""
    lo, hi = hull
    top = np.max(np.where(lo <= hi, hi, -np.inf), axis=0)
    return np.where(np.isfinite(top), top, np.nan)


@dataclass(frozen=True, eq=False)
class GraphFrame:
    """What `toppling_graph` computes before it knows dA': the pose on one θ grid and tip A's
    terms on the right chain.

    Only right-chain edges (sin φ > 0) can carry tip A, so the per-(θ, edge) work is done on them alone: cols
    (m, r) lists each row's right-chain edges first (padded with others, masked by right_c), and the arrays
    below are (m, r) gathered along it.  alpha_t, alpha_b: friction half-angles (rad) at
    the tips and the table.
    """

    pose: Pose
    alpha_t: float
    alpha_b: float
    right: np.ndarray       # (m, n)
    cols: np.ndarray        # (m, r) edge indices
    right_c: np.ndarray     # (m, r)
    z0: np.ndarray          # (m, r) heights of the edges' first and second vertices
    z1: np.ndarray
    # (m, r) the θ-only terms of h_s (`rolling.closing_height`): x_v sin φ cos φ, z_v cos² φ
    hs_b: np.ndarray
    hs_c: np.ndarray
    sin2: np.ndarray        # (m, r) sin φ
    tip: TipTerms          # on (m, r)
    size: float             # geometry.size (mm)


def graph_frame(geometry: Geometry, thetas, alpha_t: float, alpha_b: float) -> GraphFrame:
    """The dA'-independent part of `toppling_graph` on the θ grid `thetas` (m,) rad with friction half-angles
    alpha_t, alpha_b (rad, `friction_angles`): a `GraphFrame` to pass to `toppling_graph_on` for every dA' of
    a part (jawgen.mechanics.analysis makes one per grid)."""
    p = pose(geometry, thetas)
    m, n = p.phi.shape
    s = np.sin(p.phi)
    right = s > 0
    r = max(int(right.sum(axis=1).max(initial=0)), 1)
    cols = np.argsort(~right, axis=1, kind="stable")[:, :r]
    take = lambda a: np.take_along_axis(a, cols, axis=1)
    z0 = p.heights
    z1 = np.roll(z0, -1, axis=1)
    sx, sz, phi = take(p.vertices[..., 0]), take(z0), take(p.phi)
    lengths = np.broadcast_to(_edge_lengths(geometry), (m, n))
    tip = tip_terms(sx, sz, phi, take(lengths), alpha_t, 2)
    sc, cc = tip.tz, np.cos(phi)
    return GraphFrame(p, alpha_t, alpha_b, right, cols, take(right), sz, take(z1), sx * sc * cc,
                      sz * cc * cc, sc, tip,
                       geometry.size)


def _scatter(frame: GraphFrame, values, fill) -> np.ndarray:
    """(m, r, ...) values on the frame's columns → (m, n, ...) with `fill` elsewhere."""
    m, n = frame.right.shape
    out = np.full((m, n) + values.shape[2:], fill)
    idx = frame.cols.reshape(frame.cols.shape + (1,) * (values.ndim - 2))
    np.put_along_axis(out, idx, values, axis=1)
    return out


def toppling_graph(geometry: Geometry, d_A_prime: float, theta_d: float, *, thetas=None, mu_table=None,
                   mu_tip=None) -> ToppleGraph:
    """All curves of the constrained toppling graph for tip A' at d_A_prime (mm), θ in [0, θd), vectorised
    over (θ, edge); and the feasible dA intervals."""
    alpha_t, alpha_b = friction_angles(geometry, mu_table, mu_tip)
    thetas = theta_grid(geometry, theta_d) if thetas is None else np.asarray(thetas, float)
    return toppling_graph_on(geometry, d_A_prime, graph_frame(geometry, thetas, alpha_t, alpha_b))


def toppling_graph_on(geometry: Geometry, d_A_prime: float, frame: GraphFrame) -> ToppleGraph:
    """`toppling_graph` for tip A' at d_A_prime (mm) on a precomputed `graph_frame` (the same θ grid and
    friction for every dA' of a part): the curves of Figure 7 and the feasible dA intervals
    (paper Section 4.3)."""
    p, alpha_t, alpha_b = frame.pose, frame.alpha_t, frame.alpha_b
    m, n = p.phi.shape
    cP = tip_contact(p, d_A_prime, "left")
    size = frame.size
    ap_point = np.where(cP.found[:, None], cP.point, np.array([-size, d_A_prime]))
    ap_phi = np.where(cP.found, cP.phi, 1.5 * np.pi)
    right = frame.right_c
    slip = pivot_slip_rate(ap_point, ap_phi)
    s = frame.sin2
    h_s = slip[:, None] * s * s - frame.hs_b + frame.hs_c                      # rolling.closing_height
    closing = np.where(right, h_s, np.nan)
    pieces_lo, pieces_hi, curves = [], [], []
    for table_b, reg_lo, reg_hi in _table_regions(geometry.drive, alpha_b, slip, s, frame):
        lo, hi = height_windows(frame.tip,
                                *window_terms(ap_point[:, None], ap_phi[:, None], p.com[:, None], alpha_t,
                                                    table_b, alpha_t, 2))          # (2 sides, 3 pairs, m, r)
        hull = stacked_hull(lo, hi)
        # (2, m, r)
        lo, hi = stacked_driven_window(lo, hi, hull, ap_point[:, 0][:, None], tol.contact_length_rel * size)
        # the kept motion with A pulling (the part turns ahead of A)
        terms = window_terms(ap_point[:, None], ap_phi[:, None], p.com[:, None], alpha_t, table_b, alpha_t, 2)
        r_lo, r_hi = height_windows(reversed_tip(frame.tip), *terms)
        r_lo, r_hi = stacked_driven_window(r_lo, r_hi, stacked_hull(r_lo, r_hi), ap_point[:, 0][:, None],
                                           tol.contact_length_rel * size)
        J = np.where(right, _jam_top(hull), np.nan)
        holds = holding(ap_point, ap_phi, p.com, alpha_t, table_b)
        curves.append((lo, hi, J, holds))
        # Allowed heights at each θ: driven window (rolling, or settling while C and A'
        # could hold the part), else the edge above the jamming height; always above h_s and within the
        # heights where this table edge applies; nothing when A' has no contact or (drive
        # "any") C would slide left.
        driven = ((p.g > 0) | holds)[:, None]
        jam_floor = np.where(np.isnan(J), -np.inf, J)
        a_lo = np.stack([np.where(driven, lo[0], np.maximum(frame.z0, jam_floor)),
                         np.where(driven, lo[1], np.inf)])
        a_hi = np.stack([np.where(driven, hi[0], frame.z1), np.where(driven, hi[1], -np.inf)])
        pieces_lo.append(np.maximum(np.maximum(a_lo, h_s), reg_lo))
        pieces_hi.append(np.minimum(a_hi, reg_hi))
        # settling while C and A' could hold it: where the kept motion needs A to pull, it turns ahead of A
        ahead = ((p.g <= 0) & holds)[:, None]
        pieces_lo.append(np.maximum(np.maximum(np.where(ahead, r_lo, np.inf), h_s), reg_lo))
        pieces_hi.append(np.minimum(np.where(ahead, r_hi, -np.inf), reg_hi))
    if geometry.drive == "left-fixed":
        _pivot_pieces(p, frame, cP, slip, curves[1][3], pieces_lo, pieces_hi)
    lo, hi, J, holds = curves[0]                 # the curves drawn: the left table edge's (C sliding right)
    valid = (lo <= hi) & right
    any_valid = valid.any(0)
    H = np.where(any_valid, np.min(np.where(valid, lo, np.inf), 0), np.nan)
    Hhi = np.where(any_valid, np.max(np.where(valid, hi, -np.inf), 0), np.nan)
    H_top = np.where(Hhi < frame.z1 - tol.interval_join_rel * size, Hhi, np.nan)
    a_lo, a_hi = np.concatenate(pieces_lo), np.concatenate(pieces_hi)          # (2 per table edge, m, r)
    ok_theta = (cP.found & ((slip >= 0) | (geometry.drive != "any")))[:, None]
    keep = right & ok_theta & (a_lo < a_hi)
    allowed_lo = np.moveaxis(np.where(keep, a_lo, np.inf), 0, -1)               # (m, r, pieces)
    allowed_hi = np.moveaxis(np.where(keep, a_hi, -np.inf), 0, -1)
    # the pieces off the right chain are empty: they change no row's union, so the
    # intersection needs only these
    feas = feasible_intervals(allowed_lo.reshape(m, -1), allowed_hi.reshape(m, -1),
                              min_width=tol.contact_length_rel * size)
    return ToppleGraph(d_A_prime, p.thetas, p.com[:, 1], p.g, p.heights, frame.right,
                       _scatter(frame, H, np.nan), _scatter(frame, H_top, np.nan), _scatter(frame, J, np.nan),
                       _scatter(frame, closing, np.nan), holds, cP.edge, slip,
                       _scatter(frame, allowed_lo, np.inf).reshape(m, -1),
                       _scatter(frame, allowed_hi, -np.inf).reshape(m, -1), feas)


def _pivot_pieces(p: Pose, frame: GraphFrame, cP, slip, holds_right,
                  pieces_lo: list, pieces_hi: list) -> None:
    """The left jaw still (drive "left-fixed", `_one_jaw_still`): cut the contacts-kept pieces (appended to
    pieces_lo, pieces_hi, each (2 sides, m, r)) where A' is off the part, and append the pieces where A alone
    turns the part about a sticking C (`rolling.pivot_rolls`, above the height where K_A = −dx_A/dθ > 0):
    where A' is off while rolling, and where the kept mode would slide C left (K' < 0) while it is driven
    (g > 0 or C, A' could hold the part with the table force on its right edge, `holds_right`)."""
    size = frame.size
    off = aprime_off("left-fixed", p, np.where(cP.found, cP.point[:, 0], np.nan),
                     tol.contact_length_rel * size)
    for k in range(len(pieces_lo)):
        pieces_lo[k] = np.where(off[:, None], np.inf, pieces_lo[k])
    # (2, 1, m, r)
    lo, hi = height_windows(frame.tip, *pivot_window_terms(p.com[:, None], frame.alpha_b, 2))
    lo, hi = lo[:, 0], hi[:, 0]
    driven = (off & (p.g > 0)) | (~off & (slip < 0) & ((p.g > 0) | holds_right))
    k_a_positive = -frame.hs_b + frame.hs_c                             # `rolling.closing_height` with K' = 0
    pieces_lo.append(np.where(driven[:, None], np.maximum(lo, k_a_positive), np.inf))
    pieces_hi.append(np.where(driven[:, None], hi, -np.inf))
    # A' off while the part settles: it falls towards the still jaw; every height on the edge with K_A > 0
    # (each side of C as the windows split it)
    tip = frame.tip
    falls = (off & (p.g <= 0))[:, None]
    pieces_lo.append(np.where(falls, np.maximum(tip.sz + tip.side_lo[:, 0] * tip.tz, k_a_positive), np.inf))
    pieces_hi.append(np.where(falls, tip.sz + tip.side_hi[:, 0] * tip.tz, -np.inf))


def _table_regions(drive: str, alpha_b: float, slip: np.ndarray, sin_phi: np.ndarray, frame: GraphFrame):
    """[(α_b signed for the table edge, lowest, highest tip height (m, r) where that edge applies)] for point
    tips on the frame's right-chain edges (`rolling.table_sign` as a height test).

    For tip A on an edge (lower vertex (x_v, z_v), direction φ), K_A = −dx_A/dθ = h/sin²φ + x_v cot φ − z_v
    cot²φ, so v_L·K_A + v_R·K' > 0 (C slides right, the left edge) iff h > h_t = −(v_R/v_L)·K'·sin²φ − x_v sin
    φ cos φ + z_v cos²φ (v_L > 0); with the left jaw still (v_L = 0) the sign of K' alone decides.  Drive
    "any": the left edge everywhere (its `pivot_slip` criterion removes the angles with K' < 0)."""
    if drive == "any":
        return [(alpha_b, -np.inf, np.inf)]
    v_L, v_R = DRIVE_SPEEDS[drive]
    if v_L > 0:
        h_t = -(v_R / v_L) * slip[:, None] * sin_phi * sin_phi - frame.hs_b + frame.hs_c
        return [(alpha_b, h_t, np.inf), (-alpha_b, -np.inf, h_t)]
    never = np.inf
    return [(alpha_b, np.where(slip >= 0, -never, never)[:, None], np.inf),
            (-alpha_b, -np.inf, np.where(slip <= 0, never, -never)[:, None])]


def feasible_intervals(lo: np.ndarray, hi: np.ndarray, min_width: float = 0.0) -> list:
    """Heights allowed at EVERY row: ∩_rows ∪_pieces [lo, hi].  lo, hi (m, P); empty pieces have lo > hi.

    Computed as the complement of the union of all rows' gaps (sort by start, running maximum of ends).
    """
    m, P = lo.shape
    empty = ~(lo <= hi)
    lo = np.where(empty, np.inf, lo)
    hi = np.where(empty, -np.inf, hi)
    order = np.argsort(lo, axis=1)
    slo = np.take_along_axis(lo, order, 1)
    shi = np.maximum.accumulate(np.take_along_axis(hi, order, 1), axis=1)
    # gaps per row: (-inf, slo[0]), (shi[j], slo[j+1]), (shi[-1], inf)
    g_start = np.concatenate([np.full((m, 1), -np.inf), shi], axis=1).ravel()
    g_end = np.concatenate([slo, np.full((m, 1), np.inf)], axis=1).ravel()
    # a zero-width gap is two allowed pieces meeting (an edge switch)
    real = g_end - g_start > min_width
    g_start, g_end = g_start[real], g_end[real]
    if g_start.size == 0:
        return [(0.0, np.inf)]
    o = np.argsort(g_start)
    g_start, g_end = g_start[o], np.maximum.accumulate(g_end[o])
    # allowed = complement of the union of gaps: between the running end of the gaps so far
    # and the next gap's start
    cur, nxt = g_end[:-1], g_start[1:]
    keep = nxt - cur > min_width
    out = list(zip(cur[keep].tolist(), nxt[keep].tolist(), strict=True))
    if np.isfinite(g_end[-1]):
        out.append((float(g_end[-1]), np.inf))
    return [(max(a, 0.0), b) for a, b in out if b > max(a, 0.0)]


def merged_pieces(lo_row: np.ndarray, hi_row: np.ndarray) -> list:
    """Union of the pieces [lo, hi] of one row as sorted disjoint intervals."""
    keep = lo_row <= hi_row
    pieces = sorted(zip(lo_row[keep].tolist(), hi_row[keep].tolist(), strict=True))
    out = []
    for a, b in pieces:
        if out and a <= out[-1][1] + tol.interval_join_rel * max(1.0, abs(a)):
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return out


def height_margin(graph: "ToppleGraph", d_A: float) -> np.ndarray:
    """Signed distance (m,) of d_A to the boundary of the allowed heights at each θ: > 0 inside (how far A may
    move before some criterion fails at that θ), < 0 outside."""
    return height_margins(graph, [d_A])[0]


def height_margins(graph: "ToppleGraph", d_As) -> np.ndarray:
    """`height_margin` for k heights d_As (mm) at once: (k, m).  At each θ the allowed set's merged pieces [a,
    b] (`merged_pieces`, made once for all heights) give max over pieces of min(d − a, b − d); −inf where
    nothing is allowed."""
    d = np.asarray(d_As, dtype=float).reshape(-1)
    rows = [merged_pieces(lo, hi) for lo, hi in zip(graph.allowed_lo, graph.allowed_hi, strict=True)]
    width = max([len(r) for r in rows] + [1])
    a = np.full((len(rows), width), np.nan)
    b = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        if r:
            a[i, :len(r)], b[i, :len(r)] = np.asarray(r, dtype=float).T
    margin = np.minimum(d[:, None, None] - a[None], b[None] - d[:, None, None])    # (k, m, pieces)
    return np.where(np.isnan(margin), -np.inf, margin).max(axis=2)


@dataclass(frozen=True)
class Verdict:
    """The toppling verdict for tip heights (dA, dA'): ok, or the first
    criterion that fails, where and why."""

    ok: bool
    criterion: str | None = None
    edge: int | None = None          # 1-based edge (of A; of A' for "constraint" and "pivot_slip")
    angle_deg: float | None = None
    message: str = ""
    margins: dict = field(default_factory=dict)
    # the `evaluate` result the verdict was read from (None when made otherwise): a caller that needs the
    # state as well (the design search) takes it from here instead of evaluating the same tips again
    state: ToppleState | None = field(default=None, repr=False, compare=False)


#: how far a suggested change is tried before it is suggested: heights by this fraction of the part's size,
#: mu_tip by this factor (a suggestion is made only when the change moves the failing criterion's margin the
#: right way)
SUGGESTION_STEP, SUGGESTION_MU_FACTOR = 0.02, 0.5
LOWER_A_PRIME = ("lower A'",)


def shortfall(st: ToppleState, crit: str, i: int) -> float:
    """How far criterion `crit` misses at sample i of `st` (> 0 failing, <= 0 met; inf where no window
    exists): the quantity its failure message cites.  mm, except closing (ds/dθ, mm/rad).

    rolling: the distance of A's contact height from the rolling window [H_i, top] (Section 4.3, eqs. 10-14);
    jamming: J_i − A's contact height (Section 4.2); closing: ds/dθ (must be < 0); contact: A's contact height
    above the part's top; constraint: −1 while A' finds a left-chain edge, else 1;
    pivot_slip: −dx_A'/dθ negated."""
    failing = bool(st.failures()[crit][i])
    h = float(st.point_A[i, 1]) if st.found_A is None or st.found_A[i] else np.nan
    if crit == "rolling":
        lo, hi = st.rolling_lo[i], st.rolling_hi[i]
        value = np.inf if np.isnan(lo) or np.isnan(h) else max(lo - h, h - hi)
    elif crit == "jamming":
        value = -np.inf if np.isnan(st.jam_top[i]) else st.jam_top[i] - h
    elif crit == "closing":
        value = st.ds_dtheta[i]
    elif crit == "pivot_slip":
        value = -st.slip_rate[i]
    else:                                              # contact / constraint: found or not
        value = 1.0 if failing else -1.0
    value = float(value) if not np.isnan(value) else np.inf
    # a met criterion counts as met, whatever its window says
    return value if failing or value <= 0 else 0.0


def helpful_changes(tips: tuple, st: ToppleState, crit: str, i: int, changes) -> str:
    """"; " + the changes (of "raise A", "lower A", "lower A'", "reduce mu_tip") that, tried at the failing
    sample i, reduce the shortfall of `crit` there (or end the failure), joined with "or"; a plain statement
    when none does.  tips: (geometry, d_A, d_A_prime, mu_table, mu_tip, tip_radius) as
    given to `verdict` (mm)."""
    geometry, d_A, d_A_prime, mu_table, mu_tip, r = tips
    step = SUGGESTION_STEP * geometry.size
    mu_t = geometry.mu_tip if mu_tip is None else mu_tip
    trials = {"raise A": (d_A + step, d_A_prime, mu_t), "lower A": (d_A - step, d_A_prime, mu_t),
              "lower A'": (d_A, d_A_prime - step, mu_t), "reduce mu_tip": (d_A, d_A_prime,
                                                                           mu_t * SUGGESTION_MU_FACTOR)}
    before = shortfall(st, crit, i)
    kept = []
    for name in changes:
        a, ap, mu = trials[name]
        if min(a, ap) <= r or (name == "reduce mu_tip" and mu_t <= 0):
            # no such change: a tip into the table, friction already 0
            continue
        trial = evaluate(geometry, st.thetas[i:i + 1], a, ap, mu_table=mu_table, mu_tip=mu, tip_radius=r)
        after = shortfall(trial, crit, 0)
        if after <= 0 or after < before - tol.tie_rel * max(1.0, abs(before)):
            kept.append((name, max(after, 0.0)))
    # both ways help (the contact changes edge): the better
    if {"raise A", "lower A"} <= {k for k, _ in kept}:
        worse = max((k for k in kept if k[0] in ("raise A", "lower A")), key=lambda k: k[1])
        kept.remove(worse)
    kept = [k for k, _ in kept]
    if not kept:
        return "; no small change of A, A' or mu_tip helps there"
    return "; " + (", ".join(kept[:-1]) + " or " + kept[-1] if len(kept) > 1 else kept[0])


def verdict(geometry: Geometry, d_A: float, d_A_prime: float, theta_d: float, *, thetas=None, fmt=None,
            mu_table=None, mu_tip=None, tip_radius: float = 0.0, frame: PoseFrame | None = None) -> Verdict:
    """Check the criteria at every sampled θ in [0, θd) for tips at d_A, d_A_prime (mm).

    fmt(length_mm) -> str formats a length for messages (default "x.xxx mm").  frame: as in `evaluate`.
    """
    fmt = fmt or (lambda v: f"{v:.3f} mm")
    thetas = theta_grid(geometry, theta_d) if thetas is None else thetas
    st = evaluate(geometry, thetas, d_A, d_A_prime, mu_table=mu_table, mu_tip=mu_tip, tip_radius=tip_radius,
                  frame=frame)
    fails = st.failures()
    first = {c: int(np.argmax(f)) for c, f in fails.items() if f.any()}
    margins = _margins(st, d_A)
    if not first:
        return Verdict(True, message=f"A at {fmt(d_A)} with A' at {fmt(d_A_prime)} topples the part to "
                                     f"{np.degrees(theta_d):.2f}°", margins=margins, state=st)
    crit = min(first, key=lambda c: (first[c], CRITERIA.index(c)))
    i = first[crit]
    ang = float(np.degrees(st.thetas[i]))
    edge_A = int(st.edge_A[i]) + 1 if st.edge_A[i] >= 0 else None
    edge_P = int(st.edge_A_prime[i]) + 1 if st.edge_A_prime[i] >= 0 else None
    tips = (geometry, d_A, d_A_prime, mu_table, mu_tip, tip_radius)
    if crit == "contact":
        msg = (f"tip A at {fmt(d_A)} passes over the part at {ang:.2f}° (the part's top is {fmt(st.top[i])})"
               f"{helpful_changes(tips, st, crit, i, ('lower A',))}")
        edge = None
    elif crit == "constraint":
        msg = (f"tip A' at {fmt(d_A_prime)} loses the part at {ang:.2f}° (no left-side edge at that height)"
               f"{helpful_changes(tips, st, crit, i, LOWER_A_PRIME)}")
        edge = None
    elif crit == "pivot_slip":
        msg = (f"at {ang:.2f}° with A' on e{edge_P}, the pivot would slide left relative to the left jaw "
               f"(−dx_A'/dθ = {fmt(st.slip_rate[i])}/rad < 0); choose another A' height")
        edge = edge_P
    elif crit == "rolling":
        lo, hi = st.rolling_lo[i], st.rolling_hi[i]
        if np.isnan(lo):
            why = f"no contact on e{edge_A} rolls the part there"
        elif d_A < lo:
            why = f"A is below the rolling height H_{edge_A} = {fmt(lo)}"
        else:
            why = f"A is above the top of the rolling window on e{edge_A}, {fmt(hi)}"
        tail = " (C would lift or the part slide back)" if st.g[i] > 0 else ""
        msg = (f"rolling fails on e{edge_A} at {ang:.2f}°: {why}{tail}"
               + helpful_changes(tips, st, crit, i,
                                 ('raise A', 'lower A') + LOWER_A_PRIME + ('reduce mu_tip',)))
        edge = edge_A
    elif crit == "jamming":
        # the driven mode balances there too: two quasi-static motions, the analysis cannot say which happens
        both_modes = (" (ambiguous: the driven mode balances too, so the part may jam or be driven on)"
                      if st.rolls[i] else "")
        msg = (f"the part may jam while settling on e{edge_A} at {ang:.2f}°: A is below the jamming height "
               f"J_{edge_A} = {fmt(st.jam_top[i])}{both_modes}"
               + helpful_changes(tips, st, crit, i, ('raise A', 'reduce mu_tip')))
        edge = edge_A
    else:  # closing
        msg = (f"at {ang:.2f}° on e{edge_A}, closing the jaws would turn the part backwards "
               f"(ds/dθ = {fmt(st.ds_dtheta[i])}/rad >= 0)"
               + helpful_changes(tips, st, crit, i, ('raise A', 'lower A')))
        edge = edge_A
    return Verdict(False, crit, edge, ang, msg, margins, st)


def verdict_ok_many(geometry: Geometry, d_As, d_A_prime: float, theta_d: float, *, thetas=None,
                    tip_radius: float = 0.0,
                    mu_table=None, mu_tip=None, frame: PoseFrame | None = None) -> np.ndarray:
    """`verdict(geometry, h, d_A_prime, theta_d, ...).ok` for every toppling-tip height h in d_As (k,) at
    once: (k,) bool, True where every criterion (rolling, jamming, contact, constraint, closing, pivot slip;
    paper Section 4.3 with the driven-mode balance of Section 4.1, eqs. (10)-(14), and the jamming test of
    Section 4.2) holds at every sampled θ in [0, θd).

    Heights in mm (tip centres when tip_radius > 0, as in `evaluate`), angles in rad; thetas (m,) defaults to
    `theta_grid(geometry, theta_d)`.  One array evaluation over the k × m (height, θ) pairs — the tip contacts
    (`heights.disc_contact`), the four force balances of `rolling.contact_statics` and ds/dθ — with the same
    arithmetic row by row as `evaluate`, so the answers are exactly the scalar verdicts'.  The windows and
    margins that only `verdict`'s messages need are not computed, so a grid search over heights costs a few
    calls instead of one verdict per height.  frame: as in `evaluate`.
    """
    d_As = np.asarray(d_As, dtype=float).reshape(-1)
    k = len(d_As)
    if k == 0:
        return np.zeros(0, bool)
    alpha_t, alpha_b = friction_angles(geometry, mu_table, mu_tip)
    thetas = theta_grid(geometry, theta_d) if thetas is None else thetas
    fr = _pose_frame(geometry, thetas, frame)
    p = fr.pose
    m = len(p.thetas)
    size = geometry.size
    # the same A' contact for every h
    cP = fr.contact(d_A_prime, tip_radius, "left")
    off_theta = aprime_off(geometry.drive, p, np.where(cP.found, cP.centre[:, 0], np.nan),
                           tol.contact_length_rel * size)
    h_rows = np.repeat(d_As, m)                                                 # row i·m + j: height i, θ_j
    tiled = Pose(np.tile(p.thetas, k), np.tile(p.pivot, k), np.tile(p.vertices, (k, 1, 1)),
                 np.tile(p.com, (k, 1)), np.tile(p.phi, (k, 1)))
    if tip_radius <= 0:
        cA = disc_contact(tiled, h_rows, tip_radius, "right")
    else:
        f = fr.discs.get(("right", float(tip_radius)))
        if f is None:
            f = fr.discs[("right", float(tip_radius))] = disc_frame(p, tip_radius, "right")
        tile = lambda a: np.tile(a, (k,) + (1,) * (a.ndim - 1))
        f = type(f)(f.radius, f.sgn, tile(f.nrm), tile(f.ax), tile(f.az), tile(f.dx), tile(f.dz), tile(f.zlo),
                    tile(f.zhi), tile(f.facing))
        cA = disc_contact_from_frame(tiled, f, h_rows)
    found_A = cA.found
    found_P = np.tile(cP.found, k)
    found = found_A & found_P
    # contact (no A contact) or constraint (A has, A' has not)
    bad = ~found
    # the force balances only where both tips touch (elsewhere the verdict already
    # fails); row by row as evaluate
    rows = np.flatnonzero(found)
    if rows.size:
        j = rows % m
        pA, nA = cA.point[rows], cA.normal[rows]
        pP, nP = cP.point[j], cP.normal[j]
        rate_A, rate_P = tip_advance_rate(pA, nA), tip_advance_rate(pP, nP)
        table = table_sign(geometry.drive, rate_A, rate_P, tol.contact_length_rel * size)
        rolls, holds, jam_possible = contact_statics(pA, nA, pP, nP, p.com[j], alpha_t, alpha_b,
                                                     tol.contact_length_rel * size, table)
        slip = -rate_P
        ds = rate_A + slip
        off = off_theta[j]
        rolls, holds, jam_possible, closes = _one_jaw_still(geometry.drive, off, table, rolls, holds,
                                                            jam_possible, ds < 0, pA, nA, p.com[j], alpha_t,
                                                            alpha_b, rate_A)
        driven = (p.g[j] > 0) | holds
        ahead = _ahead((p.g[j] <= 0) & holds & ~rolls, pA, nA, pP, nP, p.com[j], alpha_t, alpha_b,
                       tol.contact_length_rel * size, table)
        slip_bad = (slip < 0) if geometry.drive == "any" else np.zeros(len(rows), bool)
        bad[rows] = slip_bad | (driven & ~rolls & ~ahead) | (~driven & jam_possible & ~holds) | ~closes
    return ~bad.reshape(k, m).any(axis=1)


def _margins(st: ToppleState, d_A: float) -> dict:
    """Smallest margins over θ: rolling (contact height above H, mm), jamming (above J, mm), closing (−ds/dθ,
    the rate at which closing turns the part forward, mm/rad), contact (top of the part above A, mm).
    Negative where violated."""
    driven = (st.g > 0) | st.holds
    if st.ahead is not None:           # settling ahead of A: neither the rolling nor the jamming window
        driven = driven & ~st.ahead
    out = {}
    h = st.point_A[:, 1]                          # the contact height (= d_A for point tips)
    # only where H_i is a real bound (above the edge's lower vertex); H_i = V_i means every contact on e_i
    # rolls
    real = st.rolling_lo > st.edge_A_low + tol.contact_length_rel * np.nanmax(st.top)
    r = np.where(driven & real, h - st.rolling_lo, np.nan)
    out["rolling"] = float(np.nanmin(r)) if np.isfinite(r).any() else None
    j = np.where(~driven & ~st.holds & np.isfinite(st.jam_top), h - st.jam_top, np.nan)
    out["jamming"] = float(np.nanmin(j)) if np.isfinite(j).any() else None
    c = -st.ds_dtheta
    out["closing"] = float(np.nanmin(c)) if np.isfinite(c).any() else None
    out["contact"] = float(np.nanmin(st.top - h)) if np.isfinite(h).any() else None
    return out


def candidate_heights(geometry: Geometry) -> list:
    """The paper's A' candidates: ε above the lower vertex of each left-chain edge at θ = 0 (Section 4.1: a
    lower A' gives a smaller primary region), and 2ε above it (robust to that vertex moving by ε), as
    [(d_A_prime mm, edge index 0-based)].  ε = 0 is replaced by 10⁻³ of the part's
    size so the tip does not sit exactly on a vertex."""
    v = geometry.vertices
    eps = geometry.epsilon if geometry.epsilon > 0 else tol.zero_epsilon_offset_rel * geometry.size
    nxt = np.roll(v, -1, axis=0)
    out = []
    for k in range(len(v)):
        d = nxt[k] - v[k]
        if d[1] < 0:                                  # going down: a left-chain edge at θ = 0
            # ε, and 2ε so a vertex moved by ε stays below A'
            for h in (nxt[k, 1] + eps, nxt[k, 1] + 2 * eps):
                if h < v[k, 1]:
                    out.append((float(h), k))
    return sorted(out)
