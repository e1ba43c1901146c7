"""jawgen.errors: one hierarchy, old `except` sites still catch, a missing extra names its install command, a
mesh error carries its field into the part file's PartError.  jawgen.constants: one frozen home of the
tolerances."""
import dataclasses
import importlib.util
import inspect

import pytest
from conftest import ROOT

import jawgen
from jawgen import errors, part
from jawgen.constants import Tolerances, just_before, tol
from jawgen.errors import InfeasibleGeometry, JawgenError, MeshError, MissingExtra, PartError


def test_part_error_is_the_same_class_everywhere_and_still_a_value_error():
    assert part.PartError is PartError is jawgen.PartError
    assert part.UNITS_MM is errors.UNITS_MM
    exc = PartError("units", "unknown unit 'ft'")
    assert isinstance(exc, ValueError) and isinstance(exc, JawgenError)
    assert (exc.field, exc.message, str(exc)) == ("units", "unknown unit 'ft'", "units: unknown unit 'ft'")


def test_infeasible_geometry_and_mesh_error_are_jawgen_errors_and_value_errors():
    for cls in (InfeasibleGeometry, MeshError):
        assert issubclass(cls, JawgenError) and issubclass(cls, ValueError)
    assert not issubclass(InfeasibleGeometry, PartError)   # "cannot be built" is not bad input


def test_missing_extra_names_the_feature_the_library_and_the_install_command():
    exc = MissingExtra("`jawgen serve`", "web", "starlette")
    assert isinstance(exc, ModuleNotFoundError) and isinstance(exc, JawgenError)
    assert "`jawgen serve` needs starlette (the optional extra jawgen[web])" in str(exc)
    assert "pip install -e '.[web]'" in str(exc)                 # this checkout is a source tree
    assert exc.name == "starlette" and exc.extra == "web"


def test_a_mesh_error_names_its_field_in_the_part_files_error(tmp_path):
    (tmp_path / "cube.stl").write_text("solid nothing\nendsolid nothing\n")  # no triangles
    data = {"mesh": "cube.stl", "units": "mm", "density": 1.0, "mu_table": 0.3, "mu_tip": 0.3,
            "target_pose": 1}
    with pytest.raises(PartError) as info:
        part.part_from_dict(data, base=tmp_path)
    assert info.value.field == "mesh" and "cube.stl" in info.value.message
    with pytest.raises(MeshError) as raw:                        # the mesh module's own error, same field
        jawgen.mesh.load_mesh(tmp_path / "cube.stl")
    assert raw.value.field == "mesh" and str(raw.value) == f"mesh: {info.value.message}"


def test_tolerances_are_frozen_and_the_modules_take_theirs_from_them():
    from jawgen.cad import profiles, solids, sweep3d

    with pytest.raises(dataclasses.FrozenInstanceError):
        tol.solid_simplify = 1.0
    assert solids.SIMPLIFY_TOL == tol.solid_simplify and profiles.SWEEP_SIMPLIFY == tol.profile_sweep_simplify
    assert solids.MERGE_TOL == tol.profile_vertex_merge and sweep3d.SECTION_MERGE == tol.slab_section_merge
    assert tol.slab_section_merge != tol.profile_vertex_merge    # two meanings, two names
    assert 0 < just_before(1.0) < 1.0 and just_before(2.0) == 2.0 * (1 - Tolerances().before_target_rel)


def _count_tolerances():
    spec = importlib.util.spec_from_file_location("count_tolerances", ROOT / "ci" / "count_tolerances.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module, ROOT


def test_no_inline_tolerance_is_left(tmp_path):
    """ci/count_tolerances.py over the repository: no inline tolerance-like literal is left (every one is a
    documented `constants.tol` field); and the counter finds the ones written into a module, so it can
    fail."""
    counter, root = _count_tolerances()
    counted, _ = counter.count(root)
    assert not counted, counted
    (tmp_path / "jawgen").mkdir()
    (tmp_path / "jawgen" / "m.py").write_text("def f(x):\n    return x < 1e-9 or x * 1e-3 > 2.0\n")
    found, _ = counter.count(tmp_path)
    assert [(line, value) for line, value, _ in found["jawgen/m.py"]] == [(2, 1e-9), (2, 1e-3)]


def test_every_tolerance_field_says_what_it_bounds():
    """Each field of constants.Tolerances has a `#:` comment line above it (what it bounds, its unit)."""
    lines = inspect.getsource(Tolerances).splitlines()
    for field in dataclasses.fields(Tolerances):
        at = next(i for i, line in enumerate(lines) if line.strip().startswith(f"{field.name}:"))
        assert lines[at - 1].strip().startswith("#:"), field.name
