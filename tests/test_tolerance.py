"""grasp.tolerance: the box ±t of the six design numbers every criterion survives (issue 17 §2,
docs/tolerance.md).

The bisection samples the box on a grid; here the criteria are re-checked at the box's 64 corners and at
random points inside it (all must hold), and a move within ±1.5 t that fails is searched on the corners, edges
and face centres of boxes between t and 1.5 t.  A design that fails a criterion itself, and a part with no
design, give 0.
"""
import dataclasses
import json
import math

import numpy as np
import pytest
from conftest import PARTS, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import jawgen
from jawgen.grasp import tolerance as T
from jawgen.grasp.accessibility import ACCESS_MIN_GAP
from jawgen.grasp.search import MIN_CLOSURE

try:  # tests/ may or may not be a package
    from . import strategies
except ImportError:  # pragma: no cover
    import strategies


@pytest.fixture(scope="module")
def lever_design(lever):
    return jawgen.design(lever)


def _ctx(design):
    part, g = design.part, design.part.geometry
    grip = part.gripper
    opening = grip.stroke / 2 if grip.stroke else float(np.ptp(g.vertices[:, 0]))
    return T.tolerance_context(
        g,
        design.analysis.theta_d,
        angle_tol=grip.angle_tol,
        tip_radius=grip.tip_radius,
        opening=opening,
        min_gap=max(ACCESS_MIN_GAP, 5e-4 * g.size),
        min_closure=MIN_CLOSURE,
    )


@pytest.mark.slow   # ~10 s of CPU: a few hundred exact verdicts of the lever
def test_moves_within_t_keep_every_criterion_and_some_within_1_5t_break_one(lever_design):
    best = lever_design.best
    t = best.tolerance
    L = lever_design.part.geometry.size
    assert t is not None and 0 < t < 0.05 * L             # computed, and found below the search's cap
    ctx = _ctx(lever_design)
    assert T.tolerance(ctx, best) == pytest.approx(t)      # the search's value is the function's
    nums = T.numbers(best)
    rng = np.random.default_rng(17)
    inside = np.concatenate([T.box_grid(t, 2), rng.uniform(-t, t, (300, 6))])
    assert T.criteria_ok(ctx, nums, inside).all()
    # each criterion family separately at the corners: the conjunction is not hiding a failing part
    assert T._toppling_ok(ctx, nums, T.box_grid(t, 2)).all()
    outside = np.concatenate([T.box_grid(s * t, 3) for s in (1.15, 1.3, 1.5)])
    assert not T.criteria_ok(ctx, nums, outside).all()


def test_a_failing_design_has_zero_tolerance(lever_design):
    best = lever_design.best
    # B pushed 1 mm into the part: it touches long before θd − angle_tol
    bad = dataclasses.replace(best, x_AB=best.x_AB - 1.0, tolerance=None)
    ctx = _ctx(lever_design)
    assert not T.criteria_ok(ctx, T.numbers(bad), np.zeros((1, 6)))[0]
    assert T.tolerance(ctx, bad) == 0.0
    # A moved out of the toppling band: the toppling verdict fails at the design itself
    low = dataclasses.replace(best, d_A=0.2 * best.d_A, tolerance=None)
    assert T.tolerance(ctx, low) == 0.0


def test_ties_prefer_the_larger_tolerance(lever_design):
    best = lever_design.best
    tied = [a for a in lever_design.alternatives if round(a.score, 9) == round(best.score, 9)]
    assert all(a.tolerance is not None and a.tolerance <= best.tolerance + 1e-12 for a in tied)
    untied = [a for a in lever_design.alternatives if round(a.score, 9) != round(best.score, 9)]
    assert all(a.tolerance is None for a in untied)


def test_design_json_and_cli_report_the_tolerance(tmp_path):
    out = tmp_path / "lever"
    proc = run_cli(
        "design",
        PARTS / "videotape-lever.toml",
        "--jaws",
        "none",
        "--no-report",
        "--no-robustness",
        "-o",
        out,
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((out / "design.json").read_text())
    assert doc["tolerance"] > 0 and doc["tolerance"] == doc["tolerance"] + 0.0
    assert f"tolerance: ±{doc['tolerance']:.4g} cm" in proc.stdout
    plate = tmp_path / "plate"
    proc = run_cli(
        "design",
        PARTS / "no-grasp-plate.toml",
        "--jaws",
        "none",
        "--no-report",
        "--no-robustness",
        "-o",
        plate,
    )
    assert proc.returncode == 1
    assert json.loads((plate / "design.json").read_text())["tolerance"] == 0.0


def test_drawing_prints_the_tolerance_on_the_tip_dimensions(lever_design):
    """The dimensioned drawing (plots.jaw_drawing_figure) prints ± on the tip heights and the offset, with the
    report's value (the design's tolerance, or the gripper clearance when tighter)."""
    pytest.importorskip("matplotlib")
    from jawgen import plots, report
    from jawgen.cad import profiles
    from jawgen.cad.build import jaw_inputs

    prof = profiles.tips_profile(jaw_inputs(lever_design)["right"])
    tol = report.drawing_tolerance(lever_design)
    assert tol == pytest.approx(min(lever_design.best.tolerance, lever_design.part.gripper.clearance))
    sc = lever_design.part.scale
    fig = plots.jaw_drawing_figure(prof, scale=sc, units="cm", tolerance=tol)
    texts = [t.get_text() for t in fig.axes[0].texts]
    mark = f"±{tol / sc:.4g}"
    assert sum(mark in s for s in texts) == len(prof.teeth) + 1          # every tip height and the offset
    plain = plots.jaw_drawing_figure(prof, scale=sc, units="cm")
    assert not any("±" in t.get_text() for t in plain.axes[0].texts)


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
@given(strategies.convex_parts(3, 8), st.sampled_from([0.0, 0.5]))
def test_random_parts_tolerance_box_holds(spec, tip_radius):
    """On random convex parts (point and round tips; about 1 in 12 draws has a design): t >= 0 and at most the
    cap; with t > 0 every criterion holds at the box's corners and at random points inside it, and below the
    cap some fails within ±1.5 t; no design gives t = 0."""
    p0 = jawgen.Part(outline=spec.vertices, com=spec.com, mu_table=spec.mu_table, mu_tip=spec.mu_tip,
                     target_angle=1.0, thickness=5.0, gripper={"tip_radius": tip_radius})
    rng = jawgen.analyze(p0).range
    target = 0.6 * math.degrees(min([a for a, _ in rng.landings] + [rng.theta_n]))
    if target < 2:
        return
    d = jawgen.design(dataclasses.replace(p0, target_angle=target), per_side=60)
    doc = d.to_dict()
    if not d.feasible:
        assert doc["tolerance"] == 0.0
        return
    t = d.best.tolerance
    assert 0.0 <= t <= 0.05 * p0.geometry.size and doc["tolerance"] == pytest.approx(t)
    ctx = _ctx(d)
    nums = T.numbers(d.best)
    if t > 0:
        pts = np.concatenate([T.box_grid(t, 2), np.random.default_rng(3).uniform(-t, t, (60, 6))])
        assert T.criteria_ok(ctx, nums, pts).all()
    if 0 < t < 0.05 * p0.geometry.size:                   # found below the cap: a move within ±1.5 t fails
        wider = np.concatenate([T.box_grid(s * t, 3) for s in (1.1, 1.2, 1.35, 1.5)])
        assert not T.criteria_ok(ctx, nums, wider).all()


@pytest.mark.slow   # a whole design search with its tolerances: ~5 s of CPU
def test_a_moved_first_tip_that_misses_the_part_fails_its_box_instead_of_crashing():
    """test_fuzz_10000's case (CI, 2026-12-22): a near-frictionless table (mu_table 9e-14), a sliver
    vertex. Moving the first tip of the box off the part left the θ = 0 pose without a contact, and the
    approach corridor of its NaN vertices raised GEOSException: `jawgen design` exited 3 (internal error)."""
    outline = [[0.0, 0.0], [32.033537885285554, 0.0], [0.0002, 67.75079417277361],
               [1.6129521848716433, 16.25], [29.22854675120136, 16.875]]
    part = jawgen.Part(units="in", thickness=8.56116150414204, outline=outline,
                       com=[15.31557115912173, 21.156448543193402], mu_table=9.353891180546535e-14,
                       mu_tip=1.0, target_angle=-61.559250866342424)
    d = jawgen.design(part)
    assert d.feasible and math.isfinite(d.best.tolerance) and d.best.tolerance >= 0
