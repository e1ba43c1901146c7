"""Tests for STEP out (jawgen.cad.step) and STEP in (jawgen.step_mesh): the lever's four jaws read back as one
valid solid each with the STL's volume and every STL vertex on the exact surface; the pieces of a ring; the
header's time stamp; a STEP part (the boss-lever written with OCP) gives the STL's stable poses; without OCP
the design says once that STEP was skipped."""
from __future__ import annotations

import importlib.util
import math
import os
import sys

import numpy as np
import pytest
import shapely
import trimesh

import jawgen
import jawgen.pipeline
from jawgen import jaws, step_mesh
from jawgen import mesh as meshmod
from jawgen.cad import step
from tests.conftest import PARTS, ROOT

if importlib.util.find_spec("OCP") is None and os.environ.get("CI") == "true":
    pytest.fail("the STEP tests must run in CI: install OCP with pip install -e '.[test,cad]'", pytrace=False)
OCP = pytest.importorskip("OCP", reason="STEP tests need OCP: pip install -e '.[cad]'")

SIDES_STYLES = [(side, style) for style in ("tips", "swept") for side in ("right", "left")]


@pytest.fixture(scope="module")
def lever_jaws(tmp_path_factory, lever):
    """The lever's jaws written by build_and_check: (folder, Built)."""
    folder = tmp_path_factory.mktemp("lever-step")
    built = jaws.build_and_check(jawgen.design(lever), folder)
    assert built.checks.ok, built.failures
    return folder, built


def _gk_volume(shape) -> float:
    """Volume (mm³) by Gauss-Kronrod integration (BRepGProp's default rule is off by 0.1 % on B-spline
    prisms)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.VolumePropertiesGK_s(shape, props, 1e-7)
    return props.Mass()


def _faces(shape):
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    explorer, out = TopExp_Explorer(shape, TopAbs_FACE), []
    while explorer.More():
        out.append(TopoDS.Face(explorer.Current()))
        explorer.Next()
    return out


def _edge_points(face, deflection=1e-6):
    """The points (k, 3) of every edge of a face, each edge sampled within deflection (mm) of itself."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GCPnts import GCPnts_QuasiUniformDeflection
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    explorer, edges = TopExp_Explorer(face, TopAbs_EDGE), []
    while explorer.More():
        curve = BRepAdaptor_Curve(TopoDS.Edge(explorer.Current()))
        sampler = GCPnts_QuasiUniformDeflection(curve, deflection)
        assert sampler.IsDone()
        edges.append(np.array([sampler.Value(i).Coord() for i in range(1, sampler.NbPoints() + 1)]))
        explorer.Next()
    return edges


def surface_distances(shape, points: np.ndarray) -> np.ndarray:
    """Distance (mm) of each point (n, 3) from the surface of a solid whose faces are all either planes normal
    to Y or ruled along Y (a jaw: prisms along Y and bores): a plane face is its region (from its sampled
    edges) at its y, a ruled face its base curve swept over its y range; the curves are sampled within 1e-6
    mm."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_Plane

    best = np.full(len(points), np.inf)
    xz = shapely.points(points[:, [0, 2]])
    for face in _faces(shape):
        edges = _edge_points(face)
        ys = np.concatenate([e[:, 1] for e in edges])
        surface = BRepAdaptor_Surface(face)
        normal = surface.Plane().Axis().Direction() if surface.GetType() == GeomAbs_Plane else None
        if normal is not None and abs(abs(normal.Y()) - 1) < 1e-12:  # a cap: a region at one y
            rings = [shapely.LinearRing(e[:, [0, 2]]) for e in _loops(edges)]
            rings.sort(key=lambda r: -shapely.Polygon(r).area)
            region = shapely.Polygon(rings[0], rings[1:])
            planar = shapely.distance(xz, region)
            best = np.minimum(best, np.hypot(planar, points[:, 1] - ys.mean()))
        else:  # ruled along Y: its curves at constant y are its profile
            assert normal is None or abs(normal.Y()) < 1e-12, "a face neither normal nor parallel to Y"
            y0, y1 = ys.min(), ys.max()
            flat = [e[:, [0, 2]] for e in edges if np.ptp(e[:, 1]) < 1e-9 and len(e) > 1]
            if not flat:
                continue
            curve = shapely.MultiLineString(flat)
            off = np.clip(points[:, 1], y0, y1) - points[:, 1]
            best = np.minimum(best, np.hypot(shapely.distance(xz, curve), off))
    return best


def _loops(edges):
    """Chain a face's sampled edges (each (k, 3)) into closed loops of points."""
    left, loops = [e for e in edges if len(e) > 1], []
    while left:
        loop = [left.pop(0)]
        while np.linalg.norm(loop[-1][-1] - loop[0][0]) > 1e-6:
            end = loop[-1][-1]
            k = min(range(len(left)), key=lambda i: min(np.linalg.norm(left[i][0] - end),
                                                        np.linalg.norm(left[i][-1] - end)))
            e = left.pop(k)
            loop.append(e if np.linalg.norm(e[0] - end) <= np.linalg.norm(e[-1] - end) else e[::-1])
        loops.append(np.vstack(loop))
    return loops


@pytest.mark.slow
@pytest.mark.parametrize("side, style", SIDES_STYLES)
def test_lever_step_reads_back_as_the_stl(lever_jaws, side, style):
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer

    folder, built = lever_jaws
    base = f"jaw_{side}_{style}"
    assert f"{base}.step" in built.files
    shape = step_mesh.read_step_shape(folder / f"{base}.step")
    explorer, solids = TopExp_Explorer(shape, TopAbs_SOLID), 0
    while explorer.More():
        solids += 1
        explorer.Next()
    assert solids == 1
    assert BRepCheck_Analyzer(shape).IsValid()
    stl = trimesh.load(folder / f"{base}.stl")
    # the Done criterion is 0.1 %; measured <= 3e-5 (cylinders against 64-gons, arcs against chords): 1e-4
    # also catches B-splines that bulge between the profile's vertices
    assert abs(_gk_volume(shape) / stl.volume - 1) < 1e-4
    # every STL vertex on the exact surface: within the B-spline fit (the sweep's certified error) and float32
    tol = built.inputs[side].certified_error + 1e-5
    distances = surface_distances(shape, np.asarray(stl.vertices, dtype=np.float64))
    assert distances.max() <= tol, (distances.max(), tol)
    # the exact geometry is there: tooth arcs and bolt holes as circles, sampled runs as B-splines
    text = (folder / f"{base}.step").read_text()
    assert "CIRCLE(" in text and "CYLINDRICAL_SURFACE(" in text and "B_SPLINE_CURVE" in text
    assert "AUTOMOTIVE_DESIGN" in text and "SI_UNIT(.MILLI.,.METRE.)" in text


@pytest.mark.slow
def test_step_of_a_jaw_cut_from_the_3d_sweep(tmp_path):
    # the boss-lever's swept jaws follow its boss (--sweep 3d): a stack of bands along Y, one slab each
    design = jawgen.design(jawgen.load_part(PARTS / "boss-lever.toml"))
    built = jaws.build_and_check(design, tmp_path, styles=("swept",), sweep="3d")
    assert built.checks.ok, built.failures
    assert any(len(bands) > 1 for bands in built.bands.values())
    for side in ("right", "left"):
        base = f"jaw_{side}_swept"
        shape = step_mesh.read_step_shape(tmp_path / f"{base}.step")
        stl = trimesh.load(tmp_path / f"{base}.stl")
        assert abs(_gk_volume(shape) / stl.volume - 1) < 1e-3
        distances = surface_distances(shape, np.asarray(stl.vertices, dtype=np.float64))
        assert distances.max() <= built.inputs[side].certified_error + 1e-5


@pytest.mark.slow   # a STEP build with a web (~4 s of CPU)
def test_step_of_a_jaw_whose_tooth_a_web_carries(tmp_path):
    """A tooth the sweep cuts off (B in a pocket of the sweep): its island and the web beside the slab are
    slabs of the STEP, which reads back as one valid solid with the STL's volume and every STL vertex on its
    surface (the STEP was skipped for such jaws before)."""
    from OCP.BRepCheck import BRepCheck_Analyzer
    from shapely.geometry import Point, box

    from jawgen.cad import export, profiles, solids

    sweep = box(-30, 0, 12, 25).difference(Point(8, 15).buffer(1.0, quad_segs=64))
    tips = (
        profiles.Tip("A", [13, 10], 1.0, [12, 10]),
        profiles.Tip("B", [8, 15], 1.0, [9, 15], touches_from=0.5),
    )
    inputs = profiles.JawInputs("right", tips, sweep, ((0.0, sweep), (0.5, sweep)), 0.5, 6.0, 20.0)
    for inp in (inputs, profiles.mirror_inputs(inputs)):
        prof = profiles.tips_profile(inp)
        assert prof.carried and prof.web is not None
        features = step.jaw_features(prof)
        y0, y1 = solids.web_y_range(prof)
        assert any(s.y0 <= y0 + solids.WEB_OVERLAP and s.y1 >= y1 - solids.WEB_OVERLAP and s.y1 - s.y0 <
                   prof.width for s in features.slabs)                         # the web: beside the finger
        base = tmp_path / f"jaw_{prof.side}"
        export.write_stl(base.with_suffix(".stl"), solids.jaw_solid(prof, inp))
        step.write_step(base.with_suffix(".step"), features, fit_tol=1e-3)
        shape = step_mesh.read_step_shape(base.with_suffix(".step"))
        assert BRepCheck_Analyzer(shape).IsValid()
        stl = trimesh.load(base.with_suffix(".stl"))
        # measured 3.4e-5 (64-gon teeth against arcs)
        assert abs(_gk_volume(shape) / stl.volume - 1) < 1e-4
        distances = surface_distances(shape, np.asarray(stl.vertices, dtype=np.float64))
        assert distances.max() <= 1e-3 + 1e-5, distances.max()


def test_a_short_segment_doubling_back_loses_its_tip():
    # the tip of a spike of no area goes: after the short segment (its end), or before it (its start)
    ring = np.asarray([(0, 0), (10, 0), (10, 5.0), (10.000001, 4.99997), (10, 10), (0, 10)], dtype=float)
    kept, bulges = step.without_tiny_edges(ring, np.zeros(len(ring)))
    assert len(kept) == 5 and not np.any(np.all(kept == ring[3], axis=1))
    ring = np.asarray([(0, 0), (10, 0), (10, 5.00003), (10.000001, 5.0), (10, 10), (0, 10)], dtype=float)
    bulges = np.array([0, 0, 0, 0.1, 0, 0])            # segment 3 an arc: vertex 3 (its start) stays
    kept, kb = step.without_tiny_edges(ring, bulges)
    assert len(kept) == 5 and not np.any(np.all(kept == ring[2], axis=1)) and kb[2] == 0.1
    # a short segment that goes on (no turn back) stays: it is geometry
    ring = np.asarray([(0, 0), (10, 0), (10, 5.0), (10, 5.00003), (10, 10), (0, 10)], dtype=float)
    assert len(step.without_tiny_edges(ring, np.zeros(6))[0]) == 6


@pytest.mark.slow
def test_point_tip_jaws_of_rand_008_get_valid_steps(tmp_path):
    """Bench part rand-008 with point tips: a nose vertex projected onto its arc just past its neighbour left
    a 1e-5 mm segment doubling back (a spike of no area); OCCT called the face self-intersecting and three of
    the four jaws got no STEP (a note). Now each reads back with the STL's volume."""
    sys.path.insert(0, str(ROOT / "bench"))
    import bench_jaws

    path = tmp_path / "rand-008.toml"
    path.write_text(bench_jaws.part_toml("rand-008", bench_jaws.candidate_part(8), 0.0), encoding="utf-8")
    res = jawgen.pipeline.run(jawgen.load_part(path), tmp_path / "out", report=False, robust=False)
    assert res.exit_code == 0 and not [n for n in res.notes if "step not written" in n], res.notes
    for stl in sorted((tmp_path / "out").glob("jaw_*.stl")):
        shape = step_mesh.read_step_shape(stl.with_suffix(".step"))
        assert abs(_gk_volume(shape) / trimesh.load(stl).volume - 1) < 1e-4, stl.name


def test_step_header_time_comes_from_source_date_epoch(lever_jaws, monkeypatch):
    folder, built = lever_jaws
    text = (folder / "jaw_right_tips.step").read_text()
    assert "FILE_NAME('jaw_right_tips','2000-01-01T00:00:00'" in text  # reproducible.FIXED_EPOCH
    profile = built.profiles[("right", "tips")]
    shape = step.step_shape(step.jaw_features(profile))
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1766361600")
    assert b"FILE_NAME('x','2025-12-22T00:00:00'" in step.step_bytes(shape, "x")
    assert step.step_bytes(shape, "x") == step.step_bytes(shape, "x")


def test_ring_pieces_arcs_lines_and_splines():
    # a square with one corner rounded by a quarter circle (4 bulged segments) and a sampled sine edge
    arc = [(10 + 2 * math.cos(a), 8 + 2 * math.sin(a)) for a in np.linspace(0, np.pi / 2, 5)]
    wave = [(x, -0.05 * math.sin(x)) for x in np.linspace(0.0, 12.0, 61)][::-1]
    ring = np.array([(0.0, 0.0)] + wave[::-1][1:-1] + [(12.0, 0.0), (12.0, 8.0)] + arc[1:] + [(0.0, 10.0)])
    bulges = np.zeros(len(ring))
    first_arc = len(wave) - 1 + 1
    bulges[first_arc:first_arc + 4] = math.tan(np.pi / 8 / 4)
    kinds = [p[0] for p in step.ring_pieces(ring, bulges)]
    assert kinds.count("arc") == 1 and kinds.count("spline") == 1
    arc_piece = next(p for p in step.ring_pieces(ring, bulges) if p[0] == "arc")
    assert np.allclose(arc_piece[3], (10, 8)) and math.isclose(arc_piece[4], 2.0)


@pytest.mark.slow   # a whole design through the CLI or the server (~3 s of CPU): quick selection stays quick
def test_design_without_ocp_says_once_that_step_was_skipped(tmp_path, monkeypatch, capsys):
    from jawgen import cli

    monkeypatch.setattr(step, "available", lambda: False)
    code = cli.main(
        [
            "design",
            str(PARTS / "videotape-lever.toml"),
            "-o",
            str(tmp_path / "out"),
            "--jaws",
            "tips",
            "--no-report",
            "--no-robustness",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert out.count("STEP files skipped") == 1 and "pip install -e '.[cad]'" in out
    assert not list((tmp_path / "out").glob("*.step")) and list((tmp_path / "out").glob("*.dxf"))


def _boss_lever_step(path):
    """The boss-lever of parts/make_mesh_parts.py (plate 0 <= y <= 6, boss to y = 12, a bore through both) as
    an exact OCP solid: the plate a prism, the boss and the bore true cylinders; written to path as STEP."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    spec = importlib.util.spec_from_file_location("make_mesh_parts", PARTS / "make_mesh_parts.py")
    parts = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(parts)
    plate = step._slab_solid(
        step.Slab(shapely.Polygon(parts.LEVER_OUTLINE), (), 0.0, parts.LEVER_PLATE), None
    )
    boss = parts.LEVER_BOSS
    (cx, cz), r, rb = boss["centre_xz"], boss["radius"], boss["bore_radius"]
    top = parts.LEVER_PLATE + boss["height"]
    cylinder = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(cx, 0.0, cz), gp_Dir(0, 1, 0)), r, top).Shape()
    bore = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(cx, -1.0, cz), gp_Dir(0, 1, 0)), rb, top + 2).Shape()
    solid = BRepAlgoAPI_Cut(BRepAlgoAPI_Fuse(plate, cylinder).Shape(), bore).Shape()
    path.write_bytes(step.step_bytes(solid, path.stem))


def _stable(mesh):
    poses = meshmod.stable_poses(mesh, meshmod.mass_properties(mesh, density=2.7).com)
    return sorted((p for p in poses if p.stable), key=lambda p: -p.probability)


@pytest.mark.slow   # a whole design (or pose table) through the CLI: quick selection stays quick
def test_step_part_gives_the_stls_stable_poses(tmp_path):
    _boss_lever_step(tmp_path / "boss-lever.step")
    stl = meshmod.load_mesh(PARTS / "meshes" / "boss-lever.stl")
    cad = meshmod.load_mesh(tmp_path / "boss-lever.step")
    assert np.allclose(stl.bounds, cad.bounds, atol=1e-3)
    assert abs(cad.volume / stl.volume - 1) < 2e-3  # the STL's 64-gons against the exact cylinders
    poses_stl, poses_cad = _stable(stl), _stable(cad)
    assert len(poses_stl) == len(poses_cad)
    for a, b in zip(poses_stl, poses_cad, strict=True):
        assert np.degrees(np.arccos(np.clip(np.dot(a.normal, b.normal), -1, 1))) < 0.5
        assert abs(a.probability - b.probability) < 0.005 and abs(a.height - b.height) < 0.05
    # the part file takes the mesh path with the STEP file: the same planar problem as the STL part
    text = (PARTS / "boss-lever.toml").read_text().replace('"meshes/boss-lever.stl"', '"boss-lever.step"')
    (tmp_path / "boss-lever.toml").write_text(text)
    part_cad, part_stl = (
        jawgen.load_part(tmp_path / "boss-lever.toml"),
        jawgen.load_part(PARTS / "boss-lever.toml"),
    )
    assert np.allclose(part_cad.geometry.vertices, part_stl.geometry.vertices, atol=0.05)
    assert abs(part_cad.geometry.thickness - part_stl.geometry.thickness) < 0.05
    # and on the command line: `jawgen poses` lists the STEP part's poses
    from jawgen import cli

    assert cli.main(["poses", str(tmp_path / "boss-lever.toml"), "--json"]) == 0


def test_step_part_without_ocp_names_the_extra(tmp_path, monkeypatch):
    (tmp_path / "part.step").write_text("ISO-10303-21;\n")
    monkeypatch.setitem(__import__("sys").modules, "OCP.Message", None)  # as if OCP were not installed
    with pytest.raises(ValueError, match=r"pip install -e '\.\[cad\]'"):
        meshmod.load_mesh(tmp_path / "part.step")
