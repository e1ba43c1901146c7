"""Part model and part files: units, hull, canonical frame, mirroring, and every validation error (API and
CLI)."""
import math

import numpy as np
import pytest

import jawgen
from jawgen.part import PartError

BASE = dict(
    outline=[[0, 0], [4, 0], [4, 3], [0, 3]], com=[2, 1.5], mu_table=0.3, mu_tip=0.2, target_angle=30.0
)


def make(**kw):
    d = dict(BASE)
    d.update(kw)
    return jawgen.Part(**d)


def test_units_convert_to_mm_and_back():
    p = make(units="cm")
    g = p.geometry
    assert np.allclose(g.vertices[1], [40, 0]) and np.allclose(g.com, [20, 15])
    assert np.allclose(g.to_file_frame(g.vertices), p.outline[[0, 1, 2, 3]])
    assert make(units="in").geometry.vertices[1, 0] == pytest.approx(4 * 25.4)


def test_hull_any_order_and_drops_inner_points():
    pts = [[4, 3], [0, 0], [2, 1], [4, 0], [0, 3], [2, 0]]       # an inner point and a collinear one
    g = make(outline=pts).geometry
    assert len(g.vertices) == 4 and g.dropped_points == 2
    assert np.allclose(g.vertices[0], [0, 0]) and np.allclose(g.vertices[1], [4, 0])
    # counter-clockwise
    v = g.vertices
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    assert area > 0


def test_translation_to_pivot():
    g = make(outline=[[10, 5], [14, 5], [14, 8], [10, 8]], com=[12, 6.5]).geometry
    assert np.allclose(g.vertices[0], [0, 0]) and np.allclose(g.com, [2, 1.5])


def test_mirroring_for_clockwise_target():
    p = make(outline=[[0, 0], [4, 0], [3, 3]], com=[2.5, 1], target_angle=-30)
    g = p.geometry
    assert g.mirrored and g.target_angle == pytest.approx(math.radians(30))
    # mirrored back to the file frame
    assert np.allclose(np.sort(g.to_file_frame(g.vertices), axis=0), np.sort(p.outline, axis=0))


def test_friction_ranges():
    p = make(mu_table=[0.2, 0.4])
    assert p.mu_table == (0.2, 0.4) and p.geometry.mu_table == pytest.approx(0.3)


@pytest.mark.parametrize("kw, field", [
    (dict(outline=[[0, 0], [1, 0]]), "outline"),                          # too few points
    (dict(outline=[[0, 0], [0, 0], [1, 0], [1, 0]]), "outline"),          # too few distinct points
    (dict(outline=[[0, 0], [1, 0], [2, 0], [3, 0]], com=[1, 0]), "outline"),   # collinear
    (dict(com=[9, 9]), "com"),                                           # COM outside
    (dict(outline=[[0, 0], [4, 0], [6, 3]], com=[5, 2]), "outline"),      # resting edge not stable
    (dict(outline=[[0, 0], [4, 1], [2, 3]], com=[2, 1.3]), "outline"),    # rests on a vertex, not an edge
    (dict(mu_table=-0.1), "mu_table"),
    (dict(mu_tip="0.2"), "mu_tip"),
    (dict(mu_tip=True), "mu_tip"),
    (dict(mu_table=[0.4, 0.2]), "mu_table"),
    (dict(mu_table=float("nan")), "mu_table"),
    (dict(units="furlong"), "units"),
    (dict(target_angle=None), "target_angle"),
    (dict(target_angle="37"), "target_angle"),
    (dict(thickness=-1), "thickness"),
    (dict(epsilon=-0.1), "epsilon"),
])
def test_validation_errors_name_the_field(kw, field):
    with pytest.raises(PartError) as e:
        make(**kw)
    assert e.value.field == field
    assert field in str(e.value)


def test_target_beyond_next_stable_orientation():
    p = make(target_angle=120)           # a 4x3 box: theta_n = 90 deg
    with pytest.raises(PartError) as e:
        jawgen.analyze(p)
    assert e.value.field == "target_angle" and "90" in str(e.value)


def test_target_edge_resolves_to_landing_angle():
    p = make(target_angle=None, target_edge=4)     # box: e4 lands at 90 deg
    assert jawgen.analyze(p).to_dict()["target_angle_deg"] == pytest.approx(90)


BAD_FILES = {
    "missing_units": ('outline = [[0,0],[4,0],[4,3],[0,3]]\ncom = [2,1.5]\nthickness = 1\nmu_table = 0.3\n'
                      'mu_tip = 0.2\ntarget_angle = 30\n', "units"),
    "unknown_unit": ('units = "furlong"\noutline = [[0,0],[4,0],[4,3],[0,3]]\ncom = [2,1.5]\nthickness = 1\n'
                     'mu_table = 0.3\nmu_tip = 0.2\ntarget_angle = 30\n', "units"),
    "collinear": ('units = "mm"\noutline = [[0,0],[1,0],[2,0]]\ncom = [1,0]\nthickness = 1\nmu_table = 0.3\n'
                  'mu_tip = 0.2\ntarget_angle = 30\n', "outline"),
    "few_points": ('units = "mm"\noutline = [[0,0],[1,0]]\ncom = [1,0]\nthickness = 1\nmu_table = 0.3\n'
                   'mu_tip = 0.2\ntarget_angle = 30\n', "outline"),
    "com_outside": ('units = "mm"\noutline = [[0,0],[4,0],[4,3],[0,3]]\ncom = [8,1.5]\nthickness = 1\n'
                    'mu_table = 0.3\nmu_tip = 0.2\ntarget_angle = 30\n', "com"),
    "unstable_rest": ('units = "mm"\noutline = [[0,0],[4,0],[6,3]]\ncom = [5,2]\nthickness = 1\n'
                      'mu_table = 0.3\nmu_tip = 0.2\ntarget_angle = 30\n', "outline"),
    "negative_mu": ('units = "mm"\noutline = [[0,0],[4,0],[4,3],[0,3]]\ncom = [2,1.5]\nthickness = 1\n'
                    'mu_table = -0.3\nmu_tip = 0.2\ntarget_angle = 30\n', "mu_table"),
    "string_mu": ('units = "mm"\noutline = [[0,0],[4,0],[4,3],[0,3]]\ncom = [2,1.5]\nthickness = 1\n'
                  'mu_table = 0.3\nmu_tip = "x"\ntarget_angle = 30\n', "mu_tip"),
    "unreachable_target": ('units = "mm"\noutline = [[0,0],[4,0],[4,3],[0,3]]\ncom = [2,1.5]\nthickness = 1\n'
                           'mu_table = 0.3\nmu_tip = 0.2\ntarget_angle = 120\n', "target_angle"),
    "missing_target": ('units = "mm"\noutline = [[0,0],[4,0],[4,3],[0,3]]\ncom = [2,1.5]\nthickness = 1\n'
                       'mu_table = 0.3\nmu_tip = 0.2\n', "target_angle"),
    "missing_outline": ('units = "mm"\ncom = [2,1.5]\nthickness = 1\nmu_table = 0.3\nmu_tip = 0.2\n'
                        'target_angle = 30\n', "outline"),
    "not_toml": ('units = "mm\noutline = [[0,0]', "file"),
}


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_cli_bad_input_exit_2_names_field(tmp_path, cli, name):
    text, field = BAD_FILES[name]
    f = tmp_path / f"{name}.toml"
    f.write_text(text)
    for cmd in (["analyze", f], ["design", f, "-o", tmp_path / "o", "--no-report"]):
        r = cli(*cmd)
        assert r.returncode == 2, (r.stdout, r.stderr)
        assert field in r.stderr and "Traceback" not in r.stderr
        assert r.stderr.strip().count("\n") == 0          # one clear message
    assert not (tmp_path / "o").exists()


def test_cli_missing_file(cli, tmp_path):
    r = cli("analyze", tmp_path / "nope.toml")
    assert r.returncode == 2 and "no part file" in r.stderr


# ------------------------------------------------------------------------------- [gripper] material (issue
# 15)
def test_gripper_material_names_and_custom_values():
    from jawgen.part import Gripper

    assert Gripper().elastic == (210e3, 355.0)                              # steel, MPa
    assert Gripper.from_dict({"material": "Aluminum-6061-T6"}, 1.0).elastic == (69e3, 276.0)
    own = Gripper.from_dict({"material": "custom", "youngs_modulus": 110, "yield_strength": 800}, 1.0)
    assert own.elastic == (110e3, 800.0)
    # overrides steel's yield
    assert Gripper.from_dict({"yield_strength": 500}, 1.0).elastic == (210e3, 500.0)


@pytest.mark.parametrize(
    "table, field",
    [
        ({"material": "wood"}, "gripper.material"),
        ({"material": 3}, "gripper.material"),
        ({"material": "custom", "youngs_modulus": 100}, "gripper.yield_strength"),
        ({"youngs_modulus": -1}, "gripper.youngs_modulus"),
        ({"yield_strength": "hard"}, "gripper.yield_strength"),
    ],
)
def test_gripper_material_errors_name_the_field(table, field):
    from jawgen.part import Gripper

    with pytest.raises(PartError) as err:
        Gripper.from_dict(table, 1.0)
    assert err.value.field == field
