"""Hostile part files for tests/test_fuzz.py (jawgen issue 8, item 3), and the checks every one of them must
pass.

What is here
------------
* `toml_document(data)`: a TOML writer that can say anything a user (or a broken tool) might write: NaN, ±inf,
  1e308, 5e-324, booleans, strings where numbers belong, nested arrays and inline tables, any Unicode in keys
  and strings.  (tomllib cannot write; tomli_w refuses NaN keys of some kinds, and we need exact control.)
* `BASES`: small valid parts (outline parts in mm, cm and in, a clockwise one, an infeasible one, the paper's
  lever, and mesh parts from a generated 30 x 20 x 10 mm box in STL and OBJ).
* `cases()`: a hypothesis strategy of `Case`s: a base part mutated one way (a wrong type, a hostile number, a
  missing or extra field, duplicate / 5,000 extra points, non-UTF-8 bytes, a bad mesh path or mesh file, ...),
  a random valid part, or whole-document garbage.  Each case says what the loader must do with it (`expect`,
  `field`).
* `check_case(case, folder)`: writes the case into a folder and checks the contract on it: (a)
  `jawgen.load_part` raises only `jawgen.PartError`, whose message names a field; (b) `jawgen analyze FILE
  --json` and `jawgen design FILE -o DIR --no-report --jaws none`, run in-process through `jawgen.cli.main`,
  never raise, never return 3 (internal error), return 2 with exactly one stderr line naming the field for bad
  input, and 0/1 with strict JSON for a valid part.

Known bugs
----------
`OPEN_BUGS` lists the bugs found by this fuzzing that are not fixed yet (docs/errors.md, "Known problems").
While a bug is open, the strategies do not generate the inputs that trigger it (so the fuzz run stays green
and keeps finding *new* problems), and its regression test in test_fuzz.py / test_robust_io.py is a strict
xfail.  When a fix lands, remove its id here: the regression test then runs normally, and the fuzz starts
generating those inputs.
"""
from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import os
import posixpath
import re
import shutil
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

#: Open bugs (see the module docstring).  Remove an id when its fix lands.
OPEN_BUGS = frozenset()   # every bug this fuzzing found is fixed; add an id here for a new open one

NAN, INF = float("nan"), float("inf")
UNITS = ("mm", "cm", "in", "m")

#: Every field name a PartError may name (outline[3], com[1], gripper.tip_radius, target_pose/toppling_edge,
#: ...).
FIELD_RE = re.compile(
    r"^(file|units|name|thickness|outline(\[\d+\])?|com(\[\d+\])?|mu_table|mu_tip|epsilon|com_uncertainty"
    r"|target_angle|target_edge|target_pose|gripper(\.[A-Za-z_][A-Za-z0-9_]*)?|d_A_prime|d_A|mesh|density"
    r"|use_hull|initial_pose|toppling_edge|target_pose/toppling_edge|sweep)$")


def names_field(got: str, want: str) -> bool:
    """Does the error field `got` name the field `want` (outline[3] names outline; a/b names a and b)?"""
    return got == want or got.startswith(want + "[") or got.startswith(want + ".") or want in got.split("/")


# ------------------------------------------------------------------------------------------------------------
# a TOML writer that can write anything

_BARE = re.compile(r"[A-Za-z0-9_-]+")  # used with fullmatch: "$" would accept a trailing newline


def toml_string(s: str) -> str:
    out = ['"']
    for c in s:
        o = ord(c)
        if c == '"':
            out.append('\\"')
        elif c == "\\":
            out.append("\\\\")
        elif o < 0x20 or o == 0x7F:
            out.append(f"\\u{o:04X}")
        else:
            out.append(c)
    out.append('"')
    return "".join(out)


def toml_key(k: str) -> str:
    return k if _BARE.fullmatch(k) else toml_string(k)


def toml_value(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        r = repr(v)
        return r if any(c in r for c in ".en") else r + ".0"
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def toml_document(data: dict) -> str:
    """TOML text for a table: plain keys first, then each table-valued key as a [section]."""
    lines, sections = [], []
    for k, v in data.items():
        if isinstance(v, dict):
            sections.append((k, v))
        else:
            lines.append(f"{toml_key(k)} = {toml_value(v)}")
    for k, v in sections:
        lines.append("")
        lines.append(f"[{toml_key(k)}]")
        lines.extend(f"{toml_key(kk)} = {toml_value(vv)}" for kk, vv in v.items())
    return "\n".join(lines) + "\n"


def same_value(a, b) -> bool:
    """Equality with NaN == NaN and float/int kept apart (for the writer's round-trip test)."""
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1, a) == math.copysign(1, b))
    if type(a) is not type(b):
        return False
    if isinstance(a, list):
        return len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same_value(a[k], b[k]) for k in a)
    return a == b


# ------------------------------------------------------------------------------------------------------------
# base parts

def _stl_bytes(mesh) -> bytes:
    return mesh.export(file_type="stl")


@lru_cache(maxsize=None)
def _box_meshes() -> dict:
    import trimesh

    box = trimesh.creation.box((30.0, 20.0, 10.0))
    return {"stl": _stl_bytes(box), "obj": box.export(file_type="obj").encode()}


@dataclass(frozen=True)
class Base:
    name: str
    data: dict
    files: tuple = ()            # ((relative path, bytes), ...) beside part.toml
    mesh: bool = False
    slow_design: bool = False    # a feasible part: `jawgen design` takes seconds, so it runs on a sample only


LEVER = {
    "name": "videotape-lever", "units": "cm", "thickness": 0.6,
    "outline": [[0, 0], [4.1, 0], [5.61, 2.24], [3.6, 3.75], [1.02, 3.49], [-1.02, 0.77]],
    "com": [1.53, 1.58], "mu_table": 0.176, "mu_tip": 0.087, "epsilon": 0.1, "target_angle": 37,
    "d_A_prime": [0.9],
    "gripper": {"tip_radius": 0.1, "clearance": 0.05, "tool_radius": 0.1, "table_gap": 0.1},
}


@lru_cache(maxsize=None)
def bases() -> dict:
    m = _box_meshes()
    out = [
        Base(
            "box",
            {
                "name": "box",
                "units": "mm",
                "thickness": 10,
                "outline": [[0, 0], [40, 0], [40, 20], [0, 20]],
                "com": [20, 10],
                "mu_table": 0.3,
                "mu_tip": 0.2,
                "epsilon": 0.5,
                "target_angle": 45,
            },
        ),
        Base(
            "tri-in",
            {
                "units": "in",
                "thickness": 0.25,
                "outline": [[0, 0], [2, 0], [0.5, 1.5]],
                "com": [0.8, 0.5],
                "mu_table": [0.1, 0.2],
                "mu_tip": [0.05, 0.1],
                "target_angle": -30,
                "com_uncertainty": 0.01,
                "gripper": {"tip_radius": 0.02, "stroke": 3.0},
            },
        ),
        Base(
            "plate",
            {
                "name": "no-grasp-plate",
                "units": "mm",
                "thickness": 20,
                "outline": [[0, 0], [60, 0], [60, 8], [0, 8]],
                "com": [30, 4],
                "mu_table": 0.05,
                "mu_tip": 0.8,
                "epsilon": 0.2,
                "target_angle": 60,
            },
        ),
        Base(
            "hexagon-edge",
            {
                "units": "mm",
                "thickness": 5,
                "outline": [[0, 0], [10, 0], [15, 8.66], [10, 17.32], [0, 17.32], [-5, 8.66]],
                "com": [5, 8.66],
                "mu_table": 0.2,
                "mu_tip": 0.1,
                "target_edge": 6,
                "gripper": {"clearance": 0.2, "angle_tol_deg": 1.0},
            },
        ),
        Base("lever", copy.deepcopy(LEVER), slow_design=True),
        Base(
            "mesh-box",
            {
                "name": "mesh-box",
                "units": "mm",
                "mesh": "box.stl",
                "density": 2.7,
                "mu_table": 0.3,
                "mu_tip": 0.2,
                "epsilon": 0.5,
                "target_angle": 30,
                "toppling_edge": 0,
            },
            files=(("box.stl", m["stl"]),),
            mesh=True,
        ),
        Base(
            "mesh-obj",
            {
                "units": "mm",
                "mesh": "meshes/box.obj",
                "com": [1.0, 1.0, 1.0],
                "mu_table": 0.3,
                "mu_tip": 0.2,
                "target_angle": 30,
                "initial_pose": 0,
                "toppling_edge": 1,
            },
            files=(("meshes/box.obj", m["obj"]),),
            mesh=True,
        ),
    ]
    return {b.name: b for b in out}


# fields by kind, per base type
NUMERIC_OUTLINE = ("thickness", "target_angle", "epsilon", "com_uncertainty")
NUMERIC_MESH = ("target_angle", "epsilon", "com_uncertainty", "density")
FRICTION = ("mu_table", "mu_tip")
GRIPPER_NUMERIC = ("tip_radius", "clearance", "tool_radius", "table_gap", "stroke", "grip_force", "wall_min",
                   "finger_margin", "mount_bolt", "mount_cbore_dia", "mount_cbore_depth", "mount_spacing",
                   "mount_base_thickness", "close_speed", "angle_tol_deg")
REQUIRED_OUTLINE = ("units", "mu_table", "mu_tip", "outline", "com", "thickness")
REQUIRED_MESH = {"units": "units", "mu_table": "mu_table", "mu_tip": "mu_tip", "mesh": "outline",
                 "toppling_edge": "toppling_edge", "target_angle": "target_angle"}
OPTIONAL = ("name", "epsilon", "com_uncertainty", "gripper", "d_A_prime")


# ------------------------------------------------------------------------------------------------------------
# values

HOSTILE_FLOATS = (NAN, INF, -INF, 1e308, -1e308, 1.7976931348623157e308, 1e-300, -1e-300, 5e-324, 0.0, -0.0,
                  1e-12, 1e12, -1.0, 0.5, 37.0, 90.0, 180.0, 359.999, 360.0, 1e16 + 2, 2.0)
HOSTILE_INTS = (0, 1, -1, 2, 3, 7, 37, 2**31, 2**53 + 1, 2**63 - 1, -2**63)
TRAP_STRINGS = ("37", "nan", "inf", "", " ", "1e308", "0x10", "true", "mm", "../x", "\u0000", "é", "∞", "1,5")

finite_floats = st.one_of(st.sampled_from([f for f in HOSTILE_FLOATS if math.isfinite(f)]),
                          st.floats(allow_nan=False, allow_infinity=False))
numbers = st.one_of(st.sampled_from(HOSTILE_FLOATS), st.sampled_from(HOSTILE_INTS),
                    st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**63, 2**63 - 1))
texts = st.one_of(st.sampled_from(TRAP_STRINGS), st.text(max_size=12))
keys = st.text(max_size=8)
scalars = st.one_of(numbers, st.booleans(), texts)
garbage = st.recursive(
    scalars, lambda c: st.one_of(st.lists(c, max_size=4), st.dictionaries(keys, c, max_size=3)), max_leaves=12
)
#: values that are not numbers by the contract (NaN and infinities count as not numbers), and not lists
bad_number_scalar = st.one_of(st.booleans(), texts, st.sampled_from([NAN, INF, -INF]),
                              st.dictionaries(keys, garbage, max_size=3))


@st.composite
def list_with_a_bad_element(draw, length=None):
    n = draw(st.integers(0, 3)) if length is None else length - 1
    items = draw(st.lists(finite_floats, min_size=n, max_size=n))
    items.insert(draw(st.integers(0, n)), draw(bad_number_scalar))
    return items


bad_number = st.one_of(bad_number_scalar, st.lists(garbage, max_size=4))       # for scalar number fields
bad_friction = st.one_of(bad_number_scalar, list_with_a_bad_element(length=2),
                         st.lists(finite_floats, min_size=0, max_size=1),
                         st.lists(finite_floats, min_size=3, max_size=5))
bad_heights = st.one_of(
    bad_number_scalar.filter(lambda v: not isinstance(v, float)), list_with_a_bad_element()
)
bad_integer = st.one_of(
    st.booleans(),
    texts,
    st.sampled_from([NAN, INF, 2.0, 0.0, -1.5, 1e308]),
    st.floats(),
    st.lists(garbage, max_size=3),
    st.dictionaries(keys, garbage, max_size=2),
)
bad_text = st.one_of(
    numbers, st.booleans(), st.lists(garbage, max_size=3), st.dictionaries(keys, garbage, max_size=2)
)
bad_table = st.one_of(scalars, st.lists(garbage, max_size=3))


# ------------------------------------------------------------------------------------------------------------
# cases

@dataclass
class Case:
    """One hostile part file (plus mesh files): what to write and what the loader must do with it."""

    files: dict                 # relative path -> bytes; "part.toml" is the part file
    expect: str = "any"         # "invalid": PartError naming `field`; "valid": loads; "any": either
    field: str | None = None
    note: str = ""
    same_as: str | None = None  # a base whose `analyze --json` result this case must reproduce exactly
    design: bool = True         # run `jawgen design` when the part loads (False: a sampled-out slow base)

    def __repr__(self):  # what hypothesis prints for a failing example
        text = self.files["part.toml"]
        shown = text[:1500] + (b"..." if len(text) > 1500 else b"")
        return (
            f"Case({self.note!r}, expect={self.expect!r}, field={self.field!r}, same_as={self.same_as!r}, "
            f"files={sorted(self.files)}, part.toml=\n{shown.decode('utf-8', 'backslashreplace')})"
        )


def _doc(data) -> bytes:
    return toml_document(data).encode("utf-8")


LENGTH_FIELDS = ("outline", "com", "thickness", "epsilon", "com_uncertainty", "d_A_prime", "gripper")


def overflows_in_mm(data) -> bool:
    """Is some length finite in the part's units but infinite in millimetres (1e308 in)?"""
    units = data.get("units") if isinstance(data, dict) else None
    scale = {"mm": 1.0, "cm": 10.0, "in": 25.4, "m": 1000.0}.get(units) if isinstance(units, str) else None
    if not scale or scale == 1.0:
        return False

    def leaves(v):
        if isinstance(v, dict):
            for x in v.values():
                yield from leaves(x)
        elif isinstance(v, (list, tuple)):
            for x in v:
                yield from leaves(x)
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            yield float(v)

    return any(math.isfinite(x) and not math.isfinite(x * scale)
               for k in LENGTH_FIELDS if k in data for x in leaves(data[k]))


def _case(base: Base, data, *, note, expect="any", field=None, same_as=None, files=None, design_sample=True):
    if "length-overflow" in OPEN_BUGS and isinstance(data, dict):
        assume(not overflows_in_mm(data))
    out = dict(base.files) if files is None else files
    out["part.toml"] = data if isinstance(data, bytes) else _doc(data)
    return Case(
        out, expect, field, f"{base.name}: {note}", same_as, design=design_sample or not base.slow_design
    )


def _hull_points(outline) -> np.ndarray:
    return np.asarray(outline, dtype=float)


@st.composite
def mutated(draw, base: Base):
    """A base part with one thing changed (see the module docstring)."""
    data = copy.deepcopy(base.data)
    sample = draw(st.integers(0, 9)) == 0  # slow bases: design only one case in ten
    kinds = ["bad_number", "any_number", "friction", "gripper", "delete_required", "delete_optional", "extra",
             "units", "name", "bytes_bad_utf8", "bytes_noise", "bytes_nul", "d_A_prime"]
    if base.mesh:
        kinds += ["mesh_path", "mesh_file", "mesh_geometry", "mesh_field", "mesh_com"]
    else:
        kinds += [
            "outline_point",
            "com_value",
            "duplicates",
            "interior_points",
            "random_points",
            "few_points",
            "scale",
            "target",
        ]
    kind = draw(st.sampled_from(kinds))
    c = lambda d, **kw: _case(base, d, design_sample=sample, **kw)

    if kind == "bad_number":
        key = draw(st.sampled_from(NUMERIC_MESH if base.mesh else NUMERIC_OUTLINE))
        v = draw(bad_number)
        data[key] = v
        if key == "target_angle" and "target_angle" not in base.data:
            return c(data, note=f"{key} = {v!r} (beside target_edge)", expect="invalid", field=key)
        return c(data, note=f"{key} = {v!r}", expect="invalid", field=key)
    if kind == "any_number":
        key = draw(st.sampled_from(NUMERIC_MESH + FRICTION if base.mesh else NUMERIC_OUTLINE + FRICTION))
        data[key] = v = draw(numbers)
        if math.isfinite(float(v)):
            return c(data, note=f"{key} = {v!r}")
        return c(data, note=f"{key} = {v!r}", expect="invalid", field=key)
    if kind == "friction":
        key = draw(st.sampled_from(FRICTION))
        if draw(st.booleans()):
            v = draw(bad_friction)
            data[key] = v
            return c(data, note=f"{key} = {v!r}", expect="invalid", field=key)
        v = draw(st.lists(numbers, min_size=2, max_size=2))
        data[key] = v
        ok = all(not isinstance(x, bool) and math.isfinite(float(x)) for x in v)
        return c(data, note=f"{key} = {v!r}", **({} if ok else {"expect": "invalid", "field": key}))
    if kind == "gripper":
        how = draw(st.sampled_from(["bad_table", "bad_value", "any_value", "extra_key"]))
        if how == "bad_table":
            v = draw(bad_table)
            data["gripper"] = v
            return c(data, note=f"gripper = {v!r}", expect="invalid", field="gripper")
        g = dict(data.get("gripper", {}))
        key = draw(st.sampled_from(GRIPPER_NUMERIC))
        if how == "bad_value":
            g[key] = v = draw(bad_number)
            data["gripper"] = g
            return c(data, note=f"gripper.{key} = {v!r}", expect="invalid", field=f"gripper.{key}")
        if how == "any_value":
            v = draw(numbers)
            if key == "angle_tol_deg" and "angle-tol-overflow" in OPEN_BUGS:
                assume(isinstance(v, bool) or not (abs(float(v)) > 1e300))
            g[key] = v
            data["gripper"] = g
            return c(data, note=f"gripper.{key} = {v!r}")
        k = "x_" + draw(keys)
        g[k] = v = draw(garbage)
        data["gripper"] = g
        return c(data, note=f"gripper.{k} = {v!r} (unknown key: ignored)", expect="valid", same_as=base.name)
    if kind == "delete_required":
        if base.mesh:
            key = draw(st.sampled_from(sorted(REQUIRED_MESH)))
            want = REQUIRED_MESH[key]
        else:
            key = draw(st.sampled_from(REQUIRED_OUTLINE + (("target_angle",) if "target_angle" in data else
                                                           ("target_edge",))))
            want = "target_angle" if key == "target_edge" else key
        del data[key]
        return c(data, note=f"without {key}", expect="invalid", field=want)
    if kind == "delete_optional":
        present = [k for k in OPTIONAL if k in data and k != "d_A_prime"]
        assume(present)
        key = draw(st.sampled_from(present))
        del data[key]
        return c(data, note=f"without {key}", expect="valid")
    if kind == "extra":
        n = draw(st.integers(1, 4))
        added = {}
        for _ in range(n):
            added["x_" + draw(keys)] = draw(garbage)
        data.update(added)
        return c(data, note=f"extra fields {added!r}", expect="valid", same_as=base.name)
    if kind == "units":
        if draw(st.booleans()):
            v = draw(bad_text)
        else:
            v = draw(texts.filter(lambda s: s not in UNITS))
        data["units"] = v
        return c(data, note=f"units = {v!r}", expect="invalid", field="units")
    if kind == "name":
        if draw(st.booleans()):
            v = draw(bad_text)
            data["name"] = v
            return c(data, note=f"name = {v!r}", expect="invalid", field="name")
        v = draw(st.one_of(texts, st.text(min_size=1, max_size=40)))
        data["name"] = v
        return c(data, note=f"name = {v!r}")
    if kind == "d_A_prime":
        if draw(st.booleans()):
            v = draw(bad_heights)
            data["d_A_prime"] = v
            return c(data, note=f"d_A_prime = {v!r}", expect="invalid", field="d_A_prime")
        v = draw(st.one_of(numbers, st.lists(numbers, max_size=3)))
        data["d_A_prime"] = v
        return c(data, note=f"d_A_prime = {v!r}")
    if kind.startswith("bytes_"):
        raw = bytearray(_doc(data))
        if kind == "bytes_bad_utf8":
            bad = draw(
                st.sampled_from(
                    [
                        b"\xff",
                        b"\xfe",
                        b"\xc3\x28",
                        b"\x80",
                        b"\xed\xa0\x80",
                        b"\xf8\x88\x80\x80",
                        b"\xc0\xaf",
                        b"\xe2\x82",
                        b"\xf4\x90\x80\x80",
                    ]
                )
            )
            at = draw(st.integers(0, len(raw)))
            raw[at:at] = bad
            return c(bytes(raw), note=f"non-UTF-8 bytes {bad!r} at byte {at}", expect="invalid", field="file")
        if kind == "bytes_nul":
            at = draw(st.integers(0, len(raw)))
            raw[at:at] = b"\x00"
            return c(bytes(raw), note=f"a NUL byte at byte {at}", expect="invalid", field="file")
        edits = draw(st.lists(st.tuples(st.sampled_from("xdit"), st.integers(0, 10**6), st.integers(0, 255)),
                              min_size=1, max_size=4))
        for op, pos, byte in edits:
            if not raw:
                break
            pos %= len(raw)
            if op == "x":
                raw[pos] = byte
            elif op == "d":
                del raw[pos]
            elif op == "i":
                raw.insert(pos, byte)
            else:
                del raw[pos:]
        if "utf8-bom" in OPEN_BUGS:
            assume(not bytes(raw).startswith(b"\xef\xbb\xbf"))
        return c(bytes(raw), note=f"byte edits {edits}")

    # ---- outline parts
    if kind == "outline_point":
        pts = copy.deepcopy(data["outline"])
        i = draw(st.integers(0, len(pts) - 1))
        if draw(st.booleans()):
            j = draw(st.integers(0, 1))
            pts[i][j] = v = draw(bad_number_scalar)
            note = f"outline[{i}][{j}] = {v!r}"
        else:
            pts[i] = v = draw(
                st.one_of(
                    scalars,
                    st.lists(finite_floats, min_size=0, max_size=1),
                    st.lists(finite_floats, min_size=3, max_size=4),
                    list_with_a_bad_element(2),
                )
            )
            note = f"outline[{i}] = {v!r}"
        data["outline"] = pts
        return c(data, note=note, expect="invalid", field="outline")
    if kind == "com_value":
        how = draw(st.sampled_from(["bad", "shape", "vertex", "outside", "any"]))
        if how == "bad":
            com = list(data["com"])
            com[draw(st.integers(0, 1))] = v = draw(bad_number_scalar)
            data["com"] = com
            return c(data, note=f"com = {com!r}", expect="invalid", field="com")
        if how == "shape":
            data["com"] = v = draw(st.one_of(bad_table, st.lists(finite_floats, min_size=3, max_size=4),
                                             st.lists(finite_floats, max_size=1)))
            return c(data, note=f"com = {v!r}", expect="invalid", field="com")
        pts = _hull_points(data["outline"])
        if how == "vertex":
            data["com"] = v = pts[draw(st.integers(0, len(pts) - 1))].tolist()
            return c(data, note=f"com on a vertex {v}", expect="invalid", field="com")
        if how == "outside":
            lo, hi = pts.min(0), pts.max(0)
            v = [
                float(hi[0] + (hi[0] - lo[0]) * draw(st.floats(0.01, 10))),
                float(draw(st.floats(lo[1], hi[1]))),
            ]
            data["com"] = v
            return c(data, note=f"com outside the outline {v}", expect="invalid", field="com")
        data["com"] = v = [draw(numbers), draw(numbers)]
        return c(data, note=f"com = {v!r}")
    if kind == "duplicates":
        pts = data["outline"]
        reps = draw(st.lists(st.integers(1, 4), min_size=len(pts), max_size=len(pts)))
        out = [p for p, r in zip(pts, reps, strict=True) for _ in range(r)]
        perm = draw(st.permutations(range(len(out))))
        data["outline"] = [out[k] for k in perm]
        return c(data, note="outline points duplicated and shuffled", expect="valid", same_as=base.name)
    if kind == "interior_points":
        n = draw(st.sampled_from([1, 3, 10, 30, 100, 300, 1000, 5000]))
        seed = draw(st.integers(0, 2**32 - 1))
        rng = np.random.default_rng(seed)
        pts = _hull_points(data["outline"])
        centre = pts.mean(0)
        w = rng.dirichlet(np.ones(len(pts)), size=n)
        inner = centre + (w @ pts - centre) * rng.uniform(0.0, 0.98, size=(n, 1))
        allp = np.vstack([pts, inner])
        allp = allp[rng.permutation(len(allp))]
        data["outline"] = allp.tolist()
        return c(data, note=f"{n} random points inside the outline (seed {seed})", expect="valid",
                 same_as=base.name)
    if kind == "random_points":
        n = draw(st.sampled_from([3, 10, 30, 100, 300, 5000]))
        seed = draw(st.integers(0, 2**32 - 1))
        rng = np.random.default_rng(seed)
        pts = _hull_points(data["outline"])
        lo, hi = pts.min(0), pts.max(0)
        extra = rng.uniform(lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo), size=(n, 2))
        if draw(st.booleans()):
            extra[:, 1] = np.abs(extra[:, 1] - lo[1]) + lo[1]  # keep the resting edge lowest
        data["outline"] = np.vstack([pts, extra]).tolist()
        # thousands of hull vertices make the design search slow (see docs/errors.md): analyze only
        if "length-overflow" in OPEN_BUGS:
            assume(not overflows_in_mm(data))
        return Case(
            {**dict(base.files), "part.toml": _doc(data)},
            "any",
            None,
            f"{base.name}: {n} random points around the outline (seed {seed})",
            design=n <= 10 and sample,
        )
    if kind == "few_points":
        pts = data["outline"]
        how = draw(st.sampled_from(["empty", "one", "two", "same", "collinear"]))
        new = {
            "empty": [],
            "one": pts[:1],
            "two": pts[:2],
            "same": [pts[1]] * draw(st.integers(3, 50)),
            "collinear": [[x, 0.0] for x in draw(st.lists(st.floats(-100, 100), min_size=3, max_size=8))],
        }[how]
        data["outline"] = new
        return c(data, note=f"outline {how}: {new!r}", expect="invalid", field="outline")
    if kind == "scale":
        s = draw(
            st.one_of(
                st.sampled_from(
                    [1e-300, 1e-100, 1e-30, 1e-12, 1e-6, 1e-3, 1e3, 1e6, 1e12, 1e30, 1e100, 1e300, 1e308]
                ),
                st.floats(1e-9, 1e9),
            )
        )
        if "huge-coordinates" in OPEN_BUGS:
            assume(1e-30 <= s <= 1e30)
        data["outline"] = (np.asarray(data["outline"], float) * s).tolist()
        data["com"] = (np.asarray(data["com"], float) * s).tolist()
        for k in ("thickness", "epsilon", "com_uncertainty"):
            if k in data:
                data[k] = data[k] * s
        return c(data, note=f"scaled by {s!r}")
    if kind == "target":
        how = draw(st.sampled_from(["angle", "edge", "bad_edge", "both"]))
        if how == "angle":
            data.pop("target_edge", None)
            data["target_angle"] = v = draw(numbers)
            ok = not isinstance(v, bool) and math.isfinite(float(v))
            return c(data, note=f"target_angle = {v!r}", **({} if ok else {"expect": "invalid",
                                                                             "field": "target_angle"}))
        if how == "edge":
            data.pop("target_angle", None)
            data["target_edge"] = v = draw(st.one_of(st.sampled_from(HOSTILE_INTS), st.integers(-3, 12)))
            return c(data, note=f"target_edge = {v!r}")
        if how == "bad_edge":
            data.pop("target_angle", None)
            data["target_edge"] = v = draw(bad_integer)
            return c(data, note=f"target_edge = {v!r}", expect="invalid", field="target_edge")
        data["target_angle"] = draw(st.floats(-120, 120))
        data["target_edge"] = draw(st.integers(-2, 8))
        return c(
            data, note=f"target_angle = {data['target_angle']!r} and target_edge = {data['target_edge']!r}"
        )

    # ---- mesh parts
    files = dict(base.files)
    mesh_name = data["mesh"]
    if kind == "mesh_path":
        how = draw(st.sampled_from(["missing", "escape", "absolute", "folder", "not_text", "text", "self",
                                    "symlink_out", "long"]))
        if how == "missing":
            v = draw(st.sampled_from(["nothere.stl", "meshes/nothere.obj", "box.STL", "box.stl.bak"]))
        elif how == "escape":
            v = draw(st.sampled_from(["../../etc/passwd", "../box.stl", "meshes/../../box.stl",
                                      "../" * 20 + "etc/shadow", "..", "./../part.toml"]))
        elif how == "absolute":
            v = draw(
                st.sampled_from(["/etc/passwd", "/dev/zero", "/dev/urandom", "/proc/self/mem", "/", "/tmp"])
            )
        elif how == "folder":
            v = draw(st.sampled_from([".", "./", "meshes", "meshes/"]))
            files["meshes/keep.txt"] = b"a folder, not a mesh\n"
        elif how == "not_text":
            v = draw(bad_text)
            data["mesh"] = v
            return c(data, note=f"mesh = {v!r}", expect="invalid", field="mesh", files=files)
        elif how == "self":
            v = draw(st.sampled_from(["part.toml", "./part.toml"]))
        elif how == "symlink_out":
            v = "link.stl"
            files["link.stl"] = ("symlink", "/etc/passwd")
        elif how == "long":
            if "mesh-path-too-long" in OPEN_BUGS:
                v = "a" * 250 + ".stl"
            else:
                v = draw(st.sampled_from(["a" * 300 + ".stl", "d/" * 3000 + "x.stl"]))
        else:
            v = draw(st.text(min_size=1, max_size=30))
            if "mesh-path-nul" in OPEN_BUGS:
                assume("\0" not in v)
            assume(posixpath.normpath(v) not in files and v.strip())
        data["mesh"] = v
        return c(data, note=f"mesh = {v!r}", expect="invalid", field="mesh", files=files)
    if kind == "mesh_file":
        good = files[mesh_name]
        how = draw(st.sampled_from(["random", "truncated", "empty", "header", "renamed", "text_noise"]))
        if how == "random":
            blob = draw(st.binary(max_size=2000))
        elif how == "truncated":
            # cut into the last record, not just its trailing newline (a text mesh without its final "\n" is
            # valid)
            blob = good[:draw(st.integers(0, max(0, len(good.rstrip()) - 2)))]
        elif how == "empty":
            blob = b""
        elif how == "header":
            blob = draw(
                st.sampled_from(
                    [
                        b"\0" * 80 + (2**32 - 1).to_bytes(4, "little") + b"\0" * 50,
                        b"ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float "
                        b"y\nproperty float z\nelement face 1\nproperty list uchar int "
                        b"vertex_indices\nend_header\n0 0 0\n",
                        b"ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float "
                        b"x\nend_header\n",
                        b"OFF\n999999999 999999999 0\n0 0 0\n",
                        b"solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 nan 0\nvertex "
                        b"1e400 1 0\nendloop\nendfacet\nendsolid\n",
                        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999\n",
                        b"glTF\x02\x00\x00\x00\x00\xca\x9a\x3b" + b"\x00" * 40,
                        b"PK\x03\x04" + b"\x00" * 60,
                    ]
                )
            )
        elif how == "renamed":
            blob = draw(st.binary(max_size=500))
            ext = draw(
                st.sampled_from(
                    [
                        "obj",
                        "ply",
                        "off",
                        "glb",
                        "gltf",
                        "3mf",
                        "dae",
                        "xyz",
                        "step",
                        "zip",
                        "gz",
                        "json",
                        "svg",
                        "dxf",
                        "txt",
                        "",
                    ]
                )
            )
            del files[mesh_name]
            mesh_name = data["mesh"] = "garbage" + (f".{ext}" if ext else "")
        else:
            raw = bytearray(good)
            for _ in range(draw(st.integers(1, 20))):
                raw[draw(st.integers(0, len(raw) - 1))] = draw(st.integers(0, 255))
            blob = bytes(raw)
            files[mesh_name] = blob
            return c(data, note=f"{mesh_name} with random bytes changed", files=files)
        files[mesh_name] = blob
        return c(data, note=f"{mesh_name}: {how} ({len(blob)} bytes)", expect="invalid", field="mesh",
                 files=files)
    if kind == "mesh_geometry":
        import trimesh

        seed = draw(st.integers(0, 2**32 - 1))
        rng = np.random.default_rng(seed)
        how = draw(st.sampled_from(["hull", "flat", "scaled", "nan", "duplicated"]))
        if how == "hull":
            pts = rng.normal(size=(draw(st.integers(4, 60)), 3)) * rng.uniform(1, 50, size=3)
        elif how == "flat":
            pts = rng.normal(size=(20, 3)) * np.array([10.0, 10.0, draw(st.sampled_from([0.0, 1e-12, 1e-7]))])
        elif how == "scaled":
            s = draw(st.sampled_from([1e-9, 1e-6, 1e-3, 1e3, 1e6, 1e9]))
            pts = trimesh.creation.box((30.0, 20.0, 10.0)).vertices * s
        elif how == "nan":
            pts = rng.normal(size=(12, 3)) * 10
            pts[rng.integers(0, 12)] = draw(st.sampled_from([np.nan, np.inf]))
        else:
            pts = np.repeat(rng.normal(size=(10, 3)) * 10, 3, axis=0)
        finite = pts[np.all(np.isfinite(pts), axis=1)]
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                hull = trimesh.convex.convex_hull(finite)
                blob = _stl_bytes(hull) if len(hull.faces) else b""
        except Exception:  # qhull refuses flat input: an empty file
            blob = b""
        if how == "nan" and len(blob) > 84:
            arr = bytearray(blob)
            arr[84 + 12:84 + 16] = np.float32(np.nan).tobytes()  # first vertex of the first triangle
            blob = bytes(arr)
        files[mesh_name] = blob
        data["use_hull"] = draw(st.booleans())
        data["toppling_edge"] = draw(st.integers(0, 3))
        data.pop("initial_pose", None)
        return c(data, note=f"{mesh_name} replaced: {how} (seed {seed}, use_hull={data['use_hull']})",
                 files=files)
    if kind == "mesh_field":
        key = draw(st.sampled_from(["initial_pose", "toppling_edge", "target_pose", "use_hull"]))
        if draw(st.booleans()):
            v = draw(bad_integer) if key != "use_hull" else draw(st.one_of(numbers, texts, st.lists(garbage,
                                                                                                       max_size=2)))
            data[key] = v
            if key == "target_pose":  # beside toppling_edge: "give exactly one of them"
                return c(data, note=f"{key} = {v!r}", expect="invalid", field="target_pose")
            return c(data, note=f"{key} = {v!r}", expect="invalid", field=key)
        v = draw(st.one_of(st.sampled_from(HOSTILE_INTS), st.integers(-2, 12)))
        if key == "target_pose":
            data.pop("toppling_edge")
        if key == "use_hull":
            v = bool(v % 2)
        data[key] = v
        return c(data, note=f"{key} = {v!r}")
    if kind == "mesh_com":
        data.pop("density", None)
        if draw(st.booleans()):
            v = draw(st.one_of(bad_table, st.lists(finite_floats, max_size=2), list_with_a_bad_element(3),
                               st.lists(finite_floats, min_size=4, max_size=5)))
            data["com"] = v
            return c(data, note=f"com = {v!r}", expect="invalid", field="com")
        data["com"] = v = [draw(numbers) for _ in range(3)]
        return c(data, note=f"com = {v!r}")
    raise AssertionError(kind)  # pragma: no cover


@st.composite
def random_outline_part(draw):
    """A random valid outline part: the resting edge (0, 0)-(w, 0) and 1-5 points above it."""
    w = draw(st.floats(0.5, 100))
    h = draw(st.floats(0.5, 100))
    n = draw(st.integers(1, 5))
    # points at least 1 % of the width above the resting edge: slivers thinner than that are a documented
    # limit (a 10,000-case run found a 9.5 x 0.009 sliver whose interior COM was rejected; see the closing
    # note)
    pts = [[0.0, 0.0], [w, 0.0]] + [
        [draw(st.floats(0, w)), draw(st.floats(max(0.01 * h, 0.01 * w), max(h, 0.01 * w)))] for _ in range(n)
    ]
    # no sub-tolerance offsets from a vertical side while that bug is open
    if "hull-vertical-noise" in OPEN_BUGS:
        q = 1e-6 * max(w, h)
        pts = [[round(x / q) * q, round(z / q) * q] for x, z in pts]
    arr = np.asarray(pts)
    from scipy.spatial import ConvexHull

    try:
        hull = arr[ConvexHull(arr).vertices]
    except Exception:
        assume(False)
    com = hull.mean(0)
    data = {"units": draw(st.sampled_from(UNITS)), "thickness": draw(st.floats(0.1, 50)), "outline": pts,
            "com": com.tolist(), "mu_table": draw(st.floats(0, 1)), "mu_tip": draw(st.floats(0, 1)),
            "target_angle": draw(st.one_of(st.floats(1, 170), st.floats(-170, -1)))}
    if draw(st.booleans()):
        data["epsilon"] = draw(st.floats(0, 0.1 * min(w, h)))
    return Case({"part.toml": _doc(data)}, "valid", None, "random valid outline part")


@st.composite
def whole_garbage(draw):
    if draw(st.booleans()):
        blob = draw(st.binary(max_size=300))
        return Case({"part.toml": blob}, "any", None, "random bytes")
    data = draw(
        st.dictionaries(
            st.one_of(keys, st.sampled_from(sorted(LEVER) + ["mesh", "density"])), garbage, max_size=8
        )
    )
    if "length-overflow" in OPEN_BUGS:
        assume(not overflows_in_mm(data))
    if "mesh" in data and "mesh-path-nul" in OPEN_BUGS:
        assume("\0" not in str(data["mesh"]))
    if "mesh" in data and "mesh-path-too-long" in OPEN_BUGS:
        assume(len(str(data["mesh"])) < 200)
    return Case({"part.toml": _doc(data)}, "any", None, "a random table")


def cases():
    """The fuzz strategy: mostly mutated bases, some random valid parts and whole-document garbage."""
    mutations = [mutated(b) for b in bases().values()]
    return st.one_of(*mutations, random_outline_part(), whole_garbage())


# ------------------------------------------------------------------------------------------------------------
# writing a case and checking the contract on it

def write_case(case: Case, folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for rel, blob in case.files.items():
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(blob, tuple) and blob[0] == "symlink":
            os.symlink(blob[1], path)
        else:
            path.write_bytes(blob)
    return folder / "part.toml"


def run_cli(argv) -> tuple[int, str, str, list]:
    """`jawgen ARGV` in-process: (exit code, stdout, stderr, warnings raised). Any exception is a failure."""
    from jawgen import cli

    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        warnings.simplefilter("always")
        try:
            rc = cli.main([str(a) for a in argv])
        except SystemExit as exc:  # argparse usage errors exit; the part file must never cause one
            rc = exc.code
    return rc, out.getvalue(), err.getvalue(), [f"{w.category.__name__}: {w.message}" for w in caught]


def _strict_json(text: str):
    def bad(const):
        raise AssertionError(f"non-finite number {const} in JSON output")
    return json.loads(text, parse_constant=bad)


def _check_error_line(err: str, what: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, f"{what}: expected exactly one error line on stderr, got:\n{err}"
    assert "Traceback" not in err, f"{what}: traceback on stderr:\n{err}"
    m = re.match(r"^jawgen: error: ([^:]+): (.+)$", lines[0])
    assert m, f"{what}: the error line does not read 'jawgen: error: FIELD: message':\n{lines[0]}"
    assert FIELD_RE.match(m.group(1)), f"{what}: {m.group(1)!r} is not a part-file field:\n{lines[0]}"
    return m.group(1)


@lru_cache(maxsize=None)
def base_analysis(name: str) -> str:
    """`jawgen analyze --json` of a base part, without the fields a mutation may change."""
    import tempfile

    base = bases()[name]
    with tempfile.TemporaryDirectory() as tmp:
        path = write_case(Case({**dict(base.files), "part.toml": _doc(base.data)}), Path(tmp))
        rc, out, err, _ = run_cli(["analyze", path, "--json"])
        assert rc in (0, 1), f"base part {name} does not analyse: {rc} {err}"
    return _comparable(out)


def _comparable(out: str) -> str:
    doc = _strict_json(out)
    doc.pop("part", None)
    doc.pop("dropped_points", None)
    return json.dumps(doc, sort_keys=True)


def check_case(case: Case, folder: Path, *, design: bool = True, design_sample: bool = True,
               stats: dict | None = None) -> str:
    """Write `case` into `folder` and check the contract on it (see the module docstring).

    `design_sample` False skips the `jawgen design` run (the fuzz runs design on a sample: a design search
    takes ~0.2-2 s, everything else ~20 ms).  Returns the outcome ("invalid", "valid:0", "valid:1",
    "valid:2"); raises AssertionError with the case's note."""
    import jawgen

    part_file = write_case(case, folder)
    note = case.note

    # (a) the loader, in-process
    error = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            jawgen.load_part(part_file)
        except jawgen.PartError as exc:
            error = exc
        except Exception as exc:  # noqa: BLE001 - the point of the test
            raise AssertionError(f"{note}: load_part raised {type(exc).__name__}: {exc} (only PartError may "
                                 f"escape)") from exc
    if error is not None:
        msg = str(error)
        assert FIELD_RE.match(error.field), (
            f"{note}: PartError names {error.field!r}, not a part-file field: {msg}"
        )
        assert msg.startswith(error.field + ": ") and len(msg) > len(error.field) + 3, (
            f"{note}: bad message {msg!r}"
        )
        assert "\n" not in msg, f"{note}: the message spans several lines: {msg!r}"
        assert case.expect != "valid", f"{note}: a valid part was rejected: {msg}"
        if case.field is not None:
            assert names_field(error.field, case.field), \
                f"{note}: the error names {error.field!r}, but the bad field is {case.field!r}: {msg}"
        if "huge-coordinates" not in OPEN_BUGS:
            assert not caught, (
                f"{note}: bad input gave warnings besides the error: {[str(w.message) for w in caught]}"
            )
    else:
        assert case.expect != "invalid", (
            f"{note}: bad input was accepted (expected an error naming {case.field!r})"
        )

    # (b) the CLI, in-process: analyze
    rc, out, err, warns = run_cli(["analyze", part_file, "--json"])
    assert rc in (0, 1, 2), f"{note}: `jawgen analyze` exit code {rc!r}:\n{err}"
    if error is not None:
        assert rc == 2, f"{note}: the loader rejects the part, but analyze returned {rc}"
        assert err.strip() == f"jawgen: error: {error}", (
            f"{note}: analyze stderr is not the loader's message:\n{err}"
        )
        assert out == "", f"{note}: analyze printed to stdout on bad input: {out[:300]!r}"
    elif rc == 2:
        _check_error_line(err, f"{note}: analyze")
        assert out == ""
    else:
        doc = _strict_json(out)
        assert doc["feasible"] is (rc == 0), f"{note}: analyze exit {rc} but feasible = {doc['feasible']}"
        assert "Traceback" not in err and "internal error" not in err, f"{note}: {err}"
        if case.same_as is not None:
            assert _comparable(out) == base_analysis(case.same_as), \
                f"{note}: the analysis differs from the unchanged part's {case.same_as!r}"

    # (b) the CLI, in-process: design
    if design and design_sample and (error is not None or case.design):
        dest = folder / "out"
        rc2, out2, err2, warns2 = run_cli(
            ["design", part_file, "-o", dest, "--no-report", "--jaws", "none", "-q"]
        )
        assert rc2 in (0, 1, 2), f"{note}: `jawgen design` exit code {rc2!r}:\n{err2}"
        assert "Traceback" not in err2, f"{note}: traceback:\n{err2}"
        if error is not None:
            assert rc2 == 2, f"{note}: the loader rejects the part, but design returned {rc2}"
            assert err2.strip() == f"jawgen: error: {error}", f"{note}: design stderr:\n{err2}"
            assert not dest.exists(), f"{note}: design wrote {dest} for a part it rejected"
        elif rc2 == 2:
            _check_error_line(err2, f"{note}: design")
            assert not dest.exists(), f"{note}: design wrote {dest} although it rejected the part"
        else:
            doc = _strict_json((dest / "design.json").read_text(encoding="utf-8"))
            assert doc["feasible"] is (rc2 == 0), (
                f"{note}: design exit {rc2} but feasible = {doc['feasible']}"
            )
            if rc2 == 1:
                assert doc["reasons"] and all(isinstance(r, str) and r for r in doc["reasons"]), \
                    f"{note}: an infeasible design without reasons: {doc['reasons']!r}"
        left = sorted(p.name for p in folder.iterdir() if p.name.startswith(".out."))
        assert not left, f"{note}: design left temporary folders behind: {left}"
        shutil.rmtree(dest, ignore_errors=True)
        if stats is not None:
            stats["design"] = stats.get("design", 0) + 1
    outcome = "invalid" if error is not None else f"valid:{rc}"
    if stats is not None:
        stats[outcome] = stats.get(outcome, 0) + 1
    return outcome
