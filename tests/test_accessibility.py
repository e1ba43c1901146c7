"""Accessibility (paper Section 5.1) cross-checked against the paper's critical height h_c (eq. 32, MECHANICS.md),
the trajectory's frame contract, and the closure margin against an LP."""
import math

import numpy as np
import pytest
from scipy.optimize import linprog

import jawgen
from jawgen.grasp.accessibility import critical_height, fixturing_candidates
from jawgen.grasp.closure import closure_margin, contact_wrenches
from jawgen.grasp.trajectory import trajectory
from jawgen.mechanics import radius
from jawgen.mechanics.heights import pose, tip_contact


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
        V = tr.part_vertices("right", [th])[0]
        ct = tip_contact(pose(g, [th]), 20.0, "right")
        assert ct.point[0, 0] + tr.offset("right", [th])[0] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("dA", [9.0, 14.0, 20.0])
def test_sweep_accessibility_implies_critical_height(lever, dA):
    """Every B the sweep test accepts on an edge with A on a single edge satisfies the local test dB < h_c."""
    g = lever.geometry
    td = radius.resolve_target(g)
    tr = trajectory(g, td, dA, 8.7, 0.0)
    hs = np.linspace(1.0, 50.0, 300)
    tol = 0.002                                                  # rad: close to the local (instantaneous) test
    c = fixturing_candidates(tr, "right", hs, angle_tol=tol, opening=0.0)
    pd = pose(g, [td * (1 - 1e-12)])
    cA = tip_contact(pd, dA, "right")
    checked = 0
    for h, ok, e in zip(hs, c.accessible, c.edge):
        if not ok or e < 0:
            continue
        cB = tip_contact(pd, h, "right")
        hc = critical_height(cA.start, cA.phi, dA, cB.start, cB.phi)[0]
        # a point above h_c recedes; near h_c its rate → 0, so with a finite tolerance and the 2 µm minimum gap
        # points within a few tenths of a mm of h_c may still pass: allow that slack, no more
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
