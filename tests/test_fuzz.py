"""Hostile input (jawgen issue 8, item 3): fuzzed part files through the loader and the CLI, the bugs the
fuzzing found (one regression test each), and numerical edge cases of the mechanics.

The contract checked on every fuzz case (tests/fuzz_cases.py, `check_case`):
  * `jawgen.load_part` lets only `jawgen.PartError` escape, and its message starts with a part-file field name
    ("outline[3]: ...", "gripper.tip_radius: ..."); when the case broke one field, the message names that
    field;
  * `jawgen analyze FILE --json` and `jawgen design FILE -o DIR --no-report --jaws none` (in-process through
    `jawgen.cli.main`) never raise and never return 3 (internal error); bad input gives exit 2 and exactly one
    stderr line, the loader's message, and writes nothing; a valid part gives 0 or 1 (or 2 with one line
    naming a field, e.g. a target beyond θn) and strict JSON (no NaN) whose `feasible` agrees with the exit
    code;
  * a change that keeps the geometry (duplicate points, 5,000 interior points, extra fields) keeps the
    analysis.

Run the big one with `pytest -m slow tests/test_fuzz.py` (10,000 cases, a few minutes); `--hypothesis-seed=N`
reproduces a run.
"""
from __future__ import annotations

import json
import math
import shutil
import tempfile
import warnings
import zlib
from pathlib import Path

import numpy as np
import pytest
import tomllib
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import jawgen
from jawgen import Part, PartError

try:  # tests/ may or may not be a package
    from . import fuzz_cases as F
except ImportError:  # pragma: no cover - depends on pytest's import mode
    import fuzz_cases as F

FUZZ = dict(deadline=None, suppress_health_check=list(HealthCheck), print_blob=True)


def known_bug(bug_id: str):
    """A regression test for a bug in fuzz_cases.OPEN_BUGS: a strict xfail while the bug is open."""
    return pytest.mark.xfail(bug_id in F.OPEN_BUGS, reason=f"open bug {bug_id} (docs/errors.md)", strict=True)


def _run_case(case, design_one_in: int = 1):
    """check_case in a fresh folder; `jawgen design` runs on one case in `design_one_in`, chosen by a hash of
    the part file (a hypothesis-drawn integer would be 0 far more often than 1 in N)."""
    folder = Path(tempfile.mkdtemp(prefix="jawgen-fuzz-"))
    sample = zlib.crc32(case.files["part.toml"]) % design_one_in == 0
    try:
        return F.check_case(case, folder, design_sample=sample)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


# ------------------------------------------------------------------------------------------------------------
# the helpers themselves

@settings(max_examples=200, **FUZZ)
@given(st.dictionaries(F.keys, F.garbage, max_size=6))
def test_toml_writer_round_trips(data):
    """The fuzz writes what it means to write: tomllib reads back the same table (NaN, -0.0, nesting and
    all)."""
    text = F.toml_document(data)
    back = tomllib.loads(text)
    assert F.same_value(back, data), text


@pytest.mark.parametrize("name", sorted(F.bases()))
def test_base_parts_are_valid(name, tmp_path):
    base = F.bases()[name]
    path = F.write_case(F.Case({**dict(base.files), "part.toml": F._doc(base.data)}), tmp_path)
    part = jawgen.load_part(path)
    rc, out, err, _ = F.run_cli(["analyze", path, "--json"])
    assert rc in (0, 1), err
    assert json.loads(out)["part"] == part.name


def test_checker_catches_a_wrong_field(tmp_path):
    """check_case is not vacuous: a case that claims the wrong field fails it."""
    base = F.bases()["box"]
    data = dict(base.data, thickness=float("nan"))
    case = F.Case({"part.toml": F._doc(data)}, "invalid", "mu_tip", "deliberately wrong expectation")
    with pytest.raises(AssertionError, match="names 'thickness'"):
        F.check_case(case, tmp_path, design=False)
    case = F.Case({"part.toml": F._doc(base.data)}, "invalid", "units", "a valid part claimed invalid")
    with pytest.raises(AssertionError, match="accepted"):
        F.check_case(case, tmp_path / "b", design=False)


# ------------------------------------------------------------------------------------------------------------
# hand-picked hostile files: every kind the issue lists, always run

def _mut(base_name, note, expect="any", field=None, same=False, files=None, **changes):
    base = F.bases()[base_name]
    data = {k: v for k, v in base.data.items() if changes.get(k, 0) is not None}
    data.update({k: v for k, v in changes.items() if v is not None})
    fl = dict(base.files) if files is None else files
    fl["part.toml"] = F._doc(data)
    return F.Case(fl, expect, field, f"{base_name}: {note}", base_name if same else None)


def _rng_points(n, seed=1):
    rng = np.random.default_rng(seed)
    return np.vstack(
        [[[0, 0], [40, 0], [40, 20], [0, 20]], rng.uniform([0, 0], [40, 20], size=(n, 2))]
    ).tolist()


HAND_PICKED = [
    _mut("box", "NaN thickness", "invalid", "thickness", thickness=math.nan),
    _mut("box", "inf target", "invalid", "target_angle", target_angle=math.inf),
    _mut("box", "-inf epsilon", "invalid", "epsilon", epsilon=-math.inf),
    _mut("box", "NaN in the COM", "invalid", "com", com=[math.nan, 10]),
    _mut(
        "box", "inf in the outline", "invalid", "outline", outline=[[0, 0], [40, 0], [40, math.inf], [0, 20]]
    ),
    _mut("box", "huge thickness", "valid", thickness=1e308),
    _mut("box", "tiny thickness", "valid", thickness=1e-300),
    _mut("box", "huge epsilon", epsilon=1e308),
    _mut("box", "subnormal epsilon", "valid", epsilon=5e-324),
    _mut(
        "box",
        "duplicate points",
        "valid",
        same=True,
        outline=[[0, 0], [0, 0], [40, 0], [40, 20], [40, 20], [0, 20], [0, 0], [0, 20]],
    ),
    _mut("box", "5,000 points inside", "valid", same=True, outline=_rng_points(5000)),
    _mut("box", "a boolean for a number", "invalid", "mu_table", mu_table=True),
    _mut("box", "a string for a number", "invalid", "target_angle", target_angle="37"),
    _mut("box", "a string for a length", "invalid", "thickness", thickness="10 mm"),
    _mut("box", "nested garbage outline", "invalid", "outline", outline=[[[0, 0]], {"x": [1]}, [1, 2]]),
    _mut("box", "a table for the COM", "invalid", "com", com={"x": 20, "z": 10}),
    _mut("box", "missing outline", "invalid", "outline", outline=None),
    _mut("box", "missing units", "invalid", "units", units=None),
    _mut("box", "missing target", "invalid", "target_angle", target_angle=None),
    _mut("box", "extra fields", "valid", same=True, colour="red", x_nested={"a": [1, [2, {"b": math.nan}]]}),
    _mut(
        "lever", "unknown gripper key", "valid", same=True, gripper={"tip_radius": 0.1, "x_brand": "Schunk"}
    ),
    _mut("lever", "gripper as a string", "invalid", "gripper", gripper="parallel"),
    _mut("lever", "gripper value NaN", "invalid", "gripper.clearance", gripper={"clearance": math.nan}),
    _mut("tri-in", "friction range reversed", "invalid", "mu_tip", mu_tip=[0.2, 0.1]),
    _mut("tri-in", "friction range of three", "invalid", "mu_table", mu_table=[0.1, 0.2, 0.3]),
    _mut("hexagon-edge", "target edge as a string", "invalid", "target_edge", target_edge="6"),
    _mut("hexagon-edge", "target edge as a float", "invalid", "target_edge", target_edge=6.0),
    _mut("plate", "units in capitals", "invalid", "units", units="MM"),
    _mut("plate", "a name with a slash", "invalid", "name", name="a/b"),
    _mut("mesh-box", "mesh outside the folder", "invalid", "mesh", mesh="../../etc/passwd"),
    _mut("mesh-box", "absolute mesh path", "invalid", "mesh", mesh="/etc/passwd"),
    _mut("mesh-box", "mesh that does not exist", "invalid", "mesh", mesh="nothere.stl"),
    _mut("mesh-box", "mesh is the folder", "invalid", "mesh", mesh="."),
    _mut("mesh-box", "mesh path a number", "invalid", "mesh", mesh=3),
    _mut("mesh-box", "garbage mesh bytes", "invalid", "mesh", files={"box.stl": bytes(range(256)) * 8}),
    _mut("mesh-box", "empty mesh file", "invalid", "mesh", files={"box.stl": b""}),
    _mut("mesh-box", "truncated mesh", "invalid", "mesh", files={"box.stl": F._box_meshes()["stl"][:400]}),
    _mut("mesh-box", "density a string", "invalid", "density", density="2.7"),
    _mut("mesh-box", "density NaN", "invalid", "density", density=math.nan),
    _mut("mesh-box", "pose a float", "invalid", "toppling_edge", toppling_edge=0.0),
    _mut("mesh-box", "pose out of range", "invalid", "initial_pose", initial_pose=2**63 - 1),
    _mut("mesh-obj", "use_hull a string", "invalid", "use_hull", use_hull="yes"),
    _mut("mesh-obj", "mesh com of two numbers", "invalid", "com", com=[1.0, 1.0]),
]
HAND_PICKED += [
    F.Case(
        {"part.toml": b'units = "mm\xff"\n' + F._doc(F.bases()["box"].data)}, "invalid", "file", "non-UTF-8"
    ),
    F.Case({"part.toml": b"\x00\x01\x02garbage"}, "invalid", "file", "binary garbage"),
    F.Case({"part.toml": b""}, "invalid", "units", "an empty file"),
    F.Case({"part.toml": b"units = [\n"}, "invalid", "file", "broken TOML"),
]


@pytest.mark.parametrize("case", HAND_PICKED, ids=lambda c: c.note)
def test_hand_picked_hostile_file(case):
    _run_case(case)


# ------------------------------------------------------------------------------------------------------------
# the fuzz runs

@pytest.mark.slow
@settings(max_examples=200, **FUZZ)
@given(case=F.cases())
def test_fuzz_quick(case):
    """200 random and mutated part files: loader and `analyze` on all, `design` on one in ten."""
    _run_case(case, design_one_in=10)


@pytest.mark.slow
@settings(max_examples=10_000, **FUZZ)
@given(case=F.cases())
def test_fuzz_10000(case):
    """10,000 random and mutated part files: loader and `analyze` on all, `design` on one in fifty (~200
    runs). About 5 min of CPU (design ~2 min of it); on 2 shared cores under load it takes longer."""
    _run_case(case, design_one_in=50)


# ------------------------------------------------------------------------------------------------------------
# the bugs the fuzzing found: one regression test each (strict xfail while open; see fuzz_cases.OPEN_BUGS)

def _mesh_case(tmp_path, mesh_value, files=None, **extra):
    data = dict(F.bases()["mesh-box"].data, mesh=mesh_value, **extra)
    fl = dict(F.bases()["mesh-box"].files) if files is None else files
    return F.Case({**fl, "part.toml": F._doc(data)}, "invalid", "mesh", f"mesh = {mesh_value!r}")


@known_bug("mesh-path-nul")
def test_mesh_path_with_nul_byte(tmp_path):
    # ValueError("embedded null byte") from Path.resolve() in mesh.part_fields escapes as an internal error
    F.check_case(_mesh_case(tmp_path, "box\u0000.stl"), tmp_path)


@known_bug("mesh-path-too-long")
def test_mesh_path_too_long(tmp_path):
    # OSError(ENAMETOOLONG) from Path.is_file() in mesh.load_mesh escapes as an internal error
    F.check_case(_mesh_case(tmp_path, "a" * 300 + ".stl"), tmp_path)


@known_bug("angle-tol-overflow")
def test_huge_angle_tolerance(tmp_path):
    # radians(1e308) is finite, degrees(...) of it is inf: design.json cannot be written (exit 3)
    data = dict(F.bases()["box"].data, gripper={"angle_tol_deg": 1e308})
    F.check_case(F.Case({"part.toml": F._doc(data)}, "any", None, "angle_tol_deg = 1e308"), tmp_path)


@known_bug("length-overflow")
def test_length_finite_in_its_units_but_not_in_mm(tmp_path):
    # d_A_prime = 1e308 in is finite, 2.5e309 mm is not: `analyze --json` writes inf (exit 3); check the mm
    # value
    data = dict(F.bases()["tri-in"].data, d_A_prime=1e308)
    F.check_case(F.Case({"part.toml": F._doc(data)}, "any", None, "d_A_prime = 1e308 in"), tmp_path)


@known_bug("huge-coordinates")
@pytest.mark.parametrize("s", [1e308, 1e-300], ids=["1e308", "1e-300"])
def test_extreme_coordinates_give_a_true_reason(s):
    """A square at 1e308 (or 1e-300) is not "collinear": the message must say the size is out of range, and
    the loader must not spray RuntimeWarnings (overflow, divide by zero) on the terminal."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(PartError) as info:
            Part(outline=[[0, 0], [s, 0], [s, s], [0, s]], com=[s / 2, s / 2], mu_table=0.2, mu_tip=0.1,
                 target_angle=30)
    assert info.value.field == "outline"
    assert "collinear" not in str(info.value) and "distinct" not in str(info.value), str(info.value)
    assert not caught, [str(w.message) for w in caught]


@known_bug("name-too-long")
def test_long_name_without_output_folder(tmp_path, monkeypatch):
    # `jawgen design` without -o writes out/<name>/: a 300-character name raises OSError (exit 3)
    monkeypatch.chdir(tmp_path)
    data = dict(F.bases()["box"].data, name="n" * 300)
    (tmp_path / "part.toml").write_bytes(F._doc(data))
    rc, out, err, _ = F.run_cli(["design", "part.toml", "--no-report", "--jaws", "none"])
    assert rc == 2, err
    assert err.startswith("jawgen: error: name: "), err


@known_bug("mesh-missing-module-message")
def test_missing_reader_module_message(tmp_path):
    # trimesh raises ModuleNotFoundError("No module named 'lxml'") with .name None: "needs the Python package
    # 'None'"
    case = _mesh_case(tmp_path, "part.3mf", files={"part.3mf": b"PK\x03\x04" + bytes(60)})
    F.write_case(case, tmp_path)
    with pytest.raises(PartError) as info:
        jawgen.load_part(tmp_path / "part.toml")
    assert info.value.field == "mesh"
    assert "'None'" not in str(info.value), str(info.value)


@known_bug("mesh-inconsistent-winding")
def test_mesh_with_a_flipped_triangle(tmp_path):
    """A closed box with one triangle wound the wrong way is still the box: either repair the winding (same
    COM and planar problem as the good box) or reject it naming `mesh`.  Today it loads with half the volume
    and the COM
    7.5 mm off centre, silently."""
    import trimesh

    box = trimesh.creation.box((30.0, 20.0, 10.0))
    faces = box.faces.copy()
    faces[0] = faces[0][::-1]
    flipped = trimesh.Trimesh(box.vertices, faces, process=False).export(file_type="stl")
    data = dict(F.bases()["mesh-box"].data)
    good = F.write_case(
        F.Case({**dict(F.bases()["mesh-box"].files), "part.toml": F._doc(data)}), tmp_path / "a"
    )
    bad = F.write_case(F.Case({"box.stl": flipped, "part.toml": F._doc(data)}), tmp_path / "b")
    want = jawgen.load_part(good)
    try:
        got = jawgen.load_part(bad)
    except PartError as exc:
        assert exc.field == "mesh", str(exc)
        return
    g, w = got.extra["mesh"]["mass"], want.extra["mesh"]["mass"]
    assert g.volume_mm3 == pytest.approx(w.volume_mm3, rel=1e-9)
    np.testing.assert_allclose(g.com, w.com, atol=1e-9)  # the 3D COM (the planar one may hide an offset)
    np.testing.assert_allclose(got.geometry.vertices, want.geometry.vertices, atol=1e-9)


@pytest.mark.parametrize(
    "value",
    [
        pytest.param("inf", marks=known_bug("cli-d-A-prime-inf")),
        pytest.param("1e309", marks=known_bug("cli-d-A-prime-inf")),
        "nan",
        "-1",
        "0",
    ],
)
def test_cli_d_A_prime_must_be_a_positive_finite_height(value):
    rc, out, err, _ = F.run_cli(["analyze", Path(__file__).parents[1] / "parts" / "no-grasp-plate.toml",
                                 "--d-A-prime", value, "--json"])
    assert rc == 2, err
    assert err.startswith("jawgen: error: d_A_prime: ") and len(err.strip().splitlines()) == 1, err


@known_bug("utf8-bom")
def test_hull_keeps_the_top_of_a_mirrored_sliver(tmp_path):
    """Found on CI's Hypothesis 6.173: a 40 × 1 mm sliver with a clockwise target (solved mirrored) lost its
    top vertex in the loader's hull, whose near-collinear test measured the wrong point's distance; its
    centroid then fell outside the "hull" and the valid part was rejected."""
    outline = [[0.0, 0.0], [40.0, 0.0], [4e-08, 0.4375], [5.960464477539063e-08, 1.0]]
    for target in (1.0, -1.0):
        part = Part(outline=outline, com=[13.333333353201548, 0.3333333333333333], mu_table=0.0, mu_tip=0.0,
                    target_angle=target)
        assert len(part.geometry.vertices) == 3 and part.geometry.vertices[2, 1] == 1.0
    data = {
        "units": "mm",
        "thickness": 1.0,
        "outline": outline,
        "com": [13.333333353201548, 0.3333333333333333],
        "mu_table": 0.0,
        "mu_tip": 0.0,
        "target_angle": -1.0,
    }
    F.check_case(F.Case({"part.toml": F._doc(data)}, "valid", None, "mirrored sliver"), tmp_path)


def test_part_file_with_utf8_bom(tmp_path):
    # Windows editors save "UTF-8 with BOM"; tomllib rejects the BOM: "Invalid statement (at line 1, column
    # 1)"
    base = F.bases()["box"]
    (tmp_path / "part.toml").write_bytes(b"\xef\xbb\xbf" + F._doc(base.data))
    assert jawgen.load_part(tmp_path / "part.toml").name == "box"


# ------------------------------------------------------------------------------------------------------------
# numerical edge cases

LEVER = F.LEVER


def lever(outline=None, com=None, s=1.0, mirror=False, **kw) -> Part:
    """The paper's lever (cm), optionally scaled by s (all lengths, gripper too) and mirrored."""
    o = np.asarray(LEVER["outline"] if outline is None else outline, float) * s
    c = np.asarray(LEVER["com"] if com is None else com, float) * s
    if mirror:
        o, c = o * [-1, 1], c * [-1, 1]
    d = dict(outline=o.tolist(), com=c.tolist(), mu_table=LEVER["mu_table"], mu_tip=LEVER["mu_tip"],
             epsilon=LEVER["epsilon"] * s, target_angle=-37.0 if mirror else 37.0, units="cm",
             thickness=LEVER["thickness"] * s, d_A_prime=[0.9 * s],
             gripper={k: v * s for k, v in LEVER["gripper"].items()})
    d.update(kw)
    return Part(**d)


def analysis(part) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # µ = 0 warns (docs/errors.md); checked separately
        doc = jawgen.analyze(part).to_dict()
    json.dumps(doc, allow_nan=False)  # strict JSON: no NaN or inf anywhere
    return doc


def _by_height(doc, scale=1.0):
    return {round(c["d_A_prime"] / scale, 6): c["feasible_d_A"] for c in doc["candidates"]}


def _match(g: dict, w: dict) -> dict:
    """Pair each candidate height of `w` with the one of `g` within 1e-5 of the largest height (rounding)."""
    tol = 1e-5 * max(w)
    out = {}
    for h in w:
        near = [k for k in g if abs(k - h) <= tol]
        assert len(near) == 1, (h, sorted(g), sorted(w))
        out[h] = g[near[0]]
    return out


def assert_same_analysis(got, want, *, scale=1.0, angle_tol=1e-6, abs_tol=1e-9, rel_tol=1e-6, sign=1.0):
    """`got` is `want` with every length times `scale` (and every angle times `sign`)."""
    for key in ("theta_t_deg", "theta_n_deg", "target_angle_deg"):
        assert got[key] == pytest.approx(sign * want[key], abs=angle_tol), key
    assert len(got["stable_angles_deg"]) == len(want["stable_angles_deg"])
    for a, b in zip(got["stable_angles_deg"], want["stable_angles_deg"], strict=True):
        assert a == pytest.approx(sign * b, abs=angle_tol)
    assert got["feasible"] == want["feasible"]
    w = _by_height(want)
    g = _match(_by_height(got, scale), w)
    for h in w:
        assert len(g[h]) == len(w[h]), (h, g[h], w[h])
        for (lo, hi), (wlo, whi) in zip(g[h], w[h], strict=True):
            tol = abs_tol + rel_tol * scale * max(abs(wlo), abs(whi))
            assert lo == pytest.approx(scale * wlo, abs=tol) and hi == pytest.approx(scale * whi, abs=tol), \
                (h, (lo, hi), (scale * wlo, scale * whi))


def test_lever_reference():
    """The reference the edge cases compare against: feasible, with the paper's dA' = 0.9 cm candidate."""
    doc = analysis(lever())
    assert doc["feasible"]
    assert _by_height(doc)[0.9]


def test_collinear_points_are_dropped():
    """Exact midpoints of every edge, and points 1e-12 of the size outside an edge, change nothing."""
    v = np.asarray(LEVER["outline"], float)
    nxt = np.roll(v, -1, axis=0)
    mids = (v + nxt) / 2
    e = nxt - v
    normal = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]   # outward for a CCW outline
    near = (v + 0.3 * e) + 1e-12 * 6.8 * normal
    base = analysis(lever())
    for extra in (mids, near, np.vstack([mids, near])):
        doc = analysis(lever(outline=np.vstack([v, extra])))
        assert doc["dropped_points"] == len(extra)
        assert doc["vertices"] == base["vertices"]
        assert_same_analysis(doc, base, angle_tol=0, abs_tol=0, rel_tol=0)


@pytest.mark.parametrize("offset", [1e-9, 1e-7, 1e-5])
def test_near_collinear_vertex(offset):
    """A vertex barely outside the top edge (kept: one more hull vertex) changes the analysis continuously."""
    v = np.asarray(LEVER["outline"], float)
    a, b = v[2], v[3]
    e = b - a
    out = np.array([e[1], -e[0]]) / np.linalg.norm(e)
    o = np.vstack([v[:3], (a + b) / 2 + offset * 6.8 * out, v[3:]])
    doc = analysis(lever(outline=o))
    assert len(doc["vertices"]) == 7
    assert_same_analysis(doc, analysis(lever()), angle_tol=1e-3, abs_tol=10 * offset * 6.8)


@pytest.mark.parametrize("cut", [1e-6, 1e-4])
def test_very_short_edge(cut):
    """Cutting the corner v3 by `cut` of its edges adds an edge of ~cut x size; results move by about that."""
    v = np.asarray(LEVER["outline"], float)
    a = v[2] + (v[1] - v[2]) * cut
    b = v[2] + (v[3] - v[2]) * cut
    doc = analysis(lever(outline=np.vstack([v[:2], a, b, v[3:]])))
    assert len(doc["vertices"]) == 7
    assert_same_analysis(doc, analysis(lever()), angle_tol=1e-3, abs_tol=10 * cut * 6.8)


VERTICAL = [[0, 0], [4.1, 0], [5.61, 2.24], [3.6, 3.75], [0, 3.49]]


@known_bug("hull-vertical-noise")
@pytest.mark.parametrize("noise", [1e-15, 1e-12, 1e-10], ids=["1e-15", "1e-12", "1e-10"])
def test_vertical_side_with_float_noise(noise):
    """A square whose left side carries float noise (as CAD exports write it: x = ±1e-15 instead of 0) is the
    square: 4 vertices, in both toppling directions.  Today the monotone-chain hull (part.convex_hull_ccw)
    sorts the near-vertical points by their noise, not along the side, and drops the top corner: "the part
    must rest on an edge" or a spurious fifth vertex."""
    import itertools

    for signs in itertools.product([-1, 0, 1], repeat=3):
        o = [
            [0, 0],
            [80, 0],
            [80, 80],
            [signs[0] * noise, 80],
            [signs[1] * noise, 40],
            [signs[2] * noise, 20],
        ]
        for target in (30, -30):
            p = Part(outline=o, com=[40, 40], mu_table=0.1, mu_tip=0.1, target_angle=target)
            assert len(p.geometry.vertices) == 4, (o, target, p.geometry.vertices)


def test_vertical_left_side():
    """A' edge at exactly 90° (a vertical left side): it lands at θn = 90° exactly, and A' on it works the
    same as on a side tilted by ±1e-9 cm."""
    doc = analysis(lever(outline=VERTICAL))
    assert doc["theta_n_deg"] == 90.0
    assert doc["feasible"]
    for dx in (1e-9, -1e-9):
        tilted = [p if p != [0, 3.49] else [dx, 3.49] for p in VERTICAL]
        assert_same_analysis(analysis(lever(outline=tilted)), doc, abs_tol=1e-8, angle_tol=1e-6)


def test_target_exactly_at_a_landing_angle():
    """The lever's e6 lands at atan2(0.77, 1.02) = 37.0492...°: a target exactly there (the pivot changes at
    the target) gives what targets 1e-9° either side give."""
    land = math.degrees(math.atan2(0.77, 1.02))
    at = analysis(lever(target_angle=land))
    assert at["pivots"][0]["to_deg"] == pytest.approx(land, abs=1e-6)
    assert at["feasible"]
    for t in (land - 1e-9, land + 1e-9):
        assert_same_analysis(analysis(lever(target_angle=t)), at, abs_tol=1e-8, angle_tol=1e-6)


@pytest.mark.parametrize(
    "outline,com",
    [([[0, 0], [40, 0], [40, 20], [0, 20]], [20, 10]), (VERTICAL, [1.53, 1.58])],
    ids=["box", "vertical-side"],
)
def test_target_exactly_at_the_next_stable_pose(outline, com):
    """A box (or the vertical-sided lever) with target 90° = θn: accepted and designed (or refused with
    reasons);
    90.001° is beyond θn: a PartError naming target_angle."""
    p = Part(outline=outline, com=com, mu_table=0.3, mu_tip=0.2, target_angle=90, epsilon=0.5)
    doc = analysis(p)
    assert doc["target_angle_deg"] == 90.0 and doc["theta_n_deg"] == 90.0
    d = jawgen.design(p).to_dict()
    json.dumps(d, allow_nan=False)
    assert d["feasible"] or d["reasons"]
    with pytest.raises(PartError) as info:
        analysis(Part(outline=outline, com=com, mu_table=0.3, mu_tip=0.2, target_angle=90.001, epsilon=0.5))
    assert info.value.field == "target_angle"


@pytest.mark.parametrize(
    "mu_table,mu_tip",
    [(0, LEVER["mu_tip"]), (LEVER["mu_table"], 0), (0, 0), ([0, 0.1], 0)],
    ids=["table", "tips", "both", "range-from-0"],
)
def test_zero_friction(mu_table, mu_tip):
    """µ = 0 (table and/or tips) is the limit of µ -> 0: same feasible heights as µ = 1e-12, finite output."""
    zero = analysis(lever(mu_table=mu_table, mu_tip=mu_tip))
    eps = lambda m: [x or 1e-12 for x in m] if isinstance(m, list) else (m or 1e-12)
    tiny = analysis(lever(mu_table=eps(mu_table), mu_tip=eps(mu_tip)))
    assert_same_analysis(zero, tiny, abs_tol=1e-8)
    part = lever(mu_table=mu_table, mu_tip=mu_tip)
    for c in zero["candidates"]:
        for lo, hi in c["feasible_d_A"]:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                v = jawgen.toppling_verdict(part, d_A=(lo + hi) / 2, d_A_prime=c["d_A_prime"])
            assert v.ok, v.message


# the lever in mm has a diameter of 67.91 mm; these put it at 1 µm and at 10 m
LEVER_SIZE_MM = 67.91008761590578


@pytest.mark.parametrize("size_mm", [1e-3, 1e4], ids=["1e-3mm", "1e4mm"])
def test_scale_invariance(size_mm):
    """The same part at 1e-3 mm and 1e4 mm: identical angles, and every analyze height scales with it."""
    base = analysis(lever(units="mm", s=10.0))
    s = size_mm / LEVER_SIZE_MM
    doc = analysis(lever(units="mm", s=10.0 * s))
    assert_same_analysis(doc, base, scale=s, abs_tol=1e-9, rel_tol=1e-6)


@pytest.mark.parametrize("units,factor", [("mm", 10.0), ("in", 1 / 2.54), ("m", 0.01)])
def test_units_are_only_a_scale(units, factor):
    """The lever written in mm, in or m: the same analysis, heights in that unit."""
    doc = analysis(lever(units=units, s=factor))
    assert_same_analysis(doc, analysis(lever()), scale=factor, abs_tol=1e-9, rel_tol=1e-6)


def test_mirror_is_exact():
    """The lever mirrored in X with target -37° is solved mirrored: angles negate, heights stay."""
    doc = analysis(lever(mirror=True))
    assert doc["direction"] == "clockwise"
    base = analysis(lever())
    assert_same_analysis(doc, base, sign=-1.0, angle_tol=1e-9, abs_tol=1e-12, rel_tol=0)
    assert sorted(map(tuple, doc["vertices"])) == sorted((-x if x else 0.0, z) for x, z in base["vertices"])


def _tips(part):
    d = jawgen.design(part).to_dict()
    json.dumps(d, allow_nan=False)
    return d


@pytest.mark.slow
def test_design_mirror():
    base, mir = _tips(lever()), _tips(lever(mirror=True))
    assert base["feasible"] and mir["feasible"]
    for k, v in base["tips"].items():
        want = -v if k.startswith("x_") else v
        assert mir["tips"][k] == pytest.approx(want, abs=1e-9), k


@pytest.mark.slow
@known_bug("design-tie-break")
def test_design_scale_invariance():
    """The whole design, gripper scaled too, at 3.7, 20, 147 (1e4 mm) and 1000 times the lever's 68 mm: the
    same tips up to scale.  Today several candidates have exactly equal scores (the toppling margin bounds
    them all) and are ordered by float noise (np.argsort / list.sort of tied floats), so another tie wins at
    another scale (seen: a different d_B at 20 x, a different d_A at 3.7 x).  (Small parts are not compared:
    accessibility keeps an absolute 2 µm gap, grasp/accessibility.py ACCESS_MIN_GAP, so a 1 mm lever designs
    differently and a 0.1 mm one not at all.)"""
    base = _tips(lever(units="mm", s=10.0))
    for factor in (3.7, 20.0, 1e4 / LEVER_SIZE_MM, 1000.0):
        doc = _tips(lever(units="mm", s=10.0 * factor))
        assert doc["feasible"] == base["feasible"]
        for k, v in base["tips"].items():
            assert doc["tips"][k] == pytest.approx(factor * v, rel=1e-5, abs=2e-9), (factor, k)


@pytest.mark.slow
def test_design_zero_friction():
    d = _tips(lever(mu_table=0, mu_tip=0))
    assert d["feasible"] or d["reasons"]
