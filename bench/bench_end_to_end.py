"""Benchmark (jawgen issue 9, goal 3): `jawgen design parts/videotape-lever.toml -o TMP` as a whole process.

Measured, each in a fresh process and interleaved over the repeats (medians):
* `jawgen design LEVER -o TMP --no-report` and `jawgen design LEVER -o TMP` (with the report);
* the baseline: `python -c "import numpy, scipy.optimize, shapely, trimesh, manifold3d, ezdxf, matplotlib
  (figure, backend_agg, backend_pdf), OCP (STEPControl, BRepAlgoAPI)"`, the libraries a run writes with
  (OCP only where it is installed: without it a run writes no STEP file); and, labelled "six-library
  baseline", the same without matplotlib and OCP (the baseline until the shop hand-off, issue 18);
* `python -c "import jawgen"` and `python -c "pass"` (jawgen's own import time = the difference), and
  `python -X importtime -c "import jawgen"` once (the slowest top-level imports);
* which heavy modules `import jawgen` loads (matplotlib, trimesh, mujoco, ezdxf, scipy.optimize, scipy,
  shapely, manifold3d).
jawgen's modules are byte-compiled first (as an installed package is), whatever PYTHONDONTWRITEBYTECODE says.
Wall time is `time.perf_counter` around the child; CPU time (user + system) and peak memory are the child's
(`resource.getrusage(RUSAGE_CHILDREN)` read in a one-off wrapper process per run, so each figure is that run's
own).

Goal: the run without the report within 2x of the import baseline (wall time, the headline; issue 19 item 4).
Why the baseline imports matplotlib and OCP: since the shop hand-off (issue 18) every run that passes its
checks writes four drawing PDFs with matplotlib's PDF backend and, where OCP is installed, four STEP files
with OCP. Their imports (~0.8 s of CPU each) are the price of those deliverables as much as numpy's is of
the design, so a baseline without them would charge the run for loading what it writes with; the ratio to
the six-library baseline is printed too (labelled), so that the two can be compared with earlier figures.
The CPU-time ratio is printed too: on a shared machine other jobs inflate wall times, CPU times much less.
Run: `python bench/bench_end_to_end.py [--repeats K]` (default 3, ~1 min). The last printed line is one JSON
  object.
"""
from __future__ import annotations

import argparse
import compileall
import importlib.util
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LEVER = ROOT / "parts" / "videotape-lever.toml"
#: the six libraries of the baseline until issue 18 (design, meshes, DXF)
BASELINE_SIX = "import numpy, scipy.optimize, shapely, trimesh, manifold3d, ezdxf"
#: what a run writes with: those, matplotlib's Figure on its Agg canvas and PDF backend (the drawings; a run
#: never loads pyplot, plots.new_figure) and OCP (the STEP files) when installed
BASELINE = (BASELINE_SIX + "; import matplotlib.figure, matplotlib.backends.backend_agg, "
            "matplotlib.backends.backend_pdf"
            + ("; import OCP.STEPControl, OCP.BRepAlgoAPI" if importlib.util.find_spec("OCP") else ""))
HEAVY = (
    "matplotlib",
    "trimesh",
    "mujoco",
    "ezdxf",
    "scipy.optimize",
    "scipy",
    "shapely",
    "manifold3d",
    "PIL",
)

# runs argv in a child, prints {"wall": s, "cpu": s, "maxrss_kb": KB, "rc": code}; RUSAGE_CHILDREN covers
# exactly the one child this wrapper waited for (its CPU = user + system, all its threads)
_WRAPPER = r"""
import json, resource, subprocess, sys, time
t = time.perf_counter()
rc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE).returncode
wall = time.perf_counter() - t
ru = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"wall": wall, "cpu": ru.ru_utime + ru.ru_stime, "maxrss_kb": ru.ru_maxrss, "rc": rc}))
"""


def measure(argv) -> dict:
    out = subprocess.run([sys.executable, "-c", _WRAPPER, *argv], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def jawgen_cmd() -> list:
    """The `jawgen` console script of this interpreter (the one the baseline runs), not the first on PATH: a
    pyenv shim there is a bash script that adds ~0.1 s to every start; `python -m jawgen` where there is no
    script."""
    exe = Path(sys.executable).parent / "jawgen"
    return [str(exe)] if exe.is_file() else [sys.executable, "-m", "jawgen"]


def importtime_top(limit: int = 8):
    """(jawgen's cumulative import µs, the slowest top-level packages under it) from -X importtime."""
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", "import jawgen"], capture_output=True, text=True
    )
    rows = []
    for line in out.stderr.splitlines():
        if not line.startswith("import time:") or "cumulative" in line:
            continue
        _self, cum, name = (x.strip() for x in line[len("import time:"):].split("|"))
        rows.append((int(cum), name))
    jawgen_total = next((c for c, n in rows if n == "jawgen"), None)
    seen, result = set(), []
    for c, n in sorted(rows, reverse=True):
        root = n.split(".")[0]
        if n == "jawgen" or root in seen:
            continue
        seen.add(root)
        result.append({"module": n, "cumulative_ms": round(c / 1000, 1)})
        if len(result) == limit:
            break
    return jawgen_total, result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--part", default=str(LEVER))
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="jawgen-e2e-"))
    cmd = jawgen_cmd()
    # jawgen as installed, byte-compiled like the libraries of the baseline: with PYTHONDONTWRITEBYTECODE set
    # and no __pycache__ (a fresh checkout), every run would compile jawgen's modules again (~0.1-0.3 s)
    compileall.compile_dir(str(Path(importlib.util.find_spec("jawgen").origin).parent), quiet=1)
    runs = {k: [] for k in ("no_report", "report", "baseline", "baseline_six", "import_jawgen", "pass")}
    rcs = {}
    try:
        for i in range(args.repeats):
            for key, argv_ in (
                ("baseline", [sys.executable, "-c", BASELINE]),
                ("baseline_six", [sys.executable, "-c", BASELINE_SIX]),
                ("no_report", cmd + ["design", args.part, "-o", str(tmp / f"nr{i}"), "--no-report", "-q"]),
                ("pass", [sys.executable, "-c", "pass"]),
                ("report", cmd + ["design", args.part, "-o", str(tmp / f"r{i}"), "-q"]),
                ("import_jawgen", [sys.executable, "-c", "import jawgen"]),
            ):
                m = measure(argv_)
                runs[key].append(m)
                rcs[key] = m["rc"]
                print(
                    f"  run {i + 1} {key}: {m['wall']:.2f} s, {m['maxrss_kb'] / 1024:.0f} MiB",
                    file=sys.stderr,
                    flush=True,
                )
        files = sorted(p.name for p in (tmp / "r0").iterdir()) if (tmp / "r0").exists() else []
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    med = {k: statistics.median(m["wall"] for m in v) for k, v in runs.items()}
    cpu = {k: statistics.median(m["cpu"] for m in v) for k, v in runs.items()}
    rss = {k: statistics.median(m["maxrss_kb"] for m in v) / 1024 for k, v in runs.items()}
    loaded = json.loads(
        subprocess.run(
            [
                sys.executable,
                "-c",
                f"import jawgen, sys, json; print(json.dumps([m for m in {list(HEAVY)!r} "
                f"if m in sys.modules]))",
            ],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    )
    loaded_design = json.loads(subprocess.run(
        [sys.executable, "-c", "import jawgen, sys, json; jawgen.design; jawgen.run; "
                               f"print(json.dumps([m for m in {list(HEAVY)!r} if m in sys.modules]))"],
        capture_output=True, text=True, check=True).stdout)
    jawgen_us, top = importtime_top()

    ratio = med["no_report"] / med["baseline"]
    ratio_r = med["report"] / med["baseline"]
    ratio_cpu = cpu["no_report"] / cpu["baseline"]
    ratio_six, ratio_cpu_six = med["no_report"] / med["baseline_six"], cpu["no_report"] / cpu["baseline_six"]
    import_net = med["import_jawgen"] - med["pass"]
    print(
        f"\n`jawgen design {Path(args.part).name}` as a process (median of {args.repeats}, wall s / peak MiB)"
    )
    print(
        f"{'run':<44} {'wall s':>7} {'CPU s':>7} {'peak MiB':>9} {'x baseline':>10} {'CPU x':>6} {'exit':>5}"
    )
    for key, label in (("no_report", "jawgen design --no-report"), ("report", "jawgen design (with report)"),
                       ("baseline", "baseline: numpy, ..., ezdxf, matplotlib, OCP"),
                       ("baseline_six", "six-library baseline (numpy, ..., ezdxf)"),
                       ("import_jawgen", "python -c 'import jawgen'"), ("pass", "python -c pass")):
        print(
            f"{label:<44} {med[key]:>7.2f} {cpu[key]:>7.2f} {rss[key]:>9.0f} "
            f"{med[key] / med['baseline']:>10.2f} "
            f"{cpu[key] / cpu['baseline']:>6.2f} {rcs[key]:>5}"
        )
    print(f"\njawgen's own import: {1e3 * import_net:.0f} ms (timed, minus `pass`); -X importtime cumulative "
          f"{(jawgen_us or 0) / 1e3:.0f} ms; slowest: " + ", ".join(f"{t['module']} {t['cumulative_ms']} ms"
                                                                    for t in top[:5]))
    print(
        f"heavy modules after `import jawgen`: {loaded or 'none'}; after touching jawgen.design/jawgen.run: "
        f"{loaded_design or 'none'}"
    )
    print(f"report output files: {len(files)}")
    print(f"goal (no-report run within 2x of the import baseline): wall ratio {ratio:.2f} -> "
          f"{'met' if ratio <= 2 else 'MISSED'} (CPU-time ratio {ratio_cpu:.2f}; load average "
          f"{os.getloadavg()[0]:.2f})")
    print(f"against the six-library baseline (no matplotlib, no OCP): wall ratio {ratio_six:.2f}, "
          f"CPU-time ratio {ratio_cpu_six:.2f}")
    print(f"baseline: {BASELINE}")
    result = {
        "no_report_s": round(med["no_report"], 3),
        "report_s": round(med["report"], 3),
        "baseline_import_s": round(med["baseline"], 3),
        "ratio_no_report": round(ratio, 2),
        "ratio_report": round(ratio_r, 2),
        "ratio_cpu_no_report": round(ratio_cpu, 2),
        "baseline_six_import_s": round(med["baseline_six"], 3),
        "ratio_no_report_six": round(ratio_six, 2),
        "ratio_cpu_no_report_six": round(ratio_cpu_six, 2),
        "baseline": BASELINE,
        "cpu_no_report_s": round(cpu["no_report"], 3),
        "cpu_baseline_s": round(cpu["baseline"], 3),
        "cpu_baseline_six_s": round(cpu["baseline_six"], 3),
        "peak_mib_no_report": round(rss["no_report"]),
        "peak_mib_report": round(rss["report"]),
        "peak_mib_baseline": round(rss["baseline"]),
        "import_jawgen_ms": round(1e3 * import_net),
        "importtime_jawgen_ms": round((jawgen_us or 0) / 1e3),
        "heavy_modules_on_import": loaded,
        "heavy_modules_with_design_run": loaded_design,
        "exit_codes": rcs,
        "goal_3x": ratio <= 3,
        "goal_2x": ratio <= 2,
        "repeats": args.repeats,
        "loadavg": [round(x, 2) for x in os.getloadavg()],
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
