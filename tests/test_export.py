"""Tests for jawgen.cad.export: STL, 3MF, DXF and the assembly; determinism and exact paths."""

import io
import math
import subprocess
import sys
import zipfile
from pathlib import Path

import ezdxf
import numpy as np
import pytest
import trimesh

from jawgen.cad import export
from jawgen.cad.profiles import grasp_pose, swept_profile, synthetic_inputs, tip_distances, tips_profile
from jawgen.cad.solids import jaw_solid, to_trimesh

ROOT = Path(__file__).resolve().parent.parent
SQUARE = [[0, 0], [20, 0], [20, 20], [0, 20]]
TD = math.radians(30)


@pytest.fixture(scope="module")
def jaws():
    out = {}
    for side in ("right", "left"):
        tips = ([("A", 18.0, 1.0, 0.0), ("B", 14.0, 1.0, TD)] if side == "right"
                else [("A_prime", 3.0, 1.0, 0.0), ("B_prime", 15.0, 1.0, TD)])
        inputs = synthetic_inputs(SQUARE, TD, tips, side=side, n_poses=61)
        for make in (tips_profile, swept_profile):
            prof = make(inputs)
            out[(side, prof.style)] = (prof, inputs, jaw_solid(prof, inputs))
    return out


def test_stl_deterministic_exact_path_and_watertight(jaws, tmp_path):
    prof, inputs, solid = jaws[("right", "swept")]
    path = tmp_path / "jaw_right_swept.bin"  # any name: the writer must not add or change the suffix
    export.write_stl(path, solid)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["jaw_right_swept.bin"]
    data = path.read_bytes()
    assert data == export.stl_bytes(solid) == export.stl_bytes(to_trimesh(solid))
    assert data[:80] == bytes(80)  # no timestamp or name in the header
    assert len(data) == 84 + 50 * solid.num_tri()
    mesh = trimesh.load(io.BytesIO(data), file_type="stl")
    assert mesh.is_watertight and len(mesh.faces) == solid.num_tri()
    assert mesh.volume == pytest.approx(solid.volume(), rel=1e-6)  # float32 coordinates


def test_3mf_deterministic_and_reads_back(jaws, tmp_path):
    _, _, solid = jaws[("left", "tips")]
    path = tmp_path / "jaw.3mf"
    export.write_3mf(path, solid)
    assert path.read_bytes() == export.threemf_bytes(solid)
    with zipfile.ZipFile(path) as archive:
        assert archive.namelist() == ["[Content_Types].xml", "_rels/.rels", "3D/3dmodel.model"]
        assert all(info.date_time == (1980, 1, 1, 0, 0, 0) for info in archive.infolist())
        assert b'unit="millimeter"' in archive.read("3D/3dmodel.model")
    (verts, faces), = export.read_3mf(path).values()
    mesh = to_trimesh(solid)
    np.testing.assert_array_equal(verts, mesh.vertices)  # repr floats: exact
    np.testing.assert_array_equal(faces, mesh.faces)
    assert trimesh.Trimesh(verts, faces).is_watertight
    both = export.threemf_bytes({"a": solid, "b": jaws[("right", "tips")][2]})
    assert list(export.read_3mf(both)) == ["a", "b"]


def test_dxf_reads_back_audits_clean_and_has_exact_tip_arcs(jaws, tmp_path):
    for (side, style), (prof, inputs, _) in jaws.items():
        path = tmp_path / f"jaw_{side}_{style}.dxf"
        export.write_dxf(path, prof)
        assert path.read_bytes() == export.dxf_bytes(prof)
        doc = ezdxf.readfile(path)
        auditor = doc.audit()
        assert len(auditor.errors) == 0
        assert doc.units == ezdxf.units.MM and doc.dxfversion == "AC1024"  # R2010
        msp = doc.modelspace()
        outlines = msp.query('LWPOLYLINE[layer=="PROFILE"]')
        assert len(outlines) == 1 + len(prof.polygon.interiors)
        outline = outlines[0]
        assert outline.closed
        pts = np.array(outline.get_points("xyb"))
        ring = np.asarray(prof.polygon.exterior.coords)[:-1]
        np.testing.assert_allclose(pts[:, :2], ring, atol=1e-12)
        # bulged segments lie on a tooth circle: the arc through them has the tooth radius and centre
        nxt = np.roll(pts[:, :2], -1, axis=0)
        hit = pts[:, 2] != 0
        assert hit.sum() > 20
        chord = nxt[hit] - pts[hit, :2]
        length = np.hypot(*chord.T)
        angle = 4 * np.arctan(pts[hit, 2])
        radius = length / (2 * np.sin(angle / 2))
        mid = (nxt[hit] + pts[hit, :2]) / 2
        # centre sits to the left of a counter-clockwise arc at distance r cos(angle / 2) from the chord
        normal = np.column_stack([-chord[:, 1], chord[:, 0]]) / length[:, None]
        centre = mid + normal * (radius * np.cos(angle / 2))[:, None]
        ok = np.zeros(hit.sum(), bool)
        for tooth in prof.teeth:
            ok |= (np.abs(radius - tooth.radius) < 1e-6) & (np.hypot(*(centre - tooth.centre).T) < 1e-6)
        assert ok.all()
        holes = msp.query('CIRCLE[layer=="HOLES"]')
        cbores = msp.query('CIRCLE[layer=="CBORE"]')
        assert len(holes) == len(cbores) == len(prof.holes)
        assert {round(c.dxf.radius, 9) for c in holes} == {round(prof.holes[0].diameter / 2, 9)}
        for circle, hole in zip(holes, prof.holes):
            assert tuple(circle.dxf.center)[:2] == pytest.approx(tuple(hole.centre))


def test_dxf_bytes_do_not_depend_on_time(jaws, monkeypatch):
    prof = jaws[("right", "tips")][0]
    first = export.dxf_bytes_ezdxf(prof)
    assert export.dxf_bytes(prof) == first
    import datetime as dt

    import ezdxf.document

    class Later(dt.datetime):
        @classmethod
        def now(cls, tz=None):
            return dt.datetime(2031, 5, 6, 7, 8, 9)

    monkeypatch.setattr(ezdxf.document, "datetime", Later)
    assert export.dxf_bytes_ezdxf(prof) == first
    assert ezdxf.options.write_fixed_meta_data_for_testing is False  # the global option is restored


# ------------------------------------------------------------------- fast DXF writer against the ezdxf reference
PARTS = ("videotape-lever", "triangle", "hexagon")


@pytest.fixture(scope="module")
def real_profiles():
    """{label: JawProfile} of real parts: both styles and sides, and each mirrored (as a mirrored part's files)."""
    import jawgen
    from jawgen.cad import profiles
    from jawgen.cad.build import jaw_inputs
    from jawgen.grasp.search import design

    out = {}
    for name in PARTS:
        inputs = jaw_inputs(design(jawgen.load_part(ROOT / "parts" / f"{name}.toml")))
        for make in (profiles.tips_profile, profiles.swept_profile):
            for side in ("right", "left"):
                prof = make(inputs[side])
                out[f"{name}-{side}-{prof.style}"] = prof
                out[f"{name}-{side}-{prof.style}-mirrored"] = profiles.mirror_profile(prof)
    return out


def _with_interiors(prof, n):
    """prof with n small discs cut out of its block (interior rings), the rest unchanged."""
    from dataclasses import replace

    from shapely.geometry import Point

    x0, z0, x1, z1 = prof.mount
    polygon = prof.polygon
    for i in range(n):
        polygon = polygon.difference(Point(x0 + (x1 - x0) * (i + 1) / (n + 1), (z0 + z1) / 2 - 2.0).buffer(0.4))
    assert len(polygon.interiors) == n
    return replace(prof, polygon=polygon)


def _odd_numbers(prof):
    """prof with coordinates and radii whose str() needs an exponent, a sign or numpy scalars, and no arcs."""
    from dataclasses import replace

    from shapely.geometry import Polygon

    from jawgen.cad.profiles import MountHole

    polygon = Polygon([(0.0, 0.0), (1e-07, -0.0), (123456789.125, 1e16), (-2.5e-05, 3.0)])
    holes = (MountHole(np.array([-0.0, 1e-05]), np.float64(3.4), 1e-05, 1.0),
             MountHole(np.array([1e20, -7.0]), 3, 6.5, 1.0))
    return replace(prof, polygon=polygon, arcs=(), holes=holes)


def _edge_profiles(jaws):
    prof = jaws[("right", "swept")][0]
    from dataclasses import replace

    return {"one-interior": _with_interiors(prof, 1), "three-interiors": _with_interiors(prof, 3),
            "no-holes": replace(prof, holes=()), "odd-numbers": _odd_numbers(prof),
            **{f"synthetic-{side}-{style}": p for (side, style), (p, _, _) in jaws.items()}}


def _same_ezdxf() -> bool:
    """The installed ezdxf is the one the fast writer's template was made with (byte identity is only promised
    then; after an upgrade the read-back test still checks the content, and the template wants regenerating)."""
    from jawgen.cad import dxf_template

    return dxf_template.EZDXF_VERSION == ezdxf.__version__


@pytest.mark.slow
def test_fast_dxf_writer_matches_the_ezdxf_reference_byte_for_byte(jaws, real_profiles):
    if not _same_ezdxf():
        pytest.skip(f"template from another ezdxf than {ezdxf.__version__}: regenerate (export.dxf_template_source)")
    cases = {**real_profiles, **_edge_profiles(jaws)}
    assert sum(len(p.polygon.interiors) for p in cases.values()) >= 4
    for label, prof in cases.items():
        fast, reference = export.dxf_bytes(prof), export.dxf_bytes_ezdxf(prof)
        if fast != reference:  # show the first differing line, not two 200 kB blobs
            a, b = fast.decode().split("\n"), reference.decode().split("\n")
            i = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
            pytest.fail(f"{label}: line {i + 1}: fast {a[i:i + 3]!r} != ezdxf {b[i:i + 3]!r}")


def test_fast_dxf_file_reads_back_audits_clean_with_the_same_entities(jaws, real_profiles, tmp_path):
    cases = {"lever": real_profiles["videotape-lever-right-swept"], **_edge_profiles(jaws)}
    for label, prof in cases.items():
        path = export.write_dxf(tmp_path / f"{label}.dxf", prof)
        doc = ezdxf.readfile(path)
        assert not doc.audit().has_errors, label
        reference = ezdxf.read(io.StringIO(export.dxf_bytes_ezdxf(prof).decode()))
        got, want = list(doc.modelspace()), list(reference.modelspace())
        assert len(got) == len(want) == 1 + len(prof.polygon.interiors) + 2 * len(prof.holes)
        for a, b in zip(got, want):
            assert (a.dxftype(), a.dxf.layer) == (b.dxftype(), b.dxf.layer), label
            if _same_ezdxf():
                assert (a.dxf.handle, a.dxf.owner) == (b.dxf.handle, b.dxf.owner), label
            if a.dxftype() == "LWPOLYLINE":
                assert a.closed and list(a.get_points("xyseb")) == list(b.get_points("xyseb"))
            else:
                assert (a.dxf.center, a.dxf.radius) == (b.dxf.center, b.dxf.radius)
        if _same_ezdxf():
            assert doc.header["$HANDSEED"] == reference.header["$HANDSEED"]


def test_fast_dxf_writer_does_not_import_ezdxf(tmp_path):
    code = (
        "import math, sys\n"
        "from jawgen.cad import export\n"
        "from jawgen.cad.profiles import synthetic_inputs, tips_profile\n"
        f"inputs = synthetic_inputs({SQUARE!r}, {TD!r}, [('A', 18.0, 1.0, 0.0), ('B', 14.0, 1.0, {TD!r})],"
        " side='right', n_poses=61)\n"
        "prof = tips_profile(inputs)\n"
        "before = 'ezdxf' in sys.modules\n"
        "data = export.dxf_bytes(prof)\n"
        f"export.write_dxf({str(tmp_path / 'x.dxf')!r}, prof)\n"
        "print(before, any(m == 'ezdxf' or m.startswith('ezdxf.') for m in sys.modules), len(data) > 0)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert result.stdout.split() == ["False", "False", "True"], result.stderr


def test_dxf_template_is_what_ezdxf_writes_today():
    from jawgen.cad import dxf_template

    if not _same_ezdxf():
        pytest.skip(f"template from ezdxf {dxf_template.EZDXF_VERSION}, installed {ezdxf.__version__}: regenerate it "
                    f"(export.dxf_template_source)")
    assert Path(dxf_template.__file__).read_text(encoding="utf-8") == export.dxf_template_source()


def test_assembly_glb_and_stl(jaws, tmp_path):
    right = (jaws[("right", "swept")][2], jaws[("right", "swept")][1])
    left = (jaws[("left", "swept")][2], jaws[("left", "swept")][1])
    meshes = export.assembly_meshes(right, left)
    assert list(meshes) == ["jaw_right", "jaw_left", "part_theta0", "part_thetad"]
    # the left jaw is placed so that its tips touch the same final part as the right jaw's
    inputs_r, inputs_l = right[1], left[1]
    _, _, final_r = grasp_pose(inputs_r)
    _, _, final_l = grasp_pose(inputs_l)
    dx = final_r.centroid.x - final_l.centroid.x
    for tip in inputs_l.tips:
        assert abs(tip_distances(tip.centre + [dx, 0], tip.radius, [final_r])[0]) < 1e-9
    assert meshes["jaw_left"].bounds[0][0] == pytest.approx(left[0].bounding_box()[0] + dx)
    # the theta = 0 part rests with its pivot where the final part's pivot is
    p0 = meshes["part_theta0"].bounds
    assert p0[0][2] == pytest.approx(0.0, abs=1e-9)
    glb = tmp_path / "assembly.glb"
    export.write_assembly(glb, right, left)
    export.write_assembly(tmp_path / "again.glb", right, left)
    assert glb.read_bytes() == (tmp_path / "again.glb").read_bytes()
    scene = trimesh.load(glb)
    assert len(scene.geometry) == 4
    stl = tmp_path / "assembly.stl"
    export.write_assembly(stl, right, left)
    mesh = trimesh.load(stl)
    assert len(mesh.faces) == sum(len(m.faces) for m in meshes.values())
    assert all(m.is_watertight for m in meshes.values())  # merged, touching solids share vertices
    assert sorted(p.name for p in tmp_path.iterdir()) == ["again.glb", "assembly.glb", "assembly.stl"]


def test_assembly_requires_right_then_left(jaws):
    right = (jaws[("right", "tips")][2], jaws[("right", "tips")][1])
    left = (jaws[("left", "tips")][2], jaws[("left", "tips")][1])
    with pytest.raises(ValueError, match="right jaw first"):
        export.assembly_meshes(left, right)


def test_export_rejects_non_solids(tmp_path):
    with pytest.raises(ValueError, match="solid"):
        export.write_stl(tmp_path / "x.stl", "not a solid")
