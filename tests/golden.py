"""Golden dump of the shipped parts: what `jawgen design PART --no-report` computes for every part in parts/.

For each part the dump holds
  * every number and flag of design.json, keyed by its JSON path (`tips.d_A`, `alternatives[0].score`, ...);
  * every check's ok flag, keyed by its index, name and label in checks.json;
  * the volume of every jaw file written (mm³, from the binary STL: float32 vertices summed in float64).
Strings (messages, file names, the version) and file bytes are left out: other libraries' versions move those.
STEP export is switched off for the dump: it is optional (OCP), tests/test_step.py covers it, and the dump
must not depend on whether OCP is installed.

The same dump under manifold3d 3.5 and 4.x (and under the lowest and the newest libraries CI installs)
is the evidence that they give the same designs; tests/test_golden.py compares the current code against
the stored dump.  Tolerances: every number to 1e-9 relative, flags and integers exactly, except two kinds
of number measured on the 2D sweep's swept region: `early_touch_clearance` and the jaw volumes.  Clipper2
(in manifold3d) rounds the region's vertices to its own grid (about 1e-8 mm; 3.5 and 4.0 round differently),
and the certified simplification (tolerance 1 µm, docs/sweep.md) can then keep other vertices.  Measured
between 3.5.5 and 4.0.0: up to 8e-5 mm in that clearance and 2.7e-5 relative in a jaw's volume, every
other number identical.  Those two are compared to 2 µm (twice the sweep's tolerance) and 1e-4 relative.  The
tip `tolerance` (docs/tolerance.md) is bisected to a relative step of 1.1 starting from that clearance, so it
is compared to 10 % (measured: up to 5.8e-4 relative apart between 3.5.5 and 4.0.0).

After a change that is meant to move the results, regenerate the dump (from the repository root) and
review its diff:

    python -m tests.golden --update          # rewrites tests/golden/shipped.json
    python -m tests.golden                   # prints the differences against it (exit 1 if any)
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path
from unittest import mock

import numpy as np

from jawgen.grasp.accessibility import ACCESS_SWEEP_TOL
from jawgen.part import UNITS_MM

ROOT = Path(__file__).resolve().parents[1]
PARTS = ROOT / "parts"
GOLDEN = Path(__file__).resolve().parent / "golden" / "shipped.json"
REL_TOL, ABS_TOL = 1e-9, 1e-12           # numbers: relative, and absolute for values that should be zero
SWEPT_CLEARANCE_MM = 2 * ACCESS_SWEEP_TOL  # margins measured on the certified swept region (see above)
VOLUME_REL_TOL = 1e-4
TOLERANCE_REL_TOL = 0.1   # the bisection's relative step in grasp/tolerance.py


def shipped_names() -> list[str]:
    """The shipped part files' stems, sorted."""
    return sorted(p.stem for p in PARTS.glob("*.toml"))


def _leaves(obj, path: str, out: dict) -> None:
    """Flatten the numbers and booleans of a JSON value into {path: value} (strings and None are skipped)."""
    if isinstance(obj, dict):
        for k in sorted(obj):
            _leaves(obj[k], f"{path}.{k}" if path else str(k), out)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _leaves(v, f"{path}[{i}]", out)
    elif isinstance(obj, (bool, int, float)):
        out[path] = obj


def stl_volume(path: Path) -> float:
    """Volume (mm³) enclosed by a binary STL: the divergence theorem over its triangles, in float64."""
    data = path.read_bytes()
    n = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    rec = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    v = np.frombuffer(data, dtype=rec, count=n, offset=84)["v"].astype(np.float64)
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def dump_part(name: str) -> dict:
    """The golden record of one shipped part: design numbers, check flags, jaw volumes (module doc)."""
    import jawgen

    part = jawgen.load_part(PARTS / f"{name}.toml")
    with tempfile.TemporaryDirectory(prefix="jawgen-golden-") as tmp, \
            mock.patch("jawgen.cad.step.available", return_value=False):
        out = Path(tmp) / name
        res = jawgen.run(part, out, report=False)
        design = json.loads((out / "design.json").read_text(encoding="utf-8"))
        numbers: dict = {}
        _leaves(design, "", numbers)
        checks = {}
        if (out / "checks.json").is_file():
            for i, c in enumerate(json.loads((out / "checks.json").read_text(encoding="utf-8"))["checks"]):
                checks[f"{i:03d} {c['name']} {c.get('where', {}).get('label', '')}".rstrip()] = bool(c["ok"])
        volumes = {f.name: stl_volume(f) for f in sorted(out.glob("jaw_*.stl"))}
    return {"exit_code": res.exit_code, "units": part.units, "design": numbers, "checks": checks,
            "jaw_volumes_mm3": volumes}


def dump_all(names=None) -> dict:
    return {name: dump_part(name) for name in (names or shipped_names())}


def load_golden() -> dict:
    return json.loads(GOLDEN.read_text(encoding="utf-8"))["parts"]


def _tolerance(where: str, units: str) -> tuple[float, float]:
    """(relative, absolute) tolerance of the number at `where` (module doc); absolute in part units."""
    if where.endswith("early_touch_clearance"):
        return REL_TOL, SWEPT_CLEARANCE_MM / UNITS_MM.get(units, 1.0)
    if where.endswith("tolerance"):
        # the tip tolerance is bisected, starting from the early-touch clearance, to a relative step of 1.1
        # (grasp/tolerance.py): a start moved by the clearance's rounding can end one step apart
        return TOLERANCE_REL_TOL, ABS_TOL
    if "/jaw_volumes_mm3/" in where:
        return VOLUME_REL_TOL, ABS_TOL
    return REL_TOL, ABS_TOL


def part_differences(name: str, want: dict, got: dict) -> list[str]:
    """Human-readable differences between a part's golden record and a new one (empty when they agree)."""
    return differences(want, got, name, want.get("units", "mm"))


def differences(want, got, where: str, units: str) -> list[str]:
    """Differences between two JSON values at path `where`: missing or extra keys, flags and integers that
    differ, numbers beyond their tolerance (lengths in `units`)."""
    diffs = []
    if isinstance(want, dict) and isinstance(got, dict):
        for k in sorted(set(want) | set(got)):
            at = f"{where}/{k}" if where else k
            if k not in got:
                diffs.append(f"{at}: missing (golden {want[k]!r})")
            elif k not in want:
                diffs.append(f"{at}: not in the golden dump (now {got[k]!r})")
            else:
                diffs += differences(want[k], got[k], at, units)
    elif isinstance(want, bool) or isinstance(got, bool) or isinstance(want, int) and isinstance(got, int):
        if want != got or type(want) is not type(got):
            diffs.append(f"{where}: golden {want!r}, now {got!r}")
    elif isinstance(want, (int, float)) and isinstance(got, (int, float)):
        rel, absolute = _tolerance(where, units)
        if not math.isclose(want, got, rel_tol=rel, abs_tol=absolute):
            change = abs(got - want) / max(abs(want), 1e-300)
            diffs.append(f"{where}: golden {want!r}, now {got!r} (relative {change:.2g})")
    elif want != got:
        diffs.append(f"{where}: golden {want!r}, now {got!r}")
    return diffs


def write_golden(parts: dict) -> None:
    """Deterministic file: sorted keys, floats as Python's shortest repr, a trailing newline."""
    doc = {"about": "python -m tests.golden --update regenerates this file (tests/golden.py)", "parts": parts}
    GOLDEN.parent.mkdir(parents=True, exist_ok=True)
    tmp = GOLDEN.with_name(GOLDEN.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1, sort_keys=True, allow_nan=False) + "\n", encoding="utf-8")
    tmp.replace(GOLDEN)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tests.golden", description=__doc__.split("\n\n")[0])
    ap.add_argument("--update", action="store_true", help=f"rewrite {GOLDEN.relative_to(ROOT)}")
    ap.add_argument("--output", help="write the dump to this file instead (e.g. to compare two venvs)")
    ap.add_argument("parts", nargs="*", help="only these shipped parts (default all)")
    args = ap.parse_args(argv)
    got = dump_all(args.parts)
    if args.output:
        Path(args.output).write_text(json.dumps(got, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    if args.update:
        write_golden({**(load_golden() if args.parts and GOLDEN.is_file() else {}), **got})
        print(f"wrote {GOLDEN.relative_to(ROOT)} ({len(got)} parts)")
        return 0
    want = load_golden()
    diffs = [d for name in got for d in part_differences(name, want.get(name, {}), got[name])]
    print("\n".join(diffs) if diffs else f"{len(got)} parts match {GOLDEN.relative_to(ROOT)}")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
