"""Tests for jawgen.cad.export: STL, 3MF, DXF and the assembly; determinism and exact paths."""

import io
import math
import zipfile

import ezdxf
import numpy as np
import pytest
import trimesh

from jawgen.cad import export
from jawgen.cad.profiles import grasp_pose, swept_profile, synthetic_inputs, tip_distances, tips_profile
from jawgen.cad.solids import jaw_solid, to_trimesh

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
    first = export.dxf_bytes(prof)
    import datetime as dt

    import ezdxf.document

    class Later(dt.datetime):
        @classmethod
        def now(cls, tz=None):
            return dt.datetime(2031, 5, 6, 7, 8, 9)

    monkeypatch.setattr(ezdxf.document, "datetime", Later)
    assert export.dxf_bytes(prof) == first
    assert ezdxf.options.write_fixed_meta_data_for_testing is False  # the global option is restored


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
