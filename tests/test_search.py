"""Tip design (issue 3): complete designs are accessible and in form closure by checks written independently
here."""
import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from scipy.optimize import linprog

import jawgen
from jawgen.grasp.search import check_design, design

try:
    from . import strategies
except ImportError:  # pragma: no cover
    import strategies


# ---- independent geometry: poses and jaw offsets from shapely, not from jawgen's contact code --------------

def _pose_polygon(vertices, theta):
    """The part rotated by θ with its lowest (left-most on a tie) vertex at the origin."""
    c, s = math.cos(theta), math.sin(theta)
    P = vertices @ np.array([[c, s], [-s, c]])
    zmin = P[:, 1].min()
    low = np.flatnonzero(P[:, 1] <= zmin + 1e-9 * np.ptp(P))
    piv = P[low[np.argmin(P[low, 0])]]
    return P - piv


def _tip_centre_x(P, height, r, side):
    """x of a disc tip centre at `height` pushing on polygon P from `side` (shapely buffer ∩ horizontal
    line)."""
    grown = shapely.Polygon(P).buffer(r, quad_segs=256) if r > 0 else shapely.Polygon(P)
    line = shapely.LineString([(-1e4, height), (1e4, height)])
    xs = np.asarray(grown.intersection(line).coords)[:, 0] if r >= 0 else None
    return xs.max() if side == "right" else xs.min()


def _jaw_frame_pose(vertices, theta, d, r, side, x0):
    P = _pose_polygon(vertices, theta)
    return P + np.array([x0 - _tip_centre_x(P, d, r, side), 0.0])


def _closure_lp(points, normals):
    """Independent form-closure test: λ_i >= 1 with Σ λ_i w_i = 0 and the wrenches spanning R³."""
    f = -np.asarray(normals)
    m = points[:, 0] * f[:, 1] - points[:, 1] * f[:, 0]
    W = np.column_stack([f, m]).T                      # 3 x 4
    if np.linalg.matrix_rank(W, tol=1e-9) < 3:
        return False
    res = linprog(np.zeros(4), A_eq=W, b_eq=np.zeros(3), bounds=[(1, None)] * 4, method="highs")
    return res.status == 0


def check_complete_design(part, d, n_theta=2000):
    """B and B' outside every earlier pose (dense θ, independent geometry); on the final outline; LP
    closure."""
    g = part.geometry
    r = part.gripper.tip_radius
    sc = part.scale
    tips = d.to_dict()["tips"]
    td = d.analysis.theta_d
    tol = part.gripper.angle_tol
    V = g.vertices
    for first, second, side in (("d_A", "d_B", "right"), ("d_A_prime", "d_B_prime", "left")):
        dA, dB = tips[first] * sc, tips[second] * sc
        # jaw frame: the first tip's contact at θ = 0 is at x = 0; its centre at ±r·n_x (recover from the
        # design)
        key = "A" if side == "right" else "A_prime"
        xA_centre = d.best.centres[key][0]
        xB = xA_centre + (tips["x_AB"] if side == "right" else tips["x_A_prime_B_prime"]) * sc * (
            -1 if g.mirrored else 1)
        B = shapely.Point(xB, dB)
        final = shapely.Polygon(_jaw_frame_pose(V, td * (1 - 1e-12), dA, r, side, xA_centre))
        assert abs(final.exterior.distance(B) - r) < 1e-6 * g.size + 1e-9, "B not on the final outline"
        if r > 0:
            assert not final.contains(B)
        for th in np.linspace(0, td - tol, n_theta):
            poly = shapely.Polygon(_jaw_frame_pose(V, th, dA, r, side, xA_centre))
            if not poly.is_valid:
                poly = poly.buffer(0)
            gap = poly.exterior.distance(B) * (-1 if poly.contains(B) else 1) - r
            assert gap > -1e-9 * g.size, f"{second} touches the part at {math.degrees(th):.3f}° (gap {gap})"
    c = d.best.contacts
    pts = np.array([c[k]["point"] for k in ("A", "A_prime", "B", "B_prime")])
    nrm = np.array([c[k]["normal"] for k in ("A", "A_prime", "B", "B_prime")])
    assert _closure_lp(pts, nrm), "the four contacts are not in form closure"


def test_lever_design_complete_and_checked(lever):
    d = design(lever)
    assert d.feasible
    doc = d.to_dict()
    assert set(doc["tips"]) == {"d_A", "d_A_prime", "d_B", "d_B_prime", "x_AB", "x_A_prime_B_prime"}
    assert doc["margins"]["form_closure"] > 0 and doc["margins"]["toppling"] > 0
    assert 1 <= len(doc["alternatives"]) <= 10
    check_complete_design(lever, d, n_theta=600)


def test_lever_design_at_paper_heights(lever):
    # dA' = 0.9 cm, dA = 2.0 cm (MECHANICS.md reading): B on the right chain's upper edge e2, B' on the left
    # edge e5
    d = design(lever, d_A=2.0, d_A_prime=0.9)
    assert d.feasible
    doc = d.to_dict()
    assert doc["tips"]["d_A"] == pytest.approx(2.0) and doc["tips"]["d_A_prime"] == pytest.approx(0.9)
    assert doc["contact_edges"]["B"] == 2 and doc["contact_edges"]["B_prime"] in (4, 5)
    assert doc["contact_edges"]["A"] == [2, 1]
    check_complete_design(lever, d, n_theta=600)


def test_printed_section6_design_B_not_accessible(lever):
    point_tips = dataclasses.replace(lever, gripper=dataclasses.replace(lever.gripper, tip_radius=0.0))
    res = check_design(point_tips, d_A=0.9, d_A_prime=2.0, d_B=2.7, d_B_prime=3.0)
    assert not res["B"]["ok"] and "not accessible" in res["B"]["message"]
    assert not res["toppling"]["ok"] and res["toppling"]["criterion"] == "rolling"
    # the MECHANICS.md reading of the same numbers works
    assert check_design(point_tips, d_A=2.0, d_A_prime=0.9, d_B=2.7, d_B_prime=3.0)["ok"]


def test_infeasible_part_gives_reasons(cli, tmp_path):
    r = cli("design", "parts/no-grasp-plate.toml", "-o", tmp_path / "o", "--no-report", "--jaws", "none")
    assert r.returncode == 1, r.stdout + r.stderr
    import json
    doc = json.loads((tmp_path / "o" / "design.json").read_text())
    assert doc["feasible"] is False and doc["reasons"]
    assert any(k in doc["reasons"][0] for k in ("rolling", "jamming", "closing", "contact", "pivot_slip"))
    assert not list((tmp_path / "o").glob("*.stl"))


PARTS = Path(__file__).resolve().parents[1] / "parts"


def test_explain_false_drops_only_the_reasons(lever):
    """design(..., explain=False), for sweeps that keep only designs: no reasons for a part with no design
    (whose explanation and other drives' searches cost more than the search), the same design for a part with
    one."""
    plate = jawgen.load_part(PARTS / "no-grasp-plate.toml")
    quiet = design(plate, explain=False)
    assert not quiet.feasible and quiet.reasons == () and design(plate).reasons
    assert design(lever, explain=False).to_dict() == design(lever).to_dict()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["videotape-lever", "triangle", "hexagon", "wedge-rightward"])
def test_branch_and_bound_gives_the_exhaustive_result(name):
    """The search skips (dA, dA') choices whose score bound cannot reach the returned list: the same designs,
    alternatives and margins as visiting every choice."""
    part = jawgen.load_part(PARTS / f"{name}.toml")
    assert design(part).to_dict() == design(part, exhaustive=True).to_dict()


@pytest.mark.slow
@settings(max_examples=8, deadline=None, suppress_health_check=list(HealthCheck))
@given(strategies.convex_parts(3, 8))
def test_branch_and_bound_on_random_parts(spec):
    p0 = jawgen.Part(outline=spec.vertices, com=spec.com, mu_table=spec.mu_table, mu_tip=spec.mu_tip,
                     target_angle=1.0, thickness=5.0)
    rng = jawgen.analyze(p0).range
    target = 0.6 * math.degrees(min([a for a, _ in rng.landings] + [rng.theta_n]))
    if target < 2:
        return
    part = dataclasses.replace(p0, target_angle=target)
    fast, full = design(part, per_side=40), design(part, per_side=40, exhaustive=True)
    assert fast.to_dict() == full.to_dict()


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=list(HealthCheck))
@given(strategies.convex_parts(3, 8))
def test_random_part_designs_are_accessible_and_closed(spec):
    target = None
    p0 = jawgen.Part(outline=spec.vertices, com=spec.com, mu_table=spec.mu_table, mu_tip=spec.mu_tip,
                     target_angle=1.0, thickness=5.0, gripper={"tip_radius": 0.0})
    rng = jawgen.analyze(p0).range
    # a target half-way to the first landing (or to θt if that comes first)
    first = min([a for a, _ in rng.landings] + [rng.theta_n])
    target = 0.6 * math.degrees(min(first, rng.theta_n))
    if target < 2:
        return
    part = dataclasses.replace(p0, target_angle=target)
    part = jawgen.Part(outline=spec.vertices, com=spec.com, mu_table=spec.mu_table, mu_tip=spec.mu_tip,
                       target_angle=target, thickness=5.0, gripper={"tip_radius": 0.0})
    d = design(part, per_side=60)
    if d.feasible:
        check_complete_design(part, d, n_theta=300)
    else:
        assert d.reasons


# ---- issue 16.3: no self-contradiction in the reasons ------------------------------------------------------

_TRI = {"units": "mm", "thickness": 5, "outline": [[0, 0], [30, 0], [18, 40]], "com": [16, 13.333],
        "mu_table": 0.3, "mu_tip": 0.1, "epsilon": 0.5, "target_angle": 45}


def _reasons(**over):
    from jawgen.part import part_from_dict

    d = design(part_from_dict({**_TRI, **over}, name="t"))
    assert not d.feasible
    return d.reasons


def test_point_tips_get_no_tip_radius_advice():
    """With tip_radius = 0: no "not tips of radius 0 mm; try a smaller tip_radius"."""
    text = " ".join(_reasons(gripper={"tip_radius": 0, "table_gap": 45}))
    assert "radius 0 mm" not in text and "tip_radius" not in text and "table_gap" in text


def test_reasons_cite_only_changes_that_help():
    """epsilon = 0: no "a lower A' (epsilon)"; a jamming height that does not depend on mu_tip: no friction
    advice; the furthest-reaching height is said to be that (and what the next one up does), near-duplicate
    dA' once."""
    reasons = _reasons(epsilon=0, mu_tip=0.6, target_angle=82)
    text = " ".join(reasons)
    assert "epsilon" not in text and "mu_tip" not in text
    assert "gets furthest (to 50.2°)" in text and "the next height tried" in text
    assert reasons[-1].endswith("try a target angle below 50.2°")
    heights = [float(re.search(r"dA' = ([\d.]+)", r).group(1)) for r in reasons if r.startswith("jamming")]
    assert all(abs(a - b) > 0.005 * 40 for i, a in enumerate(heights) for b in heights[i + 1:])
