"""The part model: part files, units, validation and the canonical planar geometry.

A part is a convex prism seen along its extrusion axis Y: an outline in the XZ plane, a centre of mass, a
thickness, friction coefficients and the target rotation.  Everything a user writes is in the part's own
`units`; the mechanics work in millimetres and radians on `Part.geometry`, the canonical frame of the paper
(Section 3, Figure 3):

* vertices counter-clockwise, v1 = (0, 0) the pivot C (left end of the resting edge), v2 on +X so e1 = v1→v2
lies on
  the table; edge k runs from vertex k to vertex k+1;
* the part topples counter-clockwise (to the left).  A part whose target is clockwise (`target_angle < 0`) is
mirrored
  in X first, solved, and its results are mirrored back (`Geometry.to_file_frame`).

Errors are `PartError` (jawgen.errors, importable from here too), a `ValueError` that names the offending
field and says how to fix it.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path

import numpy as np

from . import mesh
from .constants import tol as TOL
from .errors import UNITS_MM, PartError

__all__ = ["PartError", "PartWarning", "Gripper", "Part", "Geometry", "load_part", "part_from_dict",
           "UNITS_MM", "edge_directions",
           "shipped_parts", "part_file"]


def edge_directions(vertices) -> np.ndarray:
    """ψ_k (n,) rad in [0, 2π): the direction of edge k = v_k → v_(k+1) of the outline vertices (n, 2) at
    θ = 0 (the landing angles of Section 3 follow from them: edge k lands at θ = (−ψ_k) mod 2π;
    `mechanics.radius` re-exports this function)."""
    d = np.roll(vertices, -1, axis=0) - vertices
    return np.mod(np.arctan2(d[:, 1], d[:, 0]), 2.0 * np.pi)

@dataclass(frozen=True)
class PartWarning:
    """A part-file key jawgen does not know (a likely typo): `field` names it ("gripper.tip_radus"), `message`
    says what is done with it and the closest known key.  Returned by the loader (`Part.warnings`), never
    printed by it."""

    field: str
    message: str
    suggestion: str | None = None

    def __str__(self) -> str:
        return f"{self.field}: {self.message}"


#: Keys that are never warned about: an `[extra]` table and `x_`-prefixed keys are other tools' (passed
#: through).
EXTRA_TABLE, EXTRA_PREFIX = "extra", "x_"


def unknown_key_warnings(table: dict, known, prefix: str = "") -> tuple:
    """A PartWarning for every key of `table` that is not in `known` (nor `extra`, nor `x_...`), naming the
    closest known key (difflib's ratio >= 0.6) when one is close; `prefix` ("gripper.") qualifies the field
    names."""
    known = sorted(known)
    out = []
    for key in table:
        if key in known or key == EXTRA_TABLE or str(key).startswith(EXTRA_PREFIX):
            continue
        close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
        hint = f"did you mean {close[0]}?" if close else "no known key is close."
        out.append(PartWarning(f"{prefix}{key}", f"unknown key, ignored: {hint} (fields for other tools go "
                                                 f"in an [extra] table or get an x_ prefix)",
                               f"{prefix}{close[0]}" if close else None))
    return tuple(out)


def _number(value, name: str, *, positive=False, nonneg=False, allow_none=False) -> float | None:
    """A finite real number (not a bool, not a string), or a PartError naming `name`."""
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise PartError(name, f"must be a number, got {type(value).__name__} {value!r}; write it without "
                              "quotes")
    value = float(value)
    if not math.isfinite(value):
        raise PartError(name, f"must be finite, got {value}")
    if positive and value <= 0:
        raise PartError(name, f"must be > 0, got {value}")
    if nonneg and value < 0:
        raise PartError(name, f"must be >= 0, got {value}")
    return value


def _friction(value, name: str) -> tuple[float, float]:
    """A friction coefficient as a (low, high) range: a number gives (µ, µ)."""
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise PartError(name, f"a range must be [low, high], got {len(value)} values")
        low, high = (_number(v, name) for v in value)
    else:
        low = high = _number(value, name)
    if low < 0 or high < 0:
        raise PartError(name, f"friction coefficients must be >= 0, got {value!r}")
    if low > high:
        raise PartError(name, f"range [low, high] has low > high: {value!r}; swap them")
    if high > 10:
        raise PartError(name, f"friction coefficient {high} is implausibly large (> 10); check the value")
    return (low, high)


def _points(value, name: str, dim: int = 2) -> np.ndarray:
    if not isinstance(value, (list, tuple, np.ndarray)):
        raise PartError(name, f"must be a list of [x, z] points, got {type(value).__name__}")
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, (list, tuple, np.ndarray)) or len(row) != dim:
            raise PartError(name, f"point {i + 1} must be a list of {dim} numbers, got {row!r}")
        rows.append([_number(c, f"{name}[{i + 1}]") for c in row])
    return np.asarray(rows, dtype=float).reshape(-1, dim)


# ---- the finger interface of a real gripper (issue 21) -----------------------------------------------------

#: ISO metric coarse threads jawgen machines: (clearance hole, ISO 273 medium; counterbore diameter and depth
#: for an ISO 4762 socket-head cap screw, DIN 974-1 series 1, depth = head height + 0.3..0.6; tap drill, ISO
#: 2306), mm.
THREADS = {"M3": (3.4, 6.5, 3.3, 2.5), "M4": (4.5, 8.0, 4.4, 3.3), "M5": (5.5, 10.0, 5.4, 4.2),
           "M6": (6.6, 11.0, 6.5, 5.0), "M8": (9.0, 15.0, 8.6, 6.8)}
#: How a screw holds the finger: from the finger side through a counterbored clearance hole, or from the
#: gripper side into a thread tapped in the finger.
SCREW_KINDS = ("counterbored", "tapped")
#: g/cm³, the named jaw materials' densities (`jaw_density`; `[gripper] material_density` overrides them)
MATERIAL_DENSITY = {"steel": 7.85, "aluminium-6061-t6": 2.70}


@dataclass(frozen=True)
class InterfaceHole:
    """One hole of a finger interface, in millimetres in the mounting-face frame (see `Interface`).

    kind: "counterbored" or "tapped" (a screw, `thread` M3..M8) or "pin" (a dowel/centring pin hole, `fit`
    e.g. "H7").  diameter: the hole as machined (clearance hole, tap drill or pin diameter); cbore_diameter
    and
    cbore_depth: the counterbore of a counterbored screw (0 otherwise); depth: a blind hole's depth from the
    mounting face (None: through the finger).  name: "screw 2", "pin 1" (what messages and the drawing call
    it)."""

    name: str
    kind: str
    u: float
    v: float
    diameter: float
    thread: str = ""
    fit: str = ""
    depth: float | None = None
    cbore_diameter: float = 0.0
    cbore_depth: float = 0.0

    @property
    def outer_radius(self) -> float:
        """The largest radius the hole cuts (counterbore, else thread major diameter, else the hole), mm."""
        major = float(self.thread[1:]) if self.thread else 0.0
        return max(self.diameter, self.cbore_diameter, major) / 2

    def label(self, scale: float = 1.0) -> str:
        """A drawing's callout: "screw 1: M5 counterbored Ø10 x 5.4", "pin 1: Ø4 H7 x 6" (lengths in units of
        `scale` mm)."""
        f = lambda v: f"{v / scale:.4g}"  # noqa: E731
        deep = "thru" if self.depth is None else f"x {f(self.depth)} deep"
        if self.kind == "pin":
            return f"{self.name}: Ø{f(self.diameter)} {self.fit} {deep}".replace("  ", " ")
        if self.kind == "tapped":
            return f"{self.name}: {self.thread} tapped {deep} (drill Ø{f(self.diameter)})"
        return (f"{self.name}: {self.thread} counterbored, Ø{f(self.diameter)} thru, cbore "
                f"Ø{f(self.cbore_diameter)} x {f(self.cbore_depth)}")


@dataclass(frozen=True)
class Interface:
    """A gripper's finger interface, millimetres (part files give it in the part's units).

    The mounting face is the finger's +Y face, where it lies against the gripper's jaw; the face's frame has
    its origin at the face's top back corner (the corner farthest from the part, at the top), u along the face
    towards the part (the closing direction) and v downwards; the face is `length` along u and `height` along
    v.  Every hole lies inside the face with `wall_min` around it (checked by `Gripper`).  `top`: the face's
    top edge above the table (the jaw's height on the gripper, from the datasheet or the set-up) or None (the
    face sits just above everything the part sweeps).  key_width, key_depth, key_v: an optional centring-key
    groove in the mounting face, along u across the whole face, `key_width` wide and `key_depth` deep into the
    finger, centred at v = key_v (0
    width: none).  source: the interface file it came from (None: inline)."""

    length: float
    height: float
    holes: tuple = ()
    top: float | None = None
    source: str | None = None
    key_width: float = 0.0
    key_depth: float = 0.0
    key_v: float = 0.0

    @property
    def screws(self) -> tuple:
        return tuple(h for h in self.holes if h.kind != "pin")

    @property
    def pins(self) -> tuple:
        return tuple(h for h in self.holes if h.kind == "pin")


_INTERFACE_KEYS = frozenset({"length", "height", "screws", "pins", "top", "key_width", "key_depth", "key_v",
                             "units", "description", "source",
                             "file"})
_SCREW_KEYS = frozenset({"at", "thread", "kind", "depth"})
_PIN_KEYS = frozenset({"at", "diameter", "fit", "depth"})


def _interface_holes(table: dict, name: str, scale: float) -> tuple:
    """The screw and pin holes of an interface table as InterfaceHoles (mm), each field named on error."""
    holes = []
    for group, keys in (("screws", _SCREW_KEYS), ("pins", _PIN_KEYS)):
        rows = table.get(group, [])
        if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
            raise PartError(f"{name}.{group}", f"must be an array of tables ([[{name}.{group}]] with at = "
                                               "[u, v])")
        for i, row in enumerate(rows, 1):
            where = f"{name}.{group}[{i}]"
            extra = sorted(set(row) - keys)
            if extra:
                raise PartError(f"{where}.{extra[0]}", f"unknown key; a {group[:-1]} has "
                                                       f"{', '.join(sorted(keys))}")
            if "at" not in row:
                raise PartError(f"{where}.at", "missing: the hole's position [u, v] on the mounting face")
            u, v = (float(c) * scale for c in _points([row["at"]], f"{where}.at")[0])
            depth = _number(row.get("depth"), f"{where}.depth", positive=True, allow_none=True)
            depth = None if depth is None else depth * scale
            if group == "pins":
                if "diameter" not in row:
                    raise PartError(f"{where}.diameter", "missing: the pin's diameter")
                dia = _number(row["diameter"], f"{where}.diameter", positive=True) * scale
                fit = row.get("fit", "H7")
                if not isinstance(fit, str) or not fit.strip() or len(fit) > 8:
                    raise PartError(f"{where}.fit", f"must be an ISO fit such as \"H7\", got {fit!r}")
                holes.append(InterfaceHole(f"pin {i}", "pin", u, v, dia, fit=fit.strip(), depth=depth))
                continue
            thread = row.get("thread")
            if not isinstance(thread, str) or thread not in THREADS:
                raise PartError(f"{where}.thread", f"must be one of {', '.join(THREADS)}, got {thread!r}")
            kind = row.get("kind", "counterbored")
            if not isinstance(kind, str) or kind not in SCREW_KINDS:
                raise PartError(f"{where}.kind", f"must be one of {', '.join(SCREW_KINDS)}, got {kind!r}")
            clear, cb_dia, cb_depth, drill = THREADS[thread]
            if kind == "tapped":
                if depth is None:
                    raise PartError(f"{where}.depth", "missing: a tapped hole needs its thread depth (e.g. "
                                                      "1.5 x the screw diameter)")
                holes.append(InterfaceHole(f"screw {i}", kind, u, v, drill, thread=thread, depth=depth))
            else:
                cbd = cb_depth if depth is None else depth
                holes.append(InterfaceHole(f"screw {i}", kind, u, v, clear, thread=thread,
                                           cbore_diameter=cb_dia,
                                           cbore_depth=cbd))
    return tuple(holes)


def interface_from_table(table, scale: float, *, name: str = "gripper.interface",
                         source: str | None = None) -> Interface:
    """An Interface from a part file's `[gripper.interface]` table (lengths in part units, `scale` mm per
    unit). Raises PartError naming the field; the holes' fit on the face is checked by
    `validate_interface`."""
    if not isinstance(table, dict):
        raise PartError(name, "must be a table ([gripper.interface]) or the path of an interface file")
    extra = sorted(k for k in set(table) - _INTERFACE_KEYS if not str(k).startswith(EXTRA_PREFIX))
    if extra:
        close = difflib.get_close_matches(extra[0], sorted(_INTERFACE_KEYS), n=1, cutoff=0.6)
        known = ", ".join(sorted(_INTERFACE_KEYS))
        raise PartError(f"{name}.{extra[0]}", "unknown key" + (f"; did you mean {close[0]}?" if close else
                                                              f"; an interface has {known}"))
    if "units" in table:  # an interface file may give its own units (one file serves parts in any units)
        if not isinstance(table["units"], str) or table["units"] not in UNITS_MM:
            raise PartError(f"{name}.units", f"unknown unit {table['units']!r}; use one of "
                                             f"{', '.join(UNITS_MM)}")
        scale = UNITS_MM[table["units"]]
    if isinstance(table.get("file"), str):
        name, source = f"{name} ({table['file']})", table["file"]
    for key in ("length", "height"):
        if key not in table:
            along = "u, towards the part" if key == "length" else "v, downwards"
            raise PartError(f"{name}.{key}", f"missing: the mounting face's {key} (along {along})")
    top = _number(table.get("top"), f"{name}.top", positive=True, allow_none=True)
    return Interface(
        length=_number(table["length"], f"{name}.length", positive=True) * scale,
        height=_number(table["height"], f"{name}.height", positive=True) * scale,
        holes=_interface_holes(table, name, scale), top=None if top is None else top * scale, source=source,
        **{k: _number(table.get(k, 0.0), f"{name}.{k}", nonneg=True) * scale
           for k in ("key_width", "key_depth", "key_v")})


def interface_to_table(face: Interface, scale: float) -> dict:
    """The `[gripper.interface]` table of an Interface, lengths in units of `scale` mm (what design.json
    keeps)."""
    r = lambda v: float(round(v / scale, 12))  # noqa: E731
    table = {"length": r(face.length), "height": r(face.height), "screws": [], "pins": []}
    if face.top is not None:
        table["top"] = r(face.top)
    if face.key_width > 0:
        table.update(key_width=r(face.key_width), key_depth=r(face.key_depth), key_v=r(face.key_v))
    for h in face.holes:
        row = {"at": [r(h.u), r(h.v)]}
        if h.kind == "pin":
            row.update(diameter=r(h.diameter), fit=h.fit)
        else:
            row.update(thread=h.thread, kind=h.kind)
        depth = h.cbore_depth if h.kind == "counterbored" else h.depth
        if depth is not None:
            row["depth"] = r(depth)
        table["pins" if h.kind == "pin" else "screws"].append(row)
    if face.source:
        table["source"] = face.source
    return table


def validate_interface(face: Interface, wall: float, name: str = "gripper.interface") -> None:
    """Every hole inside the mounting face with `wall` (mm) of material around it, no two holes closer than
    `wall`, no hole wider than the face; a key groove inside the face, with a depth.  PartError names the
    field."""
    if face.key_width > 0:
        if not (face.key_width / 2 <= face.key_v <= face.height - face.key_width / 2):
            raise PartError(f"{name}.key_v", f"the key groove ({face.key_width:.4g} mm wide at v = "
                                             f"{face.key_v:.4g} mm) leaves the mounting face (height "
                                             f"{face.height:.4g} mm)")
        if face.key_depth <= 0:
            raise PartError(f"{name}.key_depth", "a key groove needs its depth (> 0) into the finger")
    for i, h in enumerate(face.holes):
        group, k = ("pins", i - len(face.screws) + 1) if h.kind == "pin" else ("screws", i + 1)
        where = f"{name}.{group}[{k}]"
        r = h.outer_radius
        if 2 * r + 2 * wall > min(face.length, face.height):
            raise PartError(f"{where}.diameter" if h.kind == "pin" else f"{where}.thread",
                            f"{h.name} (Ø{2 * r:.4g} mm with {wall:.4g} mm wall) is larger than the mounting "
                            f"face ({face.length:.4g} x {face.height:.4g} mm); check the size or the face")
        if not (r + wall <= h.u <= face.length - r - wall and r + wall <= h.v <= face.height - r - wall):
            raise PartError(f"{where}.at", f"{h.name} at [u, v] = [{h.u:.4g}, {h.v:.4g}] mm with radius "
                                           f"{r:.4g} mm leaves less than the {wall:.4g} mm wall inside the "
                                           f"mounting face [0, {face.length:.4g}] x [0, {face.height:.4g}] "
                                           "mm; move it inside")
        for other in face.holes[:i]:
            gap = math.hypot(h.u - other.u, h.v - other.v) - r - other.outer_radius
            if gap < wall:
                raise PartError(f"{where}.at", f"{h.name} overlaps {other.name} (they are {gap:.4g} mm "
                                               f"apart, the wall minimum is {wall:.4g} mm); move one of them")


def read_interface_file(path, base: Path | None) -> dict:
    """The table of an interface file (TOML: the keys of [gripper.interface], lengths in its own `units` or
    else the part's) that a part file names with `interface = "FILE"`, path relative to the part file; "file"
    records the path as written."""
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        import tomli as tomllib
    name = "gripper.interface"
    if not isinstance(path, str) or not path.strip() or "\0" in path:
        raise PartError(name, f"must be a table or an interface file's path, got {path!r}")
    file = Path(path) if Path(path).is_absolute() or base is None else Path(base) / path
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8-sig"))
    except OSError as exc:
        raise PartError(name, f"cannot read the interface file {file} ({exc.strerror or exc}); check the "
                              f"path (relative to the part file)") from exc
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise PartError(name, f"{file} is not a valid TOML interface file: {exc}") from exc
    data["file"] = path
    return data


def jaw_density(gripper: "Gripper") -> float:
    """The finger material's density, g/cm³: `gripper.material_density` when given, else the named material's
    (MATERIAL_DENSITY; a "custom" material with a mass limit must give material_density, `Gripper`)."""
    if gripper.material_density is not None:
        return float(gripper.material_density)
    return MATERIAL_DENSITY[gripper.material]


#: `[gripper] drive`: both jaws at one speed (most parallel grippers), the left or the right jaw still (a
#: vise, a one-sided gripper), or any split of the closing speed (a gripper nobody knows); docs/mechanics.md
#: §4
DRIVES = ("symmetric", "left-fixed", "right-fixed", "any")


def canonical_drive(drive: str, mirrored: bool) -> str:
    """The drive in the canonical frame: a clockwise target is solved on the part mirrored in X, where the
    part file's left jaw is the right one."""
    swap = {"left-fixed": "right-fixed", "right-fixed": "left-fixed"}
    return swap.get(drive, drive) if mirrored else drive


@dataclass(frozen=True)
class Gripper:
    """Gripper and machining parameters, in millimetres (angles in radians, force in newtons).

    Part files give the lengths in the part's units; `Gripper.from_dict` converts.  Defaults suit a small
    pneumatic parallel gripper (M3 finger mounting) and a 1 mm end mill.
    """

    tip_radius: float = 1.0
    clearance: float = 0.3
    tool_radius: float = 0.5
    table_gap: float = 0.5
    stroke: float | None = None
    grip_force: float = 20.0
    wall_min: float = 1.0
    finger_margin: float = 1.0
    mount_bolt: float = 3.4
    mount_cbore_dia: float = 6.5
    mount_cbore_depth: float = 3.3
    mount_spacing: float = 12.0
    mount_base_thickness: float = 8.0
    angle_tol: float = math.radians(0.5)
    close_speed: float = 5.0
    interface: Interface | None = None
    max_finger_length: float | None = None
    max_finger_mass: float | None = None
    guide_offset: float | None = None
    max_moment: float | None = None
    drive: str = "symmetric"
    #: the jaws' material (MATERIALS names one; "custom" takes youngs_modulus and yield_strength), for the
    #: teeth's strength checks; youngs_modulus in GPa and yield_strength in MPa override the named material's
    material: str = "steel"
    youngs_modulus: float | None = None
    yield_strength: float | None = None
    #: g/cm³, overrides the named material's density (MATERIAL_DENSITY) for the finger-mass limit
    material_density: float | None = None

    #: named jaw materials: (Young's modulus GPa, yield strength MPa)
    MATERIALS = {"steel": (210.0, 355.0), "aluminium-6061-t6": (69.0, 276.0)}

    @property
    def elastic(self) -> tuple:
        """(E, yield), both in MPa (N/mm²), of the jaws' material: the named material's, overridden by
        youngs_modulus (GPa) and yield_strength (MPa) when given."""
        e, y = self.MATERIALS.get(self.material, (None, None))
        e = self.youngs_modulus if self.youngs_modulus is not None else e
        y = self.yield_strength if self.yield_strength is not None else y
        return 1000.0 * float(e), float(y)

    #: datasheet limits that are absent (None) unless the part file gives them; max_finger_mass in kg,
    #: max_moment in N·m, the others lengths
    LIMITS = ("stroke", "max_finger_length", "max_finger_mass", "guide_offset", "max_moment")

    def __post_init__(self):
        if self.drive not in DRIVES:
            raise PartError("gripper.drive", f"must be one of {', '.join(map(repr, DRIVES))}, got "
                                             f"{self.drive!r}")
        # every field a finite number (the limits may be None); tool, wall, mount sizes and limits strictly
        # positive
        positive = ("tool_radius", "wall_min", "mount_bolt", "mount_cbore_dia", "mount_spacing",
                    "mount_base_thickness", "mount_cbore_depth",
                    "close_speed") + self.LIMITS[:2] + self.LIMITS[3:]
        positive += ("max_finger_mass", "material_density")
        self._check_material()
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "interface":
                if value is not None and not isinstance(value, Interface):
                    raise PartError("gripper.interface", "must be a table ([gripper.interface]) or a file "
                                                         "path")
                if value is not None:
                    validate_interface(value, self.wall_min)
                continue
            if f.name in ("material", "drive") or (f.name in self.LIMITS + ("youngs_modulus",
                                                                            "yield_strength",
                                                                            "material_density")
                                                   and value is None):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise PartError(f"gripper.{f.name}", f"must be a number, got {value!r}")
            value = float(value)
            strict = f.name in positive
            if not math.isfinite(value) or value < 0 or (strict and value == 0):
                raise PartError(f"gripper.{f.name}", "must be a finite number "
                                                     f"{'> 0' if strict else '>= 0'}, got {value!r}")
            object.__setattr__(self, f.name, value)
        if self.mount_cbore_dia <= self.mount_bolt:
            raise PartError("gripper.mount_cbore_dia", "must exceed gripper.mount_bolt (the counterbore "
                                                       "seats the screw head)")

    def _check_material(self):
        names = ", ".join(f'"{m}"' for m in (*self.MATERIALS, "custom"))
        if not isinstance(self.material, str) or self.material not in (*self.MATERIALS, "custom"):
            raise PartError("gripper.material", f"unknown jaw material {self.material!r}; use one of {names} "
                                                "(custom: give gripper.youngs_modulus in GPa and gripper."
                                                "yield_strength in MPa)")
        if self.material == "custom" and self.max_finger_mass is not None and self.material_density is None:
            raise PartError("gripper.material_density", 'material = "custom" with a max_finger_mass needs '
                                                        "gripper.material_density (g/cm³)")
        if self.material == "custom":
            for key in ("youngs_modulus", "yield_strength"):
                if getattr(self, key) is None:
                    raise PartError(f"gripper.{key}", f'material = "custom" needs gripper.{key} '
                                                      f'({"GPa" if key == "youngs_modulus" else "MPa"})')
        for key in ("youngs_modulus", "yield_strength"):
            value = getattr(self, key)
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float,
                                                                                        np.floating,
                                                                                     np.integer))
                                      or not math.isfinite(float(value)) or float(value) <= 0):
                raise PartError(f"gripper.{key}", f"must be a finite number > 0 "
                                                  f"({'GPa' if key == 'youngs_modulus' else 'MPa'}), got "
                                                  f"{value!r}")

    #: fields that are lengths (converted from the part's units); the rest keep their own units.
    LENGTHS = ("tip_radius", "clearance", "tool_radius", "table_gap", "stroke", "wall_min", "finger_margin",
               "mount_bolt", "mount_cbore_dia", "mount_cbore_depth", "mount_spacing", "mount_base_thickness",
               "max_finger_length", "guide_offset")

    def stroke_per_jaw(self) -> float | None:
        """How far the jaw that closes can travel (mm): with the symmetric drive (or `"any"`, taken as
        symmetric) each jaw has half the total opening `stroke`; with a fixed drive the moving jaw has all of
        it.  None without a stroke."""
        if self.stroke is None:
            return None
        return self.stroke if self.drive in ("left-fixed", "right-fixed") else self.stroke / 2

    @classmethod
    def file_keys(cls) -> frozenset:
        """The keys a part file's `[gripper]` table may hold (angle_tol is given as angle_tol_deg)."""
        return frozenset(f.name for f in fields(cls) if f.name != "angle_tol") | {"angle_tol_deg"}

    @classmethod
    def from_dict(cls, table: dict | None, scale: float) -> "Gripper":
        """Build from a part file's `[gripper]` table (lengths in part units, `scale` mm per unit)."""
        table = dict(table or {})
        known = {f.name for f in fields(cls)}
        values = {}
        for key, raw in table.items():
            name = f"gripper.{key}"
            if key == "angle_tol_deg":
                tol = _number(raw, name, positive=True)
                if tol > 10:
                    raise PartError(name, f"{tol}° is not a tolerance; use a small angle (default 0.5°, at "
                                          "most 10°)")
                values["angle_tol"] = math.radians(tol)
                continue
            if key not in known or key == "angle_tol":
                # unknown keys are allowed (other tools add fields); they are ignored (with a warning)
                continue
            if key == "material":
                values[key] = raw if not isinstance(raw, str) else raw.strip().lower().replace("aluminum",
                                                                                               "aluminium")
                continue
            if key == "drive":
                values[key] = raw       # checked against DRIVES in __post_init__
                continue
            if key == "interface":
                values[key] = interface_from_table(raw, scale)
                continue
            if key in cls.LIMITS:
                v = _number(raw, name, positive=True, allow_none=True)
            elif key in ("tip_radius", "clearance", "table_gap"):
                v = _number(raw, name, nonneg=True)
            else:
                v = _number(raw, name, positive=True)
            values[key] = v * scale if (key in cls.LENGTHS and v is not None) else v
        return cls(**values)


@dataclass(frozen=True, eq=False)
class Geometry:
    """The canonical planar problem in millimetres and radians (what the mechanics consume).

    vertices : (n, 2) counter-clockwise convex hull, v1 = (0, 0) the pivot, v2 = (L1, 0) on +X.
    com      : (2,) centre of mass.
    mu_table, mu_tip : nominal friction (mid-range); the ranges are kept for the robustness analysis.
    target_angle : θd in radians (> 0 after mirroring).
    mirrored : True if the file's part was mirrored in X (a clockwise target).
    origin   : (2,) where v1 sits in the file's frame (mm, after mirroring), to map results back.
    dropped_points : how many outline points the convex hull left out (the design is for the hull).
    """

    vertices: np.ndarray
    com: np.ndarray
    thickness: float
    mu_table: float
    mu_tip: float
    mu_table_range: tuple
    mu_tip_range: tuple
    epsilon: float
    com_uncertainty: float
    target_angle: float | None
    target_edge: int | None
    mirrored: bool
    origin: np.ndarray
    scale: float
    drive: str = "symmetric"        # `[gripper] drive` in this (canonical) frame: `canonical_drive`
    # `[gripper] angle_tol_deg` (rad): B and B' may touch from θd − angle_tol on
    angle_tol: float = 0.0
    dropped_points: int = 0         # outline points the convex hull left out (inside it, or collinear)

    @property
    def n(self) -> int:
        return len(self.vertices)

    @cached_property
    def size(self) -> float:
        """The outline's diameter (mm), the length scale for tolerances (computed once: the mechanics read it
        hundreds of times a run)."""
        v = self.vertices
        return float(np.max(np.linalg.norm(v[:, None, :] - v[None, :, :], axis=-1)))

    @cached_property
    def edge_directions(self) -> np.ndarray:
        """ψ_k (n,) rad in [0, 2π): the direction of edge k = v_k → v_(k+1) at θ = 0 (`edge_directions` of
        the vertices), computed once, read-only:
        `mechanics.heights.pose` reads it at every call."""
        psi = edge_directions(self.vertices)
        psi.flags.writeable = False
        return psi

    def to_file_frame(self, points) -> np.ndarray:
        """Map canonical points (..., 2) in mm back to the part file's frame and units."""
        p = np.asarray(points, dtype=float) + self.origin
        if self.mirrored:
            p = p * np.array([-1.0, 1.0])
        return p / self.scale


@dataclass(frozen=True, eq=False)
class Part:
    """A part as its file gives it, in its own `units` (see DESIGN.md "Part file").

    `Part(...)` validates its fields; `part.geometry` is the canonical planar problem in millimetres.
    `target_angle` is in degrees (> 0 counter-clockwise, < 0 clockwise: solved mirrored); alternatively
    `target_edge` names the edge (numbered 1..n counter-clockwise from the pivot, e1 on the table) that should
    end on the table.  `warnings`: PartWarning for each unknown part-file key (`part_from_dict` fills it).
    """

    outline: object
    com: object
    mu_table: object
    mu_tip: object
    target_angle: float | None = None
    units: str = "mm"
    thickness: float = 10.0
    name: str = "part"
    epsilon: float = 0.0
    com_uncertainty: float = 0.0
    target_edge: int | None = None
    gripper: Gripper | dict | None = None
    d_A_prime: tuple = ()
    source: str | None = None
    notes: tuple = field(default=(), compare=False)
    extra: dict = field(default_factory=dict, compare=False)
    warnings: tuple = field(default=(), compare=False)

    def __post_init__(self):
        if not isinstance(self.units, str) or self.units not in UNITS_MM:
            raise PartError("units", f"unknown unit {self.units!r}; use one of {', '.join(UNITS_MM)}")
        scale = UNITS_MM[self.units]
        outline = _points(self.outline, "outline")
        com = _points([self.com], "com")[0] if not isinstance(self.com, np.ndarray) else np.asarray(self.com,
                                                                                                    float)
        if com.shape != (2,) or not np.all(np.isfinite(com)):
            raise PartError("com", f"must be [x, z], got {self.com!r}")
        object.__setattr__(self, "outline", outline)
        object.__setattr__(self, "com", com)
        object.__setattr__(self, "mu_table", _friction(self.mu_table, "mu_table"))
        object.__setattr__(self, "mu_tip", _friction(self.mu_tip, "mu_tip"))
        object.__setattr__(self, "thickness", _number(self.thickness, "thickness", positive=True))
        object.__setattr__(self, "epsilon", _number(self.epsilon, "epsilon", nonneg=True))
        object.__setattr__(self, "com_uncertainty", _number(self.com_uncertainty, "com_uncertainty",
                                                            nonneg=True))
        if not isinstance(self.name, str) or not self.name.strip():
            raise PartError("name", "must be a non-empty string")
        if len(self.name.encode("utf-8")) > 200:
            raise PartError("name", f"is {len(self.name)} characters long; use at most 200 (it names the "
                                    f"output folder)")
        if any(c in self.name for c in "/\\\0") or self.name in (".", ".."):
            raise PartError("name", f"{self.name!r} cannot be used as a folder name; use letters, digits, - "
                                    "and _")
        if self.target_angle is None and self.target_edge is None:
            raise PartError("target_angle", "missing: give the target rotation in degrees (e.g. target_angle "
                                            "= 37), or target_edge = the edge number that should end on the "
                                            "table")
        if self.target_angle is not None:
            t = _number(self.target_angle, "target_angle")
            if t == 0 or abs(t) >= 360:
                raise PartError("target_angle", f"must be non-zero and within (-360, 360) degrees, got {t}")
            object.__setattr__(self, "target_angle", t)
        if self.target_edge is not None:
            if isinstance(self.target_edge, bool) or not isinstance(self.target_edge, (int, np.integer)):
                raise PartError("target_edge", "must be an edge number (integer >= 2), got "
                                               f"{self.target_edge!r}")
        if not isinstance(self.gripper, Gripper):
            if self.gripper is not None and not isinstance(self.gripper, dict):
                raise PartError("gripper", "must be a table of gripper settings")
            object.__setattr__(self, "gripper", Gripper.from_dict(self.gripper, scale))
        for name in ("thickness", "epsilon", "com_uncertainty"):
            if not math.isfinite(getattr(self, name) * scale):
                raise PartError(name, f"{getattr(self, name)} {self.units} overflows in millimetres; check "
                                      f"the value and units")
        dap = self.d_A_prime
        if isinstance(dap, (int, float)) and not isinstance(dap, bool):
            dap = (dap,)
        if not isinstance(dap, (list, tuple)):
            raise PartError("d_A_prime", "must be a height or a list of heights")
        object.__setattr__(self, "d_A_prime",
                           tuple(_number(d, "d_A_prime", positive=True) for d in dap))
        if any(d * scale > 1e9 for d in self.d_A_prime):
            raise PartError("d_A_prime", "a height beyond 1e9 mm; check the value and units")
        _ = self.geometry  # validate the geometry now, so a bad Part never exists

    @property
    def scale(self) -> float:
        """Millimetres per unit of this part."""
        return UNITS_MM[self.units]

    @property
    def mirrored(self) -> bool:
        return self.target_angle is not None and self.target_angle < 0

    @cached_property
    def geometry(self) -> Geometry:
        return canonical_geometry(self)


def convex_hull_ccw(points: np.ndarray, tol: float) -> np.ndarray:
    """Counter-clockwise convex hull (k, 2) of points (n, 2), collinear points dropped (Andrew's monotone
    chain).

    The chain runs on the points snapped to a grid of `tol` (so float noise such as x = ±1e-15 on a vertical
    side cannot reorder the points or leave a spurious corner); the hull's vertices keep their original
    coordinates.
    """
    keys = np.round(points / tol) if tol > 0 else points.copy()
    _, first = np.unique(keys, axis=0, return_index=True)
    first = np.sort(first)
    pts, snapped = points[first], keys[first]
    order = np.lexsort((snapped[:, 1], snapped[:, 0]))
    pts, snapped = pts[order], snapped[order]

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def half(idx):
        out = []
        for i in idx:
            # drop a corner within one grid step (tol) of the line through its neighbours: cross(o, a, b) is
            # |b − o| times a's distance from the line o → b (|a − o| here kept a's neighbour-to-be and
            # dropped a real corner: a 40 × 1 mm sliver lost its top vertex)
            while len(out) >= 2 and cross(snapped[out[-2]], snapped[out[-1]], snapped[i]) <= np.linalg.norm(
                    snapped[i] - snapped[out[-2]]):
                out.pop()
            out.append(i)
        return out

    idx = list(range(len(pts)))
    lower, upper = half(idx), half(idx[::-1])
    return pts[lower[:-1] + upper[:-1]].astype(float)


def canonical_geometry(part: Part) -> Geometry:
    """Validate a part's outline and COM and express them in the canonical frame (see module docstring)."""
    scale = part.scale
    with np.errstate(over="ignore", invalid="ignore"):       # overflow is reported below as a field error
        pts = part.outline * scale
        com = part.com * scale
    mirrored = part.mirrored
    if mirrored:
        pts = pts * np.array([-1.0, 1.0])
        com = com * np.array([-1.0, 1.0])
    if len(pts) < 3:
        raise PartError("outline", f"needs at least 3 points, got {len(pts)}")
    if not np.all(np.isfinite(pts)) or np.max(np.abs(pts)) > 1e9:
        raise PartError("outline", "coordinates beyond 1e9 mm (1000 km); check the values and `units`")
    if np.max(np.ptp(pts, axis=0)) < TOL.outline_min_extent:
        raise PartError("outline", "the outline is smaller than 1e-6 mm; check the values and `units`")
    if not np.all(np.isfinite(com)) or np.max(np.abs(com)) > 1e9:
        raise PartError("com", "coordinates beyond 1e9 mm (1000 km); check the values and `units`")
    span = float(np.max(np.ptp(pts, axis=0))) if len(pts) else 0.0
    if span <= 0:
        raise PartError("outline", "all points coincide; give at least 3 distinct points")
    tol = TOL.part_snap_rel * span
    distinct = np.unique(np.round(pts / tol), axis=0)
    if len(distinct) < 3:
        raise PartError("outline", f"needs at least 3 distinct points, got {len(distinct)}")
    hull = convex_hull_ccw(pts, tol)
    if len(hull) < 3:
        raise PartError("outline", "the points are collinear: the outline has no area; give a 2D outline")
    area = 0.5 * np.sum(hull[:, 0] * np.roll(hull[:, 1], -1) - np.roll(hull[:, 0], -1) * hull[:, 1])
    if area <= TOL.part_area_rel * span * span:
        raise PartError("outline", "the points are (nearly) collinear: the outline has no area")
    # The resting edge: the lowest vertices must form a horizontal edge.
    zmin = hull[:, 1].min()
    low = np.flatnonzero(hull[:, 1] <= zmin + TOL.part_snap_rel * span)
    if len(low) < 2:
        raise PartError("outline", "the part must rest on an edge: the lowest point is a single vertex. Give "
                                   "the outline in its resting pose, with the resting edge horizontal at the "
                                   "bottom")
    left = low[np.argmin(hull[low, 0])]
    hull = np.roll(hull, -left, axis=0)
    origin = hull[0].copy()
    vertices = hull - origin
    vertices[np.abs(vertices[:, 1]) <= TOL.part_snap_rel * span, 1] = 0.0
    com_c = com - origin
    # COM strictly inside the hull
    edges = np.roll(vertices, -1, axis=0) - vertices
    rel = com_c - vertices
    side = edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]
    if np.any(side <= TOL.part_area_rel * span * span):
        raise PartError("com", f"the centre of mass {part.com.tolist()} lies outside (or on the boundary of) "
                               "the outline's convex hull; check its coordinates (same frame and units as "
                               "outline)")
    length1 = vertices[1, 0]
    if not (0 < com_c[0] < length1):
        raise PartError("outline", "the resting edge is not stable: the centre of mass is not above it (COM "
                                   "x must lie strictly between the ends of the lowest edge); give the "
                                   "outline in a stable resting pose")
    dropped = len(distinct) - len(vertices)
    target = math.radians(abs(part.target_angle)) if part.target_angle is not None else None
    target_edge = part.target_edge
    if target_edge is not None and not (2 <= int(target_edge) <= len(vertices)):
        raise PartError("target_edge", f"must be an edge number 2..{len(vertices)} of the convex outline")
    g = Geometry(
        vertices=vertices, com=com_c, thickness=part.thickness * scale,
        mu_table=float(np.mean(part.mu_table)), mu_tip=float(np.mean(part.mu_tip)),
        mu_table_range=part.mu_table, mu_tip_range=part.mu_tip,
        epsilon=part.epsilon * scale, com_uncertainty=part.com_uncertainty * scale,
        target_angle=target, target_edge=None if target_edge is None else int(target_edge),
        mirrored=mirrored, origin=origin, scale=scale,
        drive=canonical_drive(part.gripper.drive if isinstance(part.gripper, Gripper) else "symmetric",
                              mirrored),
        angle_tol=float(part.gripper.angle_tol) if isinstance(part.gripper, Gripper) else 0.0,
        dropped_points=int(dropped),
    )
    return g


# ------------------------------------------------------------------------------------------------------------
# part files

_REQUIRED = ("units", "mu_table", "mu_tip")
_KNOWN = {"name", "units", "thickness", "outline", "com", "mu_table", "mu_tip", "epsilon", "target_angle",
          "target_edge", "com_uncertainty", "gripper", "d_A_prime", "mesh", "density", "use_hull",
          "initial_pose",
          "target_pose", "toppling_edge", "sweep", "description", "source", "repair", "flatness"}


def part_file_warnings(data: dict) -> tuple:
    """PartWarning for each unknown key of a part-file table: top level and `[gripper]` (see
    unknown_key_warnings)."""
    found = unknown_key_warnings(data, _KNOWN)
    grip = data.get("gripper")
    if isinstance(grip, dict):
        found += unknown_key_warnings(grip, Gripper.file_keys(), "gripper.")
    return found


def part_from_dict(data: dict, *, name: str = "part", base: Path | None = None, source: str | None = None,
                   confine_mesh: bool = True) -> Part:
    """Build a Part from a part-file table (see DESIGN.md).  Unknown fields are kept in `Part.extra` (the
    `[extra]` table under "extra"); each unknown key that is not `extra` or `x_...` is also a PartWarning in
    `Part.warnings`.
    confine_mesh: a `mesh` path must lie inside `base` (input that is not the user's own: a batch, a web
    form)."""
    if not isinstance(data, dict):
        raise PartError("file", "a part file must be a TOML table of fields")
    warnings = part_file_warnings(data)

    def typo(key: str) -> str:
        """' (the file has X: a typo?)' when an unknown key of the file is closest to the missing `key`."""
        near = [w.field for w in warnings if w.suggestion == key]
        return f" (the file has {', '.join(near)}: a typo of {key}?)" if near else ""

    for key in _REQUIRED:
        if key not in data:
            raise PartError(key, f"missing required field {key!r} (see README: part-file format){typo(key)}")
    if "target_angle" not in data and "target_edge" not in data and "target_pose" not in data:
        raise PartError("target_angle", f"missing: give target_angle in degrees (or target_edge)"
                                        f"{typo('target_angle') or typo('target_edge')}")
    nm = data.get("name", name)
    units = data["units"]
    grip = data.get("gripper")
    # one interface file serves many parts
    if isinstance(grip, dict) and isinstance(grip.get("interface"), str):
        data = {**data, "gripper": {**grip, "interface": read_interface_file(grip["interface"], base)}}
    if not isinstance(units, str) or units not in UNITS_MM:
        raise PartError("units", f"unknown unit {units!r}; use one of {', '.join(UNITS_MM)}")
    if "mesh" in data:
        from_mesh = _mesh_fields(data, base, confine_mesh)
        outline, com, thickness = from_mesh["outline"], from_mesh["com"], from_mesh["thickness"]
        target_angle = from_mesh["target_angle"]       # with target_pose: its landing angle (the full roll)
        extra = {"mesh": from_mesh}
    else:
        for key in ("outline", "com", "thickness"):
            if key not in data:
                raise PartError(key, f"missing required field {key!r} (or give `mesh` instead of an outline)"
                                     f"{typo(key)}")
        outline, com, thickness = data["outline"], data["com"], data["thickness"]
        target_angle = data.get("target_angle")
        extra = {}
    extra.update({k: v for k, v in data.items() if k not in _KNOWN})
    return Part(
        outline=outline, com=com, mu_table=data["mu_table"], mu_tip=data["mu_tip"],
        target_angle=target_angle, units=units, thickness=thickness, name=nm,
        epsilon=data.get("epsilon", 0.0), com_uncertainty=data.get("com_uncertainty", 0.0),
        target_edge=data.get("target_edge"), gripper=data.get("gripper"), d_A_prime=data.get("d_A_prime", ()),
        source=source, extra=extra, warnings=warnings,
    )


def _mesh_fields(data: dict, base: Path | None, confine: bool = True) -> dict:
    """Reduce a mesh part to its planar problem (outline, com, thickness in the part's units)."""
    return mesh.part_fields(data, base, confine=confine)


def load_part(path, *, confine_mesh: bool = False) -> Part:
    """Read and validate a part file (TOML), or a shipped part by name (`part_file`).  Raises PartError naming
    the field on bad input.
    confine_mesh: refuse a `mesh` outside the part file's folder (off for the user's own files on the command
    line; a batch turns it on)."""
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        import tomli as tomllib
    path = part_file(path)
    try:
        raw = path.read_bytes()
        data = tomllib.loads(raw.decode("utf-8-sig"))          # a BOM (Windows editors) is fine
    except UnicodeDecodeError:
        raise PartError("file", f"{path} is not UTF-8 text; save the part file as UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise PartError("file", f"{path} is not valid TOML: {exc}") from exc
    return part_from_dict(data, name=path.stem, base=path.parent, source=str(path), confine_mesh=confine_mesh)


def shipped_parts() -> dict[str, Path]:
    """{name: part file} of the parts shipped with jawgen, by name: jawgen/shipped_parts/ in an installed
    wheel (pyproject maps it to parts/), the top-level parts/ folder in a checkout."""
    here = Path(__file__).resolve().parent
    for folder in (here / "shipped_parts", here.parent / "parts"):
        files = sorted(folder.glob("*.toml"), key=lambda f: f.stem)
        if files:
            return {f.stem: f for f in files}
    return {}


def part_file(path) -> Path:
    """The part file `path` names: the file itself if it exists, else the shipped part of that name
    (`videotape-lever` or `videotape-lever.toml`).  Raises PartError naming the closest shipped parts."""
    path = Path(path)
    if path.is_file():
        return path
    shipped = shipped_parts()
    name = path.name[:-5] if path.name.endswith(".toml") else path.name
    if path.parent == Path(".") and name in shipped:
        return shipped[name]
    close = difflib.get_close_matches(name, shipped, n=3, cutoff=0.0)
    hint = f"; closest shipped parts: {', '.join(close)} (`jawgen parts` lists them)" if close else ""
    raise PartError("file", f"no part file at {path}, and no shipped part of that name; check the path{hint}")
