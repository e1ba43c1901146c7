"""The finger interface of a real gripper (issue 21, item 1): `[gripper.interface]` screws and pins machined
where the interface puts them (measured in the STL and the DXF), validated as bad input naming the field, and
the datasheet limits (stroke per jaw, max_finger_length, a hole in the sweep) failing with a message naming
them."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import tomllib
import trimesh

from jawgen.part import Gripper, PartError, jaw_density, part_from_dict

try:
    from .conftest import PARTS, run_cli
except ImportError:  # pragma: no cover
    from conftest import PARTS, run_cli

TRIANGLE = (PARTS / "triangle.toml").read_text(encoding="utf-8").replace('name = "triangle"', 'name = "tri"')
#: 4 screws (2 counterbored M4, 2 tapped M3) and 2 H7 pins on a 40 x 20 mm face, (u, v) mm from its top back
#: corner
SCREWS = [([6, 6], "M4", "counterbored", None), ([34, 6], "M4", "counterbored", None),
          ([6, 14], "M3", "tapped", 6), ([34, 14], "M3", "tapped", 6)]
PINS = [([14, 10], 3.0, 5), ([26, 10], 3.0, 5)]


def interface_toml(top=None, extra="") -> str:
    rows = []
    for at, thread, kind, depth in SCREWS:
        rows.append(
            f'{{at = {at}, thread = "{thread}", kind = "{kind}"' + (f", depth = {depth}}}" if depth else "}")
        )
    pins = [f'{{at = {at}, diameter = {d}, fit = "H7", depth = {depth}}}' for at, d, depth in PINS]
    return (
        f"[gripper]\n{extra}[gripper.interface]\nlength = 40\nheight = 20\n"
        + (f"top = {top}\n" if top else "")
        + f"screws = [{', '.join(rows)}]\npins = [{', '.join(pins)}]\n"
    )


def _write(tmp_path, text, name="tri.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    d = tmp_path_factory.mktemp("iface")
    path = _write(d, TRIANGLE + interface_toml(extra="max_finger_length = 120\n"))
    r = run_cli("design", path, "-o", d / "out", "--no-report", "--no-robustness", "--jaws", "tips")
    assert r.returncode == 0, r.stdout + r.stderr
    return d / "out"


def _circles(dxf_path) -> dict:
    import ezdxf

    out = {}
    for e in ezdxf.readfile(dxf_path).modelspace():
        if e.dxftype() == "CIRCLE":
            out.setdefault(e.dxf.layer, []).append((e.dxf.center.x, e.dxf.center.y, e.dxf.radius))
    return out


def _face_corner(dxf_path) -> tuple:
    """(x1, z1): the right jaw's back face and top, the mounting face's origin, read off the DXF profile."""
    import ezdxf

    pts = np.array([p[:2] for e in ezdxf.readfile(dxf_path).modelspace().query("LWPOLYLINE[layer=='PROFILE']")
                    for p in e.get_points()])
    return float(pts[:, 0].max()), float(pts[:, 1].max())


@pytest.mark.slow   # a whole design (or pose table) through the CLI: quick selection stays quick
def test_holes_in_the_dxf_where_the_interface_puts_them(designed):
    dxf = designed / "jaw_right_tips.dxf"
    x1, z1 = _face_corner(dxf)
    circles = _circles(dxf)
    assert "HOLES" not in circles and "CBORE" not in circles           # the shorthand mount is replaced
    want_screws = sorted((x1 - at[0], z1 - at[1], {"M4": 4.5, "M3": 2.5}[th] / 2) for at, th, *_ in SCREWS)
    want_pins = sorted((x1 - at[0], z1 - at[1], d / 2) for at, d, _ in PINS)
    want_cbore = sorted((x1 - at[0], z1 - at[1], 4.0) for at, _, kind, _ in SCREWS if kind == "counterbored")
    for layer, want in (
        ("IFACE_SCREWS", want_screws),
        ("IFACE_PINS", want_pins),
        ("IFACE_CBORE", want_cbore),
    ):
        assert np.allclose(sorted(circles[layer]), want, atol=1e-9), layer


def _loops_at(mesh, y) -> list:
    """(centre x, centre z, mean radius) of every closed loop of the mesh's section by the plane y = const."""
    section = mesh.section(plane_origin=[0, y, 0], plane_normal=[0, 1, 0])
    out = []
    for loop in section.discrete:
        xz = np.asarray(loop)[:, [0, 2]]
        c = xz.mean(axis=0)
        out.append((c[0], c[1], float(np.linalg.norm(xz - c, axis=1).mean())))
    return out


def _has_hole(loops, x, z, r, tol=0.01) -> bool:
    return any(abs(a - x) < tol and abs(b - z) < tol and abs(rr - r) < tol for a, b, rr in loops)


@pytest.mark.slow   # a whole design (or pose table) through the CLI: quick selection stays quick
def test_holes_in_the_stl_where_the_interface_puts_them(designed):
    x1, z1 = _face_corner(designed / "jaw_right_tips.dxf")
    mesh = trimesh.load(designed / "jaw_right_tips.stl", force="mesh")
    y_face = mesh.bounds[1][1]                                   # +Y: the mounting face
    near_face = _loops_at(mesh, y_face - 0.5)                    # every hole is open here
    near_back = _loops_at(mesh, mesh.bounds[0][1] + 0.5)         # only the counterbores reach the -Y face
    for (u, v), thread, kind, _ in SCREWS:
        x, z = x1 - u, z1 - v
        r = {"M4": 4.5, "M3": 2.5}[thread] / 2
        assert _has_hole(near_face, x, z, r, tol=0.02), (u, v)
        if kind == "counterbored":
            assert _has_hole(near_back, x, z, 4.0, tol=0.02), (u, v)
        else:                                                     # tapped from the gripper side: blind
            assert not any(abs(a - x) < 0.1 and abs(b - z) < 0.1 for a, b, _ in near_back), (u, v)
    for (u, v), d, _ in PINS:
        assert _has_hole(near_face, x1 - u, z1 - v, d / 2, tol=0.02)
        assert not any(abs(a - (x1 - u)) < 0.1 and abs(b - (z1 - v)) < 0.1 for a, b, _ in near_back)


@pytest.mark.slow   # a whole design (or pose table) through the CLI: quick selection stays quick
def test_design_json_keeps_the_interface_and_check_rebuilds_it(designed):
    doc = json.loads((designed / "design.json").read_text())
    face = doc["part_input"]["gripper"]["interface"]
    assert len(face["screws"]) == 4 and len(face["pins"]) == 2 and face["pins"][0]["fit"] == "H7"
    checks = json.loads((designed / "checks.json").read_text())["checks"]
    length = [c for c in checks if c["name"] == "finger_length"]
    assert len(length) == 2 and all(c["ok"] and c["limit"] == 120 for c in length)
    r = run_cli("check", designed)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.parametrize("change, field", [
    (("[34, 6]", "[38, 6]"), "gripper.interface.screws[2].at"),                # outside the face
    (("[14, 10]", "[9, 9]"), "gripper.interface.pins[1].at"),                  # overlaps screw 1
    # larger than the face
    (("diameter = 3.0, fit", "diameter = 30, fit"), "gripper.interface.pins[1].diameter"),
    (('thread = "M3"', 'thread = "M2"'), "gripper.interface.screws[3].thread"),
])
def test_bad_interface_is_bad_input_naming_the_field(tmp_path, change, field):
    text = TRIANGLE + interface_toml()
    assert change[0] in text
    path = _write(tmp_path, text.replace(change[0], change[1], 1))
    r = run_cli("analyze", path)
    assert r.returncode == 2 and f"error: {field}:" in r.stderr, r.stderr


def test_interface_file_serves_many_parts(tmp_path):
    face = interface_toml().split("[gripper.interface]\n", 1)[1]
    (tmp_path / "grippers").mkdir()
    (tmp_path / "grippers" / "g.toml").write_text('units = "mm"\n' + face, encoding="utf-8")
    inline = part_from_dict(tomllib.loads(TRIANGLE + interface_toml()))
    cm = TRIANGLE.replace('units = "mm"', 'units = "cm"')  # the file's own units, not the part's
    data = tomllib.loads(cm + '[gripper]\ninterface = "grippers/g.toml"\n')
    data["outline"] = [[x / 10 for x in p] for p in data["outline"]]
    data["com"] = [c / 10 for c in data["com"]]
    data["thickness"] = 0.5
    part = part_from_dict(data, base=tmp_path)
    assert [(h.u, h.v, h.diameter) for h in part.gripper.interface.holes] == \
           [(h.u, h.v, h.diameter) for h in inline.gripper.interface.holes]
    with pytest.raises(PartError, match="gripper.interface: cannot read"):
        part_from_dict({**data, "gripper": {"interface": "grippers/none.toml"}}, base=tmp_path)


@pytest.mark.slow   # a whole design through the CLI or the server (~3 s of CPU): quick selection stays quick
def test_a_hole_in_the_sweep_fails_naming_the_hole(tmp_path):
    path = _write(tmp_path, TRIANGLE + interface_toml(top=50))
    r = run_cli("design", path, "-o", tmp_path / "out", "--no-report", "--no-robustness", "--jaws", "swept")
    assert r.returncode == 1
    assert "interface screw" in r.stderr and "cuts the part's sweep" in r.stderr, r.stderr


@pytest.mark.slow   # a whole design (or pose table) through the CLI: quick selection stays quick
def test_finger_length_and_stroke_limits_fail_naming_the_limit(tmp_path):
    limits = (
        "max_finger_length = 30\nstroke = 20\nmax_finger_mass = 0.01\nguide_offset = 10\nmax_moment = 0.5\n"
    )
    path = _write(tmp_path, TRIANGLE + interface_toml(extra=limits))
    r = run_cli("design", path, "-o", tmp_path / "out", "--no-report", "--no-robustness", "--jaws", "tips")
    assert r.returncode == 1
    assert "gripper.max_finger_length 30 mm" in r.stderr and "too long" in r.stderr, r.stderr
    assert "gripper.stroke = 20 mm" in r.stderr and "short by" in r.stderr
    checks = json.loads((tmp_path / "out" / "checks.json").read_text())["checks"]
    bad = {c["name"]: c for c in checks if not c["ok"]}
    assert bad["finger_length"]["where"]["by"] == pytest.approx(bad["finger_length"]["value"] - 30)
    # the symmetric drive: half the opening per jaw
    assert bad["stroke"]["limit"] == 10
    # 20 N at the lowest tip, lever from 10 mm above the face's top edge: N·m; the mass from steel, in kg
    moment = bad["guide_moment"]
    assert moment["value"] == pytest.approx(
        20 * (bad["finger_length"]["value"] + 10 - 1.5 + 1.0) / 1000, rel=0.2
    )
    assert "gripper.max_moment 0.5 N·m" in moment["message"] and moment["where"]["by"] > 0
    mass = bad["finger_mass"]
    assert mass["where"]["density_g_cm3"] == 7.85 and "gripper.max_finger_mass 10 g" in mass["message"]


@pytest.mark.parametrize("name", sorted(p.name for p in (PARTS / "grippers").glob("*.toml")))
def test_example_interface_files_load_and_say_they_are_examples(name):
    path = PARTS / "grippers" / name
    assert path.read_text(encoding="utf-8").startswith("# EXAMPLE interface file")
    data = tomllib.loads(TRIANGLE + f'[gripper]\ninterface = "grippers/{name}"\n')
    face = part_from_dict(data, base=PARTS).gripper.interface
    assert face.screws and face.source == f"grippers/{name}"


def test_key_groove_is_cut_into_the_mounting_face(tmp_path):
    """A 2 mm wide, 1.5 mm deep key groove 18 mm down the face: the jaw loses exactly the groove's volume (it
    meets no hole), and the DXF draws it on IFACE_KEY."""
    from jawgen.cad import export, profiles, solids
    from jawgen.cad.build import jaw_inputs
    from jawgen.grasp.search import design

    base = part_from_dict(tomllib.loads(TRIANGLE + interface_toml()))
    keyed = part_from_dict(tomllib.loads(TRIANGLE + interface_toml().replace(
        "height = 20\n", "height = 20\nkey_width = 2\nkey_depth = 1.5\nkey_v = 18\n")))
    inputs = jaw_inputs(design(base))
    for side in ("right", "left"):
        plain_in = inputs[side]
        keyed_in = dataclasses.replace(plain_in, gripper=keyed.gripper)   # the same jaw, the keyed interface
        prof = profiles.tips_profile(plain_in)
        v0 = solids.jaw_solid(prof, plain_in).volume()
        v1 = solids.jaw_solid(profiles.tips_profile(keyed_in), keyed_in).volume()
        assert v0 - v1 == pytest.approx(40 * 2 * 1.5, rel=1e-6), side
        layers = [layer.name for layer in export.dxf_layers(prof, keyed.gripper.interface)]
        assert layers[-1] == "IFACE_KEY"
    with pytest.raises(PartError, match="key_v"):
        part_from_dict(tomllib.loads(TRIANGLE + interface_toml().replace(
            "height = 20\n", "height = 20\nkey_width = 4\nkey_depth = 1\nkey_v = 19\n")))


def test_finger_mass_follows_the_material():
    """The mass limit weighs the finger in `[gripper] material` (or `material_density`), not always in
    steel."""
    steel = Gripper.from_dict({}, 1.0)
    alu = Gripper.from_dict({"material": "aluminium-6061-t6"}, 1.0)
    own = Gripper.from_dict({"material": "custom", "youngs_modulus": 110, "yield_strength": 800,
                             "material_density": 4.43, "max_finger_mass": 0.1}, 1.0)
    assert (jaw_density(steel), jaw_density(alu), jaw_density(own)) == (7.85, 2.70, 4.43)
    with pytest.raises(PartError, match="gripper.material_density"):
        Gripper.from_dict({"material": "custom", "youngs_modulus": 110, "yield_strength": 800,
                           "max_finger_mass": 0.1}, 1.0)
    with pytest.raises(PartError, match="gripper.material_density"):
        Gripper.from_dict({"material_density": -1.0}, 1.0)
