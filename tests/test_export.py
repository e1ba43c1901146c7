"""Tests for jawgen.cad.export: STL, 3MF, DXF and the assembly; determinism and exact paths."""

import io
import math
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import ezdxf
import numpy as np
import pytest
import trimesh
from ezdxf.tools.juliandate import juliandate
from shapely.geometry.polygon import orient

from jawgen.cad import export
from jawgen.cad.profiles import (
    grasp_pose,
    segment_bulges,
    swept_profile,
    synthetic_inputs,
    tip_distances,
    tips_profile,
)
from jawgen.cad.solids import jaw_solid, to_trimesh
from jawgen.part import PartError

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


# ------------------------------------------------------------------------------------------------ DXF
def _header(data: bytes) -> dict:
    """{name: [value texts]} of the HEADER section's variables as the file holds them (ezdxf resets $TDCREATE
    and the GUIDs when it reads a file, so they are checked in the text)."""
    lines = data.decode("utf-8").split("\n")
    out, name = {}, None
    for code, value in zip(lines[0::2], lines[1::2], strict=False):
        if (code.strip(), value) == ("0", "ENDSEC"):
            break
        if code.strip() == "9":
            name = value
            out[name] = []
        elif name is not None:
            out[name].append(value)
    return out


DATES = ("$TDCREATE", "$TDUCREATE", "$TDUPDATE", "$TDUUPDATE")


def test_dxf_reads_back_audits_clean_and_has_exact_tip_arcs(jaws, tmp_path):
    for (side, style), (prof, _, _) in jaws.items():
        path = tmp_path / f"jaw_{side}_{style}.dxf"
        export.write_dxf(path, prof)
        assert path.read_bytes() == export.dxf_bytes(prof)
        doc = ezdxf.readfile(path)
        auditor = doc.audit()
        assert len(auditor.errors) == 0 and len(auditor.fixes) == 0
        assert doc.units == ezdxf.units.MM and doc.dxfversion == "AC1024"  # R2010
        assert doc.header["$INSUNITS"] == 4 and doc.header["$MEASUREMENT"] == 1
        layers = {layer.dxf.name: (layer.dxf.color, layer.description) for layer in doc.layers}
        assert layers["PROFILE"][0] == 7 and layers["HOLES"][0] == 1 and layers["CBORE"][0] == 3
        assert all(layers[name][1] for name in ("PROFILE", "HOLES", "CBORE"))
        msp = doc.modelspace()
        # entities in layer order: the outline and interiors, the holes, the counterbores
        assert [e.dxf.layer for e in msp] == (["PROFILE"] * (1 + len(prof.polygon.interiors))
                                              + ["HOLES"] * len(prof.holes) + ["CBORE"] * len(prof.holes))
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
        for circle, hole in zip(holes, prof.holes, strict=True):
            assert tuple(circle.dxf.center)[:2] == pytest.approx(tuple(hole.centre))


def test_dxf_bytes_do_not_depend_on_the_clock(jaws, monkeypatch):
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    prof = jaws[("right", "tips")][0]
    first = export.dxf_bytes(prof)
    assert export.dxf_bytes(prof) == first
    import datetime as dt

    import ezdxf.document

    class Later(dt.datetime):
        @classmethod
        def now(cls, tz=None):
            return dt.datetime(2031, 5, 6, 7, 8, 9, tzinfo=tz)

    monkeypatch.setattr(ezdxf.document, "datetime", Later)
    assert export.dxf_bytes(prof) == first
    # the mocked clock's date, as ezdxf would write it (b"2031" alone also matches coordinates such as
    # 11.2031...)
    assert b"2031-05" not in first and export.dxf_bytes(prof).count(b"2031-05") == 0
    assert ezdxf.options.write_fixed_meta_data_for_testing is False  # the global option is restored
    header = _header(first)
    fixed = repr(juliandate(dt.datetime(2000, 1, 1)))  # reproducible.FIXED_EPOCH
    assert {name: header[name] for name in DATES} == {name: [fixed] for name in DATES}
    assert header["$FINGERPRINTGUID"] == header["$VERSIONGUID"] == ["{00000000-0000-0000-0000-000000000000}"]


def test_dxf_dates_follow_source_date_epoch(jaws, monkeypatch):
    import datetime as dt

    prof = jaws[("left", "swept")][0]
    doc_bytes = export.dxf_document_bytes(export.dxf_document(prof), {"SOURCE_DATE_EPOCH": "1700000000"})
    when = dt.datetime(2023, 11, 14, 22, 13, 20)  # 1700000000 s after 1970-01-01 UTC
    stamp = repr(juliandate(when))
    header = _header(doc_bytes)
    assert {name: header[name] for name in DATES} == {name: [stamp] for name in DATES}
    assert ezdxf.read(io.StringIO(doc_bytes.decode())).header["$TDUUPDATE"] == pytest.approx(float(stamp))
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    assert export.dxf_bytes(prof) == doc_bytes                        # read from the environment by default
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "")                       # empty: as if unset
    assert export.dxf_bytes(prof) != doc_bytes
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "17.5")
    with pytest.raises(PartError, match="SOURCE_DATE_EPOCH"):
        export.dxf_bytes(prof)


def test_dxf_same_bytes_in_processes_with_other_hash_seeds(tmp_path):
    """ezdxf orders its CLASSES section by a set: written sorted, two processes give the same file."""
    code = (
        "import sys\n"
        "from jawgen.cad import export\n"
        "from jawgen.cad.profiles import synthetic_inputs, tips_profile\n"
        f"inputs = synthetic_inputs({SQUARE!r}, {TD!r}, [('A', 18.0, 1.0, 0.0), ('B', 14.0, 1.0, {TD!r})],"
        " side='right', n_poses=61)\n"
        "export.write_dxf(sys.argv[1], tips_profile(inputs))\n"
    )
    for seed in ("0", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        env.pop("SOURCE_DATE_EPOCH", None)
        subprocess.run([sys.executable, "-c", code, str(tmp_path / f"{seed}.dxf")], env=env, check=True,
                       cwd=ROOT)
    assert (tmp_path / "0.dxf").read_bytes() == (tmp_path / "12345.dxf").read_bytes()


PARTS = ("videotape-lever", "triangle", "hexagon")


@pytest.fixture(scope="module")
def real_profiles():
    """{label: JawProfile} of real parts: both styles and sides, and each mirrored (as a mirrored part's
    files)."""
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
        polygon = polygon.difference(
            Point(x0 + (x1 - x0) * (i + 1) / (n + 1), (z0 + z1) / 2 - 2.0).buffer(0.4)
        )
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


def test_dxf_file_reads_back_exactly_the_profile(jaws, real_profiles, tmp_path):
    """Every vertex, bulge, centre and radius reads back as the same float64 (ezdxf writes shortest reprs)."""
    cases = {**real_profiles, **_edge_profiles(jaws)}
    assert sum(len(p.polygon.interiors) for p in cases.values()) >= 4
    for label, prof in cases.items():
        doc = ezdxf.readfile(export.write_dxf(tmp_path / f"{label}.dxf", prof))
        assert not doc.audit().has_errors, label
        polygon = orient(prof.polygon, 1.0)
        got = list(doc.modelspace())
        assert len(got) == 1 + len(polygon.interiors) + 2 * len(prof.holes), label
        rings = [polygon.exterior, *polygon.interiors]
        bulges = ([segment_bulges(polygon, prof.arcs)]
                  + [np.zeros(len(ring.coords) - 1) for ring in polygon.interiors])
        for entity, ring, bulge in zip(got, rings, bulges, strict=False):
            assert (entity.dxftype(), entity.dxf.layer) == ("LWPOLYLINE", "PROFILE") and entity.closed, label
            points = np.array(entity.get_points("xyseb"))
            np.testing.assert_array_equal(points[:, :2], np.asarray(ring.coords)[:-1], err_msg=label)
            np.testing.assert_array_equal(points[:, 2:4], 0.0, err_msg=label)
            np.testing.assert_array_equal(points[:, 4], bulge, err_msg=label)
        circles = got[len(rings):]
        want = ([("HOLES", hole.centre, hole.diameter / 2) for hole in prof.holes]
                + [("CBORE", hole.centre, hole.cbore_diameter / 2) for hole in prof.holes])
        for circle, (layer, centre, radius) in zip(circles, want, strict=True):
            assert (circle.dxftype(), circle.dxf.layer) == ("CIRCLE", layer), label
            assert tuple(circle.dxf.center) == (float(centre[0]), float(centre[1]), 0.0), label
            assert circle.dxf.radius == float(radius), label


def test_dxf_layers_extend_with_a_dxf_layer(jaws, tmp_path):
    """A new layer is a DxfLayer: its table entry, its entities after the jaw's, and the setup it needs."""
    prof = jaws[("right", "tips")][0]
    x0, z0, x1, z1 = prof.bbox

    def draw_width(msp, profile, layer):
        msp.add_linear_dim(base=(x0, z1 + 5.0), p1=(x0, z1), p2=(x1, z1), dimstyle="EZDXF",
                           dxfattribs={"layer": layer}).render()

    dims = export.DxfLayer("DIMENSIONS", 5, "overall width", draw_width, needs=("styles", "dimstyles"))
    path = export.write_dxf(tmp_path / "dims.dxf", prof, layers=export.JAW_LAYERS + (dims,))
    doc = ezdxf.readfile(path)
    auditor = doc.audit()
    assert not auditor.has_errors and len(auditor.fixes) == 0
    assert [layer.name for layer in export.JAW_LAYERS] == ["PROFILE", "HOLES", "CBORE"]
    layer = doc.layers.get("DIMENSIONS")
    assert (layer.dxf.color, layer.description) == (5, "overall width")
    entities = list(doc.modelspace())
    assert [e.dxf.layer for e in entities][-1] == "DIMENSIONS" and entities[-1].dxftype() == "DIMENSION"
    assert entities[-1].get_measurement() == pytest.approx(x1 - x0)
    plain = ezdxf.readfile(export.write_dxf(tmp_path / "plain.dxf", prof))
    assert [e.dxf.layer for e in entities[:-1]] == [e.dxf.layer for e in plain.modelspace()]
    assert "EZDXF" in doc.dimstyles and "EZDXF" not in plain.dimstyles  # set up only where a layer needs it
    assert path.read_bytes() == export.dxf_bytes(prof, export.JAW_LAYERS + (dims,))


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
