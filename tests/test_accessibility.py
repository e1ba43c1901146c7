"""Accessibility (paper Section 5.1) cross-checked against the paper's critical height h_c (eq. 32,
MECHANICS.md), the trajectory's frame contract, and the closure margin against an LP."""
import re

import numpy as np
import pytest
from scipy.optimize import linprog

import jawgen
from jawgen.grasp.accessibility import critical_height, fixturing_candidates
from jawgen.grasp.closure import closure_margin, contact_wrenches
from jawgen.grasp.trajectory import trajectory
from jawgen.mechanics import radius
from jawgen.mechanics.heights import disc_contact, pose, tip_contact


def test_trajectory_frame_contract(lever):
    g = lever.geometry
    td = radius.resolve_target(g)
    tr = trajectory(g, td, 20.0, 9.0, 0.0)
    V0 = tr.part_vertices("right", [0.0])[0]
    # x = 0 where tip A touches the part at θ = 0: the right boundary at z = 20 mm is at x = 0
    c = tip_contact(pose(g, [0.0]), 20.0, "right")
    X0 = tr.offset("right", [0.0])[0]
    assert c.point[0, 0] + X0 == pytest.approx(0.0, abs=1e-12)
    assert np.min(V0[:, 1]) == pytest.approx(0.0, abs=1e-12)            # z = 0 is the table
    # the tip stays on the part's boundary at every θ (contact maintained)
    for th in np.radians([5, 17, 29.5, 36]):
        ct = tip_contact(pose(g, [th]), 20.0, "right")
        assert ct.point[0, 0] + tr.offset("right", [th])[0] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("r", [0.0, 1.5])
def test_trajectory_memo_gives_the_same_motion(lever, r):
    """A memo shared by the calls of one search reuses each jaw's own motion (a_x, contact-change breaks) and
    the grid pose: every trajectory equals the one built without it, in any order, and errors are the same."""
    g = lever.geometry
    td = radius.resolve_target(g)
    memo = {}
    pairs = [(14.0, 9.0), (20.0, 9.0), (14.0, 10.3), (12.1, 10.3), (20.0, 9.0), (45.0, 9.0), (14.0, -5.0)]
    for dA, dAp in pairs:
        try:
            plain = trajectory(g, td, dA, dAp, r)
        except ValueError as exc:
            with pytest.raises(ValueError, match=re.escape(str(exc))):
                trajectory(g, td, dA, dAp, r, memo=memo)
            continue
        shared = trajectory(g, td, dA, dAp, r, memo=memo)
        assert shared.a_x == plain.a_x
        assert shared.breaks == plain.breaks and shared.side_breaks == plain.side_breaks
    assert any(k[0] == "breaks" for k in memo)          # the memo was used


def test_trajectory_finds_a_loss_of_contact_between_its_samples():
    """A 95 m part (found by the fuzz test): turning 0.02° moves its top by ~30 mm, so a 1 mm tip near the top
    passes over it for 0.009° between two trajectory samples.  The trajectory must say the tip loses the part
    (the sweep would otherwise get no offset there), and the search turn that into a reason, not an internal
    error."""
    part = jawgen.Part(outline=[[0.0, 0.0], [44.5, 0.0], [0.125, 83.9794337155869], [0.0, 83.75]],
                       com=[11.15625, 41.93235842889672], mu_table=0.0, mu_tip=2.8e-187,
                       target_angle=83.9794337155869, units="m", thickness=15.86)
    g = part.geometry
    h, r = 39348.543639, 1.0
    td = g.target_angle
    # the trajectory's samples
    th = np.linspace(0.0, td * (1 - 1e-12), int(np.ceil(td / np.radians(0.02))) + 1)
    # every sample touches: the loss is between
    assert disc_contact(pose(g, th), h, r, "right").found.all()
    with pytest.raises(
        ValueError, match=r"right jaw's first tip at 39348.543639 mm loses the part at 62\.14"
    ):
        trajectory(g, td, h, 94.98, r)
    d = jawgen.design(part)
    assert not d.feasible and any("loses the part" in s for s in d.reasons)


@pytest.mark.parametrize("dA", [9.0, 14.0, 20.0])
def test_sweep_accessibility_implies_critical_height(lever, dA):
    """Every B the sweep test accepts on an edge with A on a single edge satisfies the local test dB < h_c."""
    g = lever.geometry
    td = radius.resolve_target(g)
    tr = trajectory(g, td, dA, 8.7, 0.0)
    hs = np.linspace(1.0, 50.0, 300)
    # rad: close to the local (instantaneous) test
    tol = 0.002
    # at so small a tolerance the clearances near h_c are a few µm: certify the earlier poses' region to 0.25
    # µm
    c = fixturing_candidates(tr, "right", hs, angle_tol=tol, opening=0.0, tol=2.5e-4)
    pd = pose(g, [td * (1 - 1e-12)])
    cA = tip_contact(pd, dA, "right")
    checked = 0
    for h, ok, e in zip(hs, c.accessible, c.edge, strict=True):
        if not ok or e < 0:
            continue
        cB = tip_contact(pd, h, "right")
        hc = critical_height(cA.start, cA.phi, dA, cB.start, cB.phi)[0]
        # a point above h_c recedes; near h_c its rate → 0, so with a finite tolerance and the 2 µm minimum
        # gap points within a few tenths of a mm of h_c may still pass: allow that slack, no more
        assert h <= hc + 0.3, (h, hc)
        checked += 1
    assert checked >= 5


def test_printed_B_is_above_critical_height(lever):
    g = lever.geometry
    td = radius.resolve_target(g)
    pd = pose(g, [td * (1 - 1e-12)])
    cA, cB = tip_contact(pd, 9.0, "right"), tip_contact(pd, 27.0, "right")
    hc = critical_height(cA.start, cA.phi, 9.0, cB.start, cB.phi)[0]
    assert 26.0 < hc < 27.0                                               # 2.66 cm < dB = 2.7 cm


def _lp_closure(P, N):
    f = -N
    m = P[:, 0] * f[:, 1] - P[:, 1] * f[:, 0]
    W = np.column_stack([f, m]).T
    if np.linalg.matrix_rank(W, tol=1e-9) < 3:
        return False
    return linprog(np.zeros(4), A_eq=W, b_eq=np.zeros(3), bounds=[(1, None)] * 4, method="highs").status == 0


def test_closure_margin_sign_matches_lp():
    rng = np.random.default_rng(7)
    agree = 0
    for _ in range(400):
        ang = rng.uniform(0, 2 * np.pi, 4)
        N = np.column_stack([np.cos(ang), np.sin(ang)])
        P = rng.uniform(-1, 1, (4, 2))
        q = closure_margin(contact_wrenches(P, N, 1.0))
        if abs(q) < 1e-9:
            continue
        assert (q > 0) == _lp_closure(P, N)
        agree += 1
    assert agree > 350


@pytest.mark.slow
@pytest.mark.parametrize("dA, dAp, r", [(12.0, 9.3, 1.0), (20.0, 9.0, 0.0), (16.0, 10.3, 1.0)])
def test_early_region_contains_dense_poses_and_is_tight(lever, dA, dAp, r):
    """The certified region the fixturing tips are tested against holds every earlier pose (θ every 0.005°,
    and the approach corridor's end) and exceeds them by no more than a few times its tolerance."""
    import shapely

    from jawgen.grasp.accessibility import early_region

    g = lever.geometry
    td = radius.resolve_target(g)
    tr = trajectory(g, td, dA, dAp, r)
    stop = td - lever.gripper.angle_tol
    tol = 1e-3
    for side in ("right", "left"):
        region = early_region(tr, side, stop, opening=30.0, tol=tol)
        th = np.linspace(0.0, stop, int(np.degrees(stop) / 0.005) + 1)
        V = tr.part_vertices(side, th).reshape(-1, 2)
        sgn = -1.0 if side == "right" else 1.0
        V = np.concatenate([V, tr.part_vertices(side, [0.0])[0] + [sgn * 30.0, 0.0]])
        outside = ~shapely.contains_xy(region, V[:, 0], V[:, 1])
        assert not outside.any(), f"{side}: {outside.sum()} pose vertices outside the region"
        union = shapely.union_all(shapely.polygons(tr.part_vertices(side, th[::4])))
        # the region's boundary is within a few tolerances of the dense poses' (the sampled union undercuts by
        # at most the chord error, ~1e-5 mm here; kinks of X(θ) at contact changes add a little)
        assert shapely.hausdorff_distance(region.exterior, shapely.union(union, shapely.convex_hull(
            shapely.multipoints(V[-len(g.vertices):].tolist() + tr.part_vertices(side, [0.0])[0].tolist()))
        ).exterior, densify=0.05) < 0.05


def test_fixturing_clearance_is_conservative(lever):
    """A fixturing tip's clearance to the certified region is at most its clearance to dense sampled poses."""
    import shapely

    g = lever.geometry
    td = radius.resolve_target(g)
    tr = trajectory(g, td, 12.0, 9.3, 1.0)
    hs = np.linspace(1.0, 50.0, 120)
    tol = lever.gripper.angle_tol
    for side in ("right", "left"):
        c = fixturing_candidates(tr, side, hs, tol, opening=0.0)
        th = np.linspace(0.0, td - tol, 4000)
        polys = shapely.polygons(tr.part_vertices(side, th))
        ok = c.found & np.isfinite(c.clearance)
        for centre, clr in zip(c.centre[ok], c.clearance[ok], strict=True):
            p = shapely.Point(centre)
            inside = shapely.contains(polys, p).any()
            d = shapely.distance(polys, p).min() if not inside else -1.0
            if not inside:
                assert clr <= d - tr.tip_radius + 1e-9
                assert clr >= d - tr.tip_radius - 0.05                  # and not needlessly pessimistic
            else:
                assert clr < 0


def test_trajectory_accel_bound_covers_the_offset_curvature(lever):
    """offset_accel_bound(side, a, b) ≥ |X''| on [a, b] (fine central differences), for random sub-intervals
    of each smooth piece; the contact-change breaks separate different contacts to 1e-12 rad."""
    from jawgen.grasp.trajectory import _contact_id

    g = lever.geometry
    td = radius.resolve_target(g)
    rng = np.random.default_rng(3)
    for dA, dAp, r in ((12.0, 9.3, 1.0), (20.0, 9.0, 0.0)):
        tr = trajectory(g, td, dA, dAp, r)
        for side in ("right", "left"):
            for t0, t1, _ in tr.segments(side):
                for _ in range(6):
                    a, b = np.sort(rng.uniform(t0, t1, 2))
                    x = np.linspace(a, b, 201)
                    step = 1e-4
                    x = x[(x - step > t0) & (x + step < t1)]
                    if x.size == 0:
                        continue
                    d2 = np.abs(
                        tr.offset(side, x + step) - 2 * tr.offset(side, x) + tr.offset(side, x - step)
                    )
                    assert tr.offset_accel_bound(side, a, b) >= d2.max() / step ** 2 - 1e-6
        # every break is a landing or a place where a first tip's contact changes, located to 1e-10 rad
        landings = [a for a in radius.landing_angles(g.vertices)[0][1:] if 0 < a < td]
        for t in tr.breaks[1:-1]:
            if min([abs(t - a) for a in landings] + [1.0]) < 1e-12:
                continue
            changes = [len(set(_contact_id(g, [t - 1e-10, t + 1e-10], tr.tip_height(s), r, s))) > 1
                       for s in ("right", "left")]
            assert any(changes), f"break at {np.degrees(t):.6f}° is neither a landing nor a contact change"
