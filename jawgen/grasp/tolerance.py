"""The shape tolerance a four-tip design survives (issue 17 §2; after Zhang, Cheung & Goldberg, "Shape
tolerance for robot gripper jaws", IROS 2001).

The tolerance t (mm) of a design is the largest t such that every criterion still holds when the six
design numbers (dA, dA', dB, dB', xAB, xA'B', canonical frame, tip centres) are moved anywhere within
±t, all at once.  "Holds on the whole box" is monotone in t (the boxes nest), so t is found by
bisection on exact verdicts, one box per step.  It is the smallest of two criteria's own tolerances (a
conjunction holds on a box iff each part does):

* toppling (rolling, jamming, contact, constraint, closing, pivot slip; `toppling.verdict_ok_many`): depends
  on dA and dA' only; the box's (dA, dA') square is covered by a 5 × 3 grid of exact verdicts (dA at 5
  levels, one vectorised call per dA' level at −t, 0, +t).
* the fixturing tips (early touch, landing, form closure): each jaw's motion depends on its own first tip
  only, so B's touch depends on (dA, dB, xAB) and B''s on (dA', dB', xA'B').  Each triple is sampled on its 3
  × 3 × 3 grid (corners, edge and face midpoints, centre); every pair of triples, i.e. the whole 3⁶ grid of
  the box (its 64 corners among them), is checked for closure.
  - early touch: a fixturing tip must keep more than `min_gap` from every pose before θd − angle_tol and from
    the approach corridor (the same angular tolerance as the design's accessibility, `grasp.accessibility`);
    poses are sampled in θ and the gap lowered by half the largest vertex move between neighbouring samples,
    so a sampled pass holds between the samples too.
  - landing: a tip moved away from the part lands after θd: it must touch by θd + angle_tol.
  - closure: the part is taken to stop where the later of B and B' touches (θr); the four tips' frictionless
    form closure (`closure.closure_margin`) at that pose must exceed `min_closure`.  The toppling criteria
    between θd and θr (within the angular tolerance) are not re-checked.

Lengths in mm, angles in radians.  docs/tolerance.md describes the method and its limits.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
import shapely

from ..constants import just_before, tol
from ..mechanics import toppling
from ..mechanics.heights import disc_contact, pose
from ..part import Geometry
from .closure import closure_margin, contact_wrenches

__all__ = ["ToleranceContext", "tolerance_context", "numbers", "box_grid", "criteria_ok", "tolerance"]

#: the design numbers moved by the tolerance, in this order (TipDesign field names)
NUMBERS = ("d_A", "d_A_prime", "d_B", "d_B_prime", "x_AB", "x_ApBp")

#: θ sample steps (rad) of the touch check: coarse far from θd, fine over the last few degrees and the band
COARSE_STEP = np.radians(0.2)
FINE_STEP = np.radians(0.01)
FINE_SPAN = np.radians(1.0)
#: samples of a re-sampled early interval (two coarse steps): 0.01° apart
REFINE = 41

#: each jaw: (side, column of its first tip's height, of its fixturing tip's height,
#: of the fixturing tip's x offset)
SIDES = (("right", 0, 2, 4), ("left", 1, 3, 5))


@dataclass(frozen=True, eq=False)
class ToleranceContext:
    """What every tolerance of one part shares: the part's geometry, θd, the settings, the toppling grid and
    frame, and the θ samples of the touch check with their poses.  memo: tip contacts per (side, height) on
    those samples (filled as the bisections run; owned by the caller of `tolerance_context`)."""

    geometry: Geometry
    theta_d: float
    angle_tol: float
    tip_radius: float
    opening: float
    min_gap: float
    min_closure: float
    thetas: np.ndarray = field(repr=False)          # the toppling verdict's grid
    frame: object = field(repr=False)               # toppling.PoseFrame on it
    samples: np.ndarray = field(repr=False)         # (M,) θ samples of the touch check, up to θd + angle_tol
    poses: object = field(repr=False)               # heights.Pose on them
    memo: dict = field(default_factory=dict, repr=False)


def tolerance_context(
    geometry: Geometry,
    theta_d: float,
    *,
    angle_tol: float,
    tip_radius: float,
    opening: float,
    min_gap: float,
    min_closure: float,
    thetas=None,
    frame=None,
) -> ToleranceContext:
    """The shared state of the tolerances of one part (see `ToleranceContext`); thetas/frame: the search's
    toppling grid and `toppling.pose_frame` (computed when None)."""
    thetas = toppling.theta_grid(geometry, theta_d) if thetas is None else thetas
    frame = toppling.pose_frame(geometry, thetas) if frame is None else frame
    fine0 = max(theta_d - angle_tol - FINE_SPAN, 0.0)
    coarse = np.linspace(0.0, fine0, max(int(np.ceil(fine0 / COARSE_STEP)), 1) + 1)
    fine = np.linspace(
        fine0, theta_d + angle_tol, max(int(np.ceil((theta_d + angle_tol - fine0) / FINE_STEP)), 2) + 1
    )
    samples = np.unique(np.concatenate([coarse, fine, [theta_d - angle_tol, just_before(theta_d)]]))
    poses = pose(geometry, samples)
    return ToleranceContext(geometry, float(theta_d), float(angle_tol), float(tip_radius), float(opening),
                            float(min_gap), float(min_closure), thetas, frame, samples, poses)


def numbers(tip) -> np.ndarray:
    """(6,) a design's numbers (mm, canonical frame) in `NUMBERS` order; tip: a `search.TipDesign`."""
    return np.array([getattr(tip, k) for k in NUMBERS], float)


def box_grid(t: float, levels: int = 3) -> np.ndarray:
    """(levels⁶, 6) offsets of the box ±t: every combination of `levels` values in [−t, t] (3: −t, 0, +t)."""
    vals = np.linspace(-t, t, levels)
    return np.array(list(itertools.product(vals, repeat=6)), float)


def _contact(ctx: ToleranceContext, side: str, height: float):
    """The first tip's disc contact on the touch samples (`heights.disc_contact`),
    memoised per (side, height)."""
    key = (side, float(height))
    if key not in ctx.memo:
        ctx.memo[key] = disc_contact(ctx.poses, height, ctx.tip_radius, side)
    return ctx.memo[key]


def _slack(frame_verts: np.ndarray) -> np.ndarray:
    """(..., M) half the largest vertex move (mm) between each of M successive samples (..., M, n,
    2) and its neighbours, in the jaw frame: the gap to a fixed point changes by at most about that
    much between samples (a rigid motion's largest point speed is at a vertex of the convex part;
    25 % over the chord for the curvature)."""
    step = np.linalg.norm(np.diff(frame_verts, axis=-3), axis=-1).max(axis=-1)          # (..., M−1)
    s = np.zeros(frame_verts.shape[:-2])
    s[..., :-1] = step
    s[..., 1:] = np.maximum(s[..., 1:], step)
    return 0.5 * 1.25 * s


def _signed_distance(points: np.ndarray, verts: np.ndarray):
    """Signed distance (mm) from points (..., 2) to convex CCW polygons (..., n, 2)
    (broadcast against each other): (...), negative inside; with the nearest boundary point
    (..., 2) and the outward normal there (..., 2)."""
    a = verts
    b = np.roll(verts, -1, axis=-2)
    p = points[..., None, :]
    d = b - a
    ln = np.linalg.norm(d, axis=-1)
    nrm = np.stack([d[..., 1], -d[..., 0]], axis=-1) / ln[..., None]         # outward for a CCW polygon
    u = np.clip(np.sum((p - a) * d, axis=-1) / (ln * ln), 0.0, 1.0)
    q = a + u[..., None] * d                                                 # (..., n, 2)
    dist = np.linalg.norm(p - q, axis=-1)
    side = np.sum((p - a) * nrm, axis=-1)                                    # (..., n)
    inside = (side <= 0).all(axis=-1)
    j = np.where(inside, np.argmax(side, axis=-1), np.argmin(dist, axis=-1))[..., None]
    sd = np.where(inside, np.take_along_axis(side, j, -1)[..., 0], np.take_along_axis(dist, j, -1)[..., 0])
    near = np.take_along_axis(q, j[..., None], -2)[..., 0, :]
    n_edge = np.take_along_axis(np.broadcast_to(nrm, q.shape), j[..., None], -2)[..., 0, :]
    away = (points - near) / np.maximum(sd, tol.divisor_floor)[..., None]
    nout = np.where((inside | (sd <= tol.on_boundary))[..., None], n_edge, away)
    return sd, near, nout


def _gap(points: np.ndarray, verts: np.ndarray) -> np.ndarray:
    """Signed distance (mm) from points (k, 2) to convex CCW polygons (M, n, 2): (k, M), negative inside (the
    cheap half of `_signed_distance`, for the touch samples)."""
    a = verts[None]
    d = np.roll(verts, -1, axis=-2)[None] - a
    p = points[:, None, None, :]
    ln2 = d[..., 0] ** 2 + d[..., 1] ** 2
    rel = p - a
    u = np.clip((rel[..., 0] * d[..., 0] + rel[..., 1] * d[..., 1]) / ln2, 0.0, 1.0)
    dist = np.hypot(rel[..., 0] - u * d[..., 0], rel[..., 1] - u * d[..., 1]).min(axis=-1)
    side = ((rel[..., 0] * d[..., 1] - rel[..., 1] * d[..., 0]) / np.sqrt(ln2)).max(axis=-1)
    return np.where(side <= 0, side, dist)


def _jaw_verts(poses, contact) -> np.ndarray:
    """(M, n, 2) the part in the jaw frame shifted so that the first tip's centre is
    at x = 0 (the centre's jaw x
    cancels: the fixturing tip is placed relative to it)."""
    return poses.vertices - np.stack([contact.centre[:, 0], np.zeros(len(contact.centre))], -1)[:, None, :]


def _early_ok(ctx: ToleranceContext, side: str, h_first: float, centres, gap, verts) -> np.ndarray:
    """(k,) the tips (centres (k, 2)) keep more than min_gap from every pose before θd − angle_tol, given
    their gaps (k, E) at the E early samples with the poses verts (E, n, 2): a sample passes when its gap
    less the slack to its neighbours (`_slack`) exceeds min_gap, fails when the gap itself does not; the
    undecided ones are re-sampled REFINE times finer between their neighbours (undecided there: failed)."""
    margin = gap - ctx.min_gap
    sure = margin - _slack(verts)[None] > 0
    ok = (margin > 0).all(axis=1)
    undecided = ~sure & (margin > 0)
    cols = np.flatnonzero(undecided[ok].any(axis=0)) if ok.any() else np.zeros(0, int)
    if cols.size == 0:
        return ok
    early_thetas = ctx.samples[:gap.shape[1]]
    lo, hi = early_thetas[np.maximum(cols - 1, 0)], early_thetas[np.minimum(cols + 1, len(early_thetas) - 1)]
    fine = np.linspace(lo, hi, REFINE, axis=1)                                  # (c, REFINE)
    fine_contact = disc_contact(pose(ctx.geometry, fine.ravel()), h_first, ctx.tip_radius, side)
    fine_verts = _jaw_verts(pose(ctx.geometry, fine.ravel()), fine_contact)
    fine_gaps = (_gap(centres, fine_verts) - ctx.tip_radius).reshape(len(centres), len(cols), REFINE)
    fine_slack = _slack(fine_verts.reshape(len(cols), REFINE, *fine_verts.shape[1:]))
    resolved = (fine_gaps - fine_slack[None] > ctx.min_gap).all(axis=-1) & bool(fine_contact.found.all())
    return ok & (resolved | ~undecided[:, cols]).all(axis=1)


def _touch(ctx: ToleranceContext, side: str, h_first: float, centres: np.ndarray):
    """For fixturing-tip centres (k, 2) relative to the side's first tip centre (x offset,
    height) on a jaw whose first tip is at h_first (mm): (early_ok (k,), landing sample index
    (k,), −1 if it does not touch by θd + tol)."""
    r, L = ctx.tip_radius, ctx.geometry.size
    c = _contact(ctx, side, h_first)
    verts = _jaw_verts(ctx.poses, c)
    gap = _gap(centres, verts) - r                                                             # (k, M)
    early = ctx.samples <= ctx.theta_d - ctx.angle_tol
    ok = _early_ok(ctx, side, h_first, centres, gap[:, early], verts[early]) & bool(c.found[early].all())
    # the approach corridor: the θ = 0 pose slid away from the jaw by the opening
    # (`accessibility.early_region`)
    # (a moved first tip that misses the part at θ = 0 has no pose there: `ok` is already False for it)
    if ctx.opening > 0 and bool(c.found[0]):
        sgn = -1.0 if side == "right" else 1.0
        v0 = verts[0]
        hull = shapely.convex_hull(shapely.multipoints(np.concatenate([v0, v0 + [sgn * ctx.opening, 0.0]])))
        d = shapely.distance(shapely.points(centres), hull)
        inside = shapely.contains_xy(hull, centres[:, 0], centres[:, 1])
        ok &= np.where(inside, -1.0, d) - r > ctx.min_gap
    band = ~early & c.found
    touched = band[None] & (gap <= tol.touch_gap_rel * L)
    land = np.where(touched.any(axis=1), np.argmax(touched, axis=1), -1)
    return ok, land


def _toppling_ok(ctx: ToleranceContext, nums: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """(k,) the toppling verdict of each moved (dA, dA') (exact, one call per distinct dA')."""
    dA = np.round(nums[0] + offsets[:, 0], 12)
    dAp = np.round(nums[1] + offsets[:, 1], 12)
    out = np.zeros(len(offsets), bool)
    for hp in np.unique(dAp):
        rows = np.flatnonzero(dAp == hp)
        hs, inv = np.unique(dA[rows], return_inverse=True)
        ok = toppling.verdict_ok_many(ctx.geometry, hs, float(hp), ctx.theta_d, thetas=ctx.thetas,
                                      tip_radius=ctx.tip_radius, frame=ctx.frame)
        out[rows] = ok[inv]
    return out


def _fixturing_ok(ctx: ToleranceContext, nums: np.ndarray, offsets: np.ndarray, fail_fast: bool = False):
    """(k,) early touch, landing and closure at the reached pose of each moved design (module docstring);
    fail_fast: return False (not an array) at the first failing jaw check (for a box's all())."""
    moved, inverse = np.unique(np.round(nums[None] + offsets, 12), axis=0, return_inverse=True)
    k = len(moved)
    early = np.ones(k, bool)
    land = np.zeros((k, 2), int)
    # per jaw: the columns of nums holding its first tip's height, its fixturing tip's height and x offset
    for col, (side, first_col, height_col, offset_col) in enumerate(SIDES):
        # a jaw's touch depends on its own three numbers only: one check per distinct triple
        triples, back = np.unique(moved[:, [first_col, offset_col, height_col]], axis=0, return_inverse=True)
        t_ok, t_land = np.ones(len(triples), bool), np.zeros(len(triples), int)
        first_heights = np.unique(triples[:, 0])
        for h in first_heights[np.argsort(-np.abs(first_heights - np.median(first_heights)), kind="stable")]:
            rows = np.flatnonzero(triples[:, 0] == h)
            t_ok[rows], t_land[rows] = _touch(ctx, side, float(h), triples[rows, 1:])
            if fail_fast and not (t_ok[rows].all() and (t_land[rows] >= 0).all()):
                return False
        early &= t_ok[back.reshape(-1)]
        land[:, col] = t_land[back.reshape(-1)]
    ok = early & (land >= 0).all(axis=1)
    rows = np.flatnonzero(ok)
    if rows.size:
        stop_pose = land[rows].max(axis=1)                      # the later touch: where the part stops
        verts = ctx.poses.vertices[stop_pose]                   # (k', n, 2) relative to C
        points = np.zeros((len(rows), 4, 2))
        normals = np.zeros_like(points)
        found = np.ones(len(rows), bool)
        for col, (side, first_col, height_col, offset_col) in enumerate(SIDES):
            for h in np.unique(moved[rows, first_col]):
                sub = np.flatnonzero(moved[rows, first_col] == h)
                c = _contact(ctx, side, float(h))
                j = stop_pose[sub]
                points[sub, col], normals[sub, col] = c.point[j], c.normal[j]
                found[sub] &= c.found[j]
                centre = np.stack([moved[rows[sub], offset_col] + c.centre[j, 0],
                                   moved[rows[sub], height_col]], -1)
                _, points[sub, 2 + col], normals[sub, 2 + col] = _signed_distance(centre, verts[sub])
        q = closure_margin(contact_wrenches(points, normals, ctx.geometry.size))
        ok[rows] &= found & (q > ctx.min_closure)
    return ok[inverse.reshape(-1)]


def criteria_ok(ctx: ToleranceContext, nums, offsets) -> np.ndarray:
    """(k,) every criterion (toppling, early touch with the angular tolerance, landing, form closure at the
    reached pose) holds for the design numbers nums (6,) moved by each row of offsets (k, 6), mm."""
    nums = np.asarray(nums, float)
    offsets = np.atleast_2d(np.asarray(offsets, float))
    return _toppling_ok(ctx, nums, offsets) & _fixturing_ok(ctx, nums, offsets)


def _topple_box_ok(ctx, nums, t) -> bool:
    offs = np.array([(a, b, 0, 0, 0, 0) for a in np.linspace(-t, t, 5) for b in (-t, 0.0, t)], float)
    return bool(_toppling_ok(ctx, nums, offs).all())


def _fixturing_box_ok(ctx, nums, t) -> bool:
    return bool(np.all(_fixturing_ok(ctx, nums, box_grid(t), fail_fast=True)))


def _bisect(ok, start: float, cap: float, ratio: float) -> float:
    """The largest t in [0, cap] with ok(t), to a relative step `ratio`: 0 when ok fails at start·ratio⁻⁸ ...
    or at the nominal design (t → 0); geometric bisection between the last pass and the first failure."""
    if not ok(0.0):
        return 0.0
    lo, hi = 0.0, None
    t = min(start, cap)
    while hi is None:                                  # bracket: grow from start up to cap, or shrink down
        if ok(t):
            lo = t
            if t >= cap:
                return cap
            t = min(2.0 * t, cap)
        else:
            hi = t
            if lo == 0.0:
                floor = start / 256.0
                while hi > floor and not ok(hi / 4.0):
                    hi /= 4.0
                lo = hi / 4.0 if hi > floor else 0.0
                if lo == 0.0:
                    return 0.0
    while hi / lo > ratio:
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def tolerance(ctx: ToleranceContext, tip, *, ratio: float = 1.1) -> float:
    """The design's tolerance t (mm): the largest t with every criterion holding on the box ±t of
    its six numbers (module docstring), found to a relative step `ratio`, at most 0.05 × the
    part's size; 0 when the design itself fails a criterion.  tip: a `search.TipDesign` (its
    early-touch clearance starts the search)."""
    nums = numbers(tip)
    L = ctx.geometry.size
    cap = 0.05 * L
    start = max(float(tip.margins.get("early_touch_clearance") or 0.0), tol.box_search_start_rel * L)
    t_fix = _bisect(lambda t: _fixturing_box_ok(ctx, nums, t), start, cap, ratio)
    if t_fix == 0.0:
        return 0.0
    if _topple_box_ok(ctx, nums, t_fix):
        return t_fix
    return _bisect(lambda t: _topple_box_ok(ctx, nums, t), t_fix / 2, t_fix, ratio)
