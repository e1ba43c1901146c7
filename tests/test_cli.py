"""Every public command through the CLI, as a user runs it: analyze, plot-graph, design, check, verify, poses;
exit codes and output contracts (DESIGN.md).  `run_cli` runs the command in this process (conftest.py:
`in_process_cli`, checked against `python -m jawgen` below); what only a new process shows (start-up imports,
a blocked import, a closed pipe, the environment) runs as a subprocess."""
import importlib.util
import json
import re

import numpy as np
import pytest
from conftest import PARTS as ROOT_PARTS
from conftest import run_cli

import jawgen


def test_version_and_help(capsys):
    r = run_cli("--version", subprocess=True)                 # `python -m jawgen` itself (jawgen/__main__.py)
    assert r.returncode == 0 and r.stdout.startswith("jawgen ") and not r.stderr
    from jawgen.cli import main

    # in-process: a subprocess costs ~1 s each
    for cmd in ("analyze", "plot-graph", "design", "check", "verify", "poses", "batch"):
        with pytest.raises(SystemExit) as exited:
            main([cmd, "--help"])
        assert exited.value.code == 0 and "usage" in capsys.readouterr().out.lower(), cmd


@pytest.mark.parametrize("argv", [("analyze", "parts/triangle.toml", "--json"),   # the JSON, stdout only
                                  ("analyze", "parts/videotape-lever.toml", "-v"),
                                  ("design",),                                      # usage error, exit 2
                                  ("analyze", "parts/nope.toml")])                  # bad input, exit 2
def test_in_process_runs_give_what_python_m_jawgen_gives(argv):
    """Most tests run the CLI in this process (conftest.py: run_cli); it must print what `python -m jawgen`
    prints, with the same exit code."""
    mine, real = run_cli(*argv), run_cli(*argv, subprocess=True)
    assert (mine.returncode, mine.stdout, mine.stderr) == (real.returncode, real.stdout, real.stderr)


def test_in_process_runs_show_what_a_process_shows_and_leave_no_state(monkeypatch, tmp_path):
    """run_cli's in-process run captures what a process would print (file descriptors too), shows Python's
    warnings as a fresh interpreter does, prints a log record no handler takes, runs in `cwd`, and fails
    when the command leaves changed global state behind."""
    import logging
    import os
    import sys
    import warnings

    import conftest

    quiet = logging.getLogger("jawgen.tests.quiet")          # a library's logger with its own NullHandler
    monkeypatch.setattr(quiet, "handlers", [logging.NullHandler()])

    def noisy(argv):
        print("py out", os.getcwd())
        print("py err", file=sys.stderr)
        os.write(1, b"fd out\n")
        os.write(2, b"fd err\n")
        warnings.warn("a user warning", stacklevel=1)
        warnings.warn("deprecated", DeprecationWarning, stacklevel=1)       # hidden in a fresh interpreter
        logging.getLogger("jawgen.tests.bare").warning("logged, no handler")
        quiet.warning("logged to a NullHandler")
        return int(argv[0])

    monkeypatch.setattr(conftest, "main", noisy)
    r = run_cli("3", cwd=tmp_path)
    assert r.returncode == 3 and r.stdout == f"py out {tmp_path}\nfd out\n"
    assert r.stderr.startswith("py err\n") and r.stderr.endswith("logged, no handler\nfd err\n"), r.stderr
    assert "UserWarning: a user warning" in r.stderr and "deprecated" not in r.stderr
    assert "logged to a NullHandler" not in r.stderr

    def crashes(argv):
        raise RuntimeError("boom")

    monkeypatch.setattr(conftest, "main", crashes)
    r = run_cli("x")
    assert r.returncode == 1 and "Traceback" in r.stderr and r.stderr.endswith("RuntimeError: boom\n")

    def leaks(argv):
        os.environ["JAWGEN_TEST_LEAK"] = "1"
        os.chdir(tmp_path)
        return 0

    monkeypatch.setattr(conftest, "main", leaks)
    here = os.getcwd()
    with pytest.raises(AssertionError, match="changed the working folder, environ"):
        run_cli("x")
    assert "JAWGEN_TEST_LEAK" not in os.environ and os.getcwd() == here


def test_cli_start_up_loads_no_heavy_library():
    """`jawgen --help` and a bad part file answer at once: importing the CLI loads none of trimesh, scipy,
    ezdxf, matplotlib, mujoco (seconds between them; `jawgen check` had pulled trimesh and scipy in at
    start-up, and with them numpy's f2py, which fails on a malformed SOURCE_DATE_EPOCH before jawgen can name
    it), nor the web extra's starlette and uvicorn and the asyncio they run on (~0.06-0.09 s of CPU that
    `jawgen design` paid through the serve command's module)."""
    import subprocess
    import sys

    heavy = ("trimesh", "scipy", "ezdxf", "matplotlib", "mujoco", "dask", "OCP", "starlette", "uvicorn",
             "asyncio")
    code = f"import sys, jawgen.cli; print([m for m in {heavy!r} if m in sys.modules])"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr


_BLOCKER = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name == {name!r} or name.startswith({name!r} + "."):
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
sys.meta_path.insert(0, Block())
from jawgen.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _without(module, *args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-c", _BLOCKER.format(name=module), *args], capture_output=True,
                          text=True, cwd=ROOT_PARTS.parent, timeout=120)


def test_a_missing_extra_names_itself_when_used_and_a_broken_import_is_not_hidden():
    """Issue 19: the CLI swallowed ImportError, so a broken import silently removed a command. Without the
    [web] extra every command stays and `jawgen serve` says how to install it (exit 2); a jawgen module that
    fails to import stops the CLI, naming it."""
    r = _without("starlette", "serve")
    assert r.returncode == 2 and "pip install -e '.[web]'" in r.stderr, r.stderr
    assert _without("starlette", "--help").stdout.count("serve") >= 1
    r = _without("jawgen.web.jobs", "--help")
    last = r.stderr.strip().splitlines()[-1]
    assert r.returncode == 1 and "Error" in last and "jobs" in last, r.stderr


def test_analyze_json_contract():
    r = run_cli("analyze", "parts/videotape-lever.toml", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)                                  # stdout is only the JSON
    for key in ("part", "units", "pivots", "stable_angles_deg", "unstable_angles_deg", "theta_t_deg",
                "theta_n_deg", "target_angle_deg", "candidates"):
        assert key in d
    assert d["units"] == "cm" and d["target_angle_deg"] == pytest.approx(37.0)
    c = [c for c in d["candidates"] if c["d_A_prime"] == pytest.approx(0.9)][0]
    assert c["edge"] == 5 and any(lo <= 2.0 <= hi for lo, hi in c["feasible_d_A"])
    txt = run_cli("analyze", "parts/videotape-lever.toml")
    assert txt.returncode == 0 and "feasible dA" in txt.stdout


def test_plot_graph_writes_png(tmp_path):
    out = tmp_path / "g.png"
    r = run_cli("plot-graph", "parts/videotape-lever.toml", "-o", out, "--d-A", "2.0", "--d-A-prime", "0.9")
    assert r.returncode == 0, r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000


@pytest.fixture(scope="module")
def lever_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("lever") / "videotape-lever"
    r = run_cli("design", "parts/videotape-lever.toml", "-o", out, "--no-report")
    return out, r


@pytest.mark.slow   # the lever's whole design through the CLI (lever_out): quick selection stays quick
def test_design_writes_contract_files(lever_out):
    out, r = lever_out
    assert r.returncode == 0, r.stdout + r.stderr
    names = {p.name for p in out.iterdir()}
    for side in ("right", "left"):
        for style in ("tips", "swept"):
            for ext in ("stl", "3mf", "dxf"):
                assert f"jaw_{side}_{style}.{ext}" in names
    assert {"design.json", "checks.json", "assembly.glb"} <= names
    d = json.loads((out / "design.json").read_text())
    # the shop's files: a drawing per jaw (also with --no-report), STEP with the [cad] extra
    for side in ("right", "left"):
        for style in ("tips", "swept"):
            assert f"drawing_{side}_{style}.pdf" in names and f"drawing_{side}_{style}.pdf" in d["files"]
            if importlib.util.find_spec("OCP") is not None:
                assert f"jaw_{side}_{style}.step" in names
    assert d["feasible"] is True and d["units"] == "cm"
    assert set(d["tips"]) == {"d_A", "d_A_prime", "d_B", "d_B_prime", "x_AB", "x_A_prime_B_prime"}
    for key in ("contacts", "contact_edges", "margins", "alternatives", "reasons"):
        assert key in d
    # the uncertainty analysis: the lever's ε and friction give a robust design (A' 2ε above v6)
    assert d["robust"] is True and d["robustness"]["checked"]["vertex_samples"] > 0
    assert json.loads((out / "checks.json").read_text())["ok"] is True
    assert not list(out.parent.glob(".*tmp*"))                # no temporary folder left behind


def test_design_json_only_stdout(tmp_path):
    r = run_cli("design", "parts/videotape-lever.toml", "-o", tmp_path / "o", "--no-report", "--jaws", "none",
                "--no-robustness", "--json")
    assert r.returncode == 0
    assert json.loads(r.stdout)["feasible"] is True


@pytest.mark.slow   # the lever's whole design through the CLI (lever_out): quick selection stays quick
def test_check_command(lever_out):
    out, _ = lever_out
    doc = json.loads((out / "design.json").read_text())
    assert set(doc["sha256"]) == {p.name for p in out.iterdir()} - {"design.json"}   # every other file
    r = run_cli("check", out, "--json")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    names = {c["name"] for c in res["checks"]}
    assert res["ok"] and {"file_hash", "file_mesh", "body_clearance_3d", "file_contact"} <= names
    r = run_cli("check", out, "--rebuild", "--json")
    assert r.returncode == 0 and any(
        c["name"] == "file_matches_design" for c in json.loads(r.stdout)["checks"]
    )


def _tampered(out, tmp_path, change):
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(out, bad)
    change(bad)
    return run_cli("check", bad)


@pytest.mark.slow   # the lever's whole design through the CLI (lever_out): quick selection stays quick
def test_check_names_a_moved_stl_with_the_distance(lever_out, tmp_path):
    """Issue 16.1: a jaw STL moved 0.2 mm along x passed `jawgen check` (only volumes were compared)."""
    import trimesh

    def move(bad):
        m = trimesh.load(bad / "jaw_right_tips.stl", force="mesh")
        m.apply_translation([0.2, 0.0, 0.0])
        m.export(bad / "jaw_right_tips.stl")
    r = _tampered(lever_out[0], tmp_path, move)
    assert r.returncode == 1
    line = next(ln for ln in r.stdout.splitlines() if "jaw_right_tips.stl: moved/changed geometry" in ln)
    assert re.search(r"largest distance 0\.2(000)? mm", line), line
    # the tips are no longer where the design puts them
    assert "file_contact" in r.stdout


@pytest.mark.slow   # the lever's whole design through the CLI (lever_out): quick selection stays quick
def test_check_names_a_deleted_dxf_and_a_truncated_3mf(lever_out, tmp_path):
    """Issue 16.1: a deleted DXF and a 3MF cut to half its bytes passed `jawgen check`."""
    def damage(bad):
        (bad / "jaw_left_tips.dxf").unlink()
        data = (bad / "jaw_left_swept.3mf").read_bytes()
        (bad / "jaw_left_swept.3mf").write_bytes(data[:len(data) // 2])
    r = _tampered(lever_out[0], tmp_path, damage)
    assert r.returncode == 1
    assert "jaw_left_tips.dxf: missing" in r.stdout
    assert "jaw_left_swept.3mf: unreadable" in r.stdout
    assert r.stdout.count("FAILED") == 2                      # nothing else is blamed


@pytest.mark.slow   # the lever's whole CLI design (lever_out) and its rebuilds: ~45 s of CPU
def test_check_rereads_the_3mf_and_the_dxf(lever_out, tmp_path):
    """Issue 19 (16.1 follow-up): plain `jawgen check` re-read only the STLs as found; a 3MF that is not the
    jaw of its STL, and a DXF without a layer jawgen writes, are named by their own checks (file_3mf,
    file_dxf)."""
    import ezdxf
    import manifold3d

    from jawgen.cad.export import read_3mf, write_3mf

    def damage(bad):
        v, f = next(iter(read_3mf(bad / "jaw_left_swept.3mf").values()))
        scaled = manifold3d.Manifold(
            manifold3d.Mesh(
                vert_properties=(np.asarray(v) * 1.01).astype(np.float32), tri_verts=np.asarray(f, np.uint32)
            )
        )
        write_3mf(bad / "jaw_left_swept.3mf", {"jaw_left_swept": scaled})
        doc = ezdxf.readfile(bad / "jaw_right_tips.dxf")
        for e in doc.modelspace().query('*[layer=="HOLES"]'):
            doc.modelspace().delete_entity(e)
        doc.layers.remove("HOLES")
        doc.saveas(bad / "jaw_right_tips.dxf")
    r = _tampered(lever_out[0], tmp_path, damage)
    assert r.returncode == 1
    assert re.search(r"FAILED file_3mf: jaw_left_swept\.3mf: watertight True, volume [\d.]+ mm³ \(its STL: "
                     r"[\d.]+ mm³\): the 3MF and the STL are not the same jaw", r.stdout), r.stdout
    assert (
        "FAILED file_dxf: jaw_right_tips.dxf: ezdxf audit clean, layers PROFILE, HOLES, CBORE missing: HOLES"
        in r.stdout
    ), r.stdout
    ok = run_cli("check", lever_out[0], "--json")
    names = [c["name"] for c in json.loads(ok.stdout)["checks"] if c["ok"]]
    assert names.count("file_3mf") == 4 and names.count("file_dxf") == 4     # every jaw's, as written: pass


@pytest.mark.slow   # the lever's whole CLI design (lever_out) and its rebuilds: ~45 s of CPU
def test_check_confines_the_mesh_of_design_json_to_the_folder(lever_out, tmp_path):
    """Issue 19 (16.5 follow-up): `jawgen check` (and --rebuild) read design.json's part with a `mesh`
    resolved against the working folder; a design folder may come from anyone, so its mesh must lie inside the
    folder."""
    import shutil

    stl = tmp_path / "elsewhere.stl"
    shutil.copyfile(next((ROOT_PARTS / "meshes").glob("*.stl")), stl)

    def point_outside(bad):
        doc = json.loads((bad / "design.json").read_text())
        doc["part_input"]["mesh"] = str(stl)            # inside the working folder, outside the design folder
        (bad / "design.json").write_text(json.dumps(doc))
    _tampered(lever_out[0], tmp_path, point_outside)
    for flags in ((), ("--rebuild",)):
        r = run_cli("check", tmp_path / "bad", *flags, cwd=tmp_path)
        assert r.returncode == 2, (flags, r.stdout, r.stderr)
        assert "mesh:" in r.stderr and "points outside" in r.stderr and r.stderr.count("\n") == 1, r.stderr


@pytest.mark.slow
def test_check_names_an_edited_dxf_and_an_open_stl(lever_out, tmp_path):
    import ezdxf
    import trimesh

    def edit(bad):
        doc = ezdxf.readfile(bad / "jaw_right_swept.dxf")
        for e in doc.modelspace().query("LWPOLYLINE"):
            e.translate(0.0, 0.5, 0.0)                          # 0.5 mm along the jaw's z
        doc.saveas(bad / "jaw_right_swept.dxf")
        m = trimesh.load(bad / "jaw_left_tips.stl", force="mesh")
        m.update_faces(np.arange(len(m.faces)) != 0)            # one triangle gone: an open edge
        m.export(bad / "jaw_left_tips.stl")
    r = _tampered(lever_out[0], tmp_path, edit)
    assert r.returncode == 1
    assert re.search(r"jaw_right_swept\.dxf: moved/changed geometry: largest distance 0\.5\d* mm", r.stdout)
    assert "jaw_left_tips.stl: not watertight" in r.stdout


@pytest.mark.slow
def test_check_catches_a_scaled_stl(lever_out, tmp_path):
    import trimesh

    def scale(bad):
        m = trimesh.load(bad / "jaw_right_tips.stl", force="mesh")
        m.apply_scale(1.01)
        m.export(bad / "jaw_right_tips.stl")
    r = _tampered(lever_out[0], tmp_path, scale)
    assert r.returncode == 1 and "jaw_right_tips.stl: moved/changed geometry" in r.stdout
    assert "written by" not in r.stdout                        # same version: no hint


@pytest.mark.slow
def test_check_names_a_folder_without_hashes(lever_out, tmp_path):
    """A folder written before the hashes were recorded fails, named as such; --rebuild checks it the old way,
    and names the version that wrote it when the rebuilt jaws differ."""
    import trimesh

    out, _ = lever_out
    assert json.loads((out / "design.json").read_text())["jawgen_version"] == jawgen.__version__

    def make_old(old):
        doc = json.loads((old / "design.json").read_text())
        del doc["jawgen_version"], doc["sha256"]                # as folders written before they were recorded
        (old / "design.json").write_text(json.dumps(doc))
    r = _tampered(out, tmp_path / "a", make_old)
    assert r.returncode == 1 and "recorded no file hashes" in r.stdout and "check --rebuild" in r.stdout
    r = run_cli("check", tmp_path / "a" / "bad", "--rebuild")
    assert r.returncode == 0, r.stdout

    def make_old_changed(old):
        make_old(old)
        m = trimesh.load(old / "jaw_right_swept.stl", force="mesh")
        m.apply_scale(1.01)                                    # a jaw of another shape
        m.export(old / "jaw_right_swept.stl")
    _tampered(out, tmp_path / "b", make_old_changed)
    r = run_cli("check", tmp_path / "b" / "bad", "--rebuild")
    assert r.returncode == 1
    assert "written by an older jawgen" in r.stdout and "re-run `jawgen design`" in r.stdout


@pytest.mark.slow
def test_verify_command(lever_out):
    pytest.importorskip("mujoco")
    out, _ = lever_out
    r = run_cli("verify", out / "design.json")
    assert r.returncode == 0, r.stdout + r.stderr
    v = json.loads((out / "verify.json").read_text())
    assert v["success"] is True and "toppling" in v and "full" in v


def test_no_design_exit_1(tmp_path):
    r = run_cli("design", "parts/no-grasp-plate.toml", "-o", tmp_path / "o", "--no-report")
    assert r.returncode == 1
    assert "rolling" in r.stdout
    d = json.loads((tmp_path / "o" / "design.json").read_text())
    assert d["feasible"] is False and d["reasons"]
    assert not list((tmp_path / "o").glob("jaw_*"))


def test_poses_json_contract():
    r = run_cli("poses", "parts/l-bracket.toml", "--json", "--no-design")
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert isinstance(rows, list) and rows
    assert all({"normal", "stable", "probability"} <= set(p) for p in rows)
    assert sum(p["probability"] for p in rows if p["stable"]) == pytest.approx(1.0)


def test_usage_error_exit_2():
    r = run_cli("design")
    assert r.returncode == 2 and "error" in r.stderr


@pytest.mark.slow
def test_mesh_part_end_to_end_with_3d_sweep(tmp_path):
    out = tmp_path / "boss"
    r = run_cli(
        "design", "parts/boss-lever.toml", "-o", out, "--no-report", "--sweep", "3d", "--no-robustness"
    )
    assert r.returncode == 0, r.stdout + r.stderr
    checks = json.loads((out / "checks.json").read_text())
    assert checks["ok"]
    c3 = [c for c in checks["checks"] if c["name"] == "body_clearance_3d"]
    assert len(c3) == 2 and all(c["ok"] for c in c3)
    # `jawgen check` rebuilds the swept jaws from the 3D sweep of the mesh design.json records (it compared
    # the 3D-cut STL with a 2D rebuild and failed every --sweep 3d folder before)
    doc = json.loads((out / "design.json").read_text())
    assert doc["sweep"] == "3d" and len(doc["part_mesh"]["faces"]) > 100
    r = run_cli("check", out, "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    res = json.loads(r.stdout)
    assert res["ok"] and sum(c["name"] == "body_clearance_3d" for c in res["checks"]) == 4  # files, as found

    def move(bad):
        import trimesh

        m = trimesh.load(bad / "jaw_left_swept.stl", force="mesh")
        m.apply_translation([0.0, 0.0, 0.2])
        m.export(bad / "jaw_left_swept.stl")
    r = _tampered(out, tmp_path, move)
    assert r.returncode == 1
    line = next(ln for ln in r.stdout.splitlines() if "jaw_left_swept.stl: moved/changed geometry" in ln)
    assert re.search(r"largest distance 0\.2(000)? mm", line), line


@pytest.mark.slow
def test_quiet_prints_the_one_line_result_and_a_mirrored_part_gets_its_assembly(tmp_path):
    """Issue 16.4: `-q` printed nothing; a clockwise target (solved mirrored) got no assembly.glb; the
    assembly held one jaw style only."""
    import trimesh

    out = tmp_path / "w"
    r = run_cli("design", "parts/wedge-rightward.toml", "-o", out, "--no-report", "--no-robustness", "-q")
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) == 1 and r.stdout.startswith("wedge-rightward: design found — dA = ")
    scene = trimesh.load(out / "assembly.glb")
    assert set(scene.graph.nodes_geometry) == {
        f"jaw_{side}_{style}" for side in ("right", "left") for style in ("tips", "swept")
    } | {"part_theta0", "part_thetad"}
    # the mirrored assembly holds the file's jaws: each node has the volume of the jaw file of its name
    for name in ("jaw_left_tips", "jaw_right_swept"):
        stl = trimesh.load(out / f"{name}.stl", force="mesh")
        assert scene.geometry[name].volume == pytest.approx(stl.volume, rel=1e-6)
        assert scene.geometry[name].is_watertight
    assert "assembly.glb" in json.loads((out / "design.json").read_text())["sha256"]


@pytest.mark.slow
def test_stroke_failures_name_their_jaw_and_style(tmp_path):
    """Issue 16.4: a stroke too short gave four identical failure lines."""
    part = tmp_path / "short-stroke.toml"
    part.write_text((ROOT_PARTS / "triangle.toml").read_text() + "\n[gripper]\nstroke = 5\n")
    r = run_cli("design", part, "-o", tmp_path / "o", "--no-report", "--no-robustness")
    assert r.returncode == 1
    lines = [ln for ln in r.stderr.splitlines() if "stroke" in ln]
    assert len(lines) == 4 and len(set(lines)) == 4, lines
    for side in ("right", "left"):
        for style in ("tips", "swept"):
            assert any(f"({side} jaw ({style}))" in ln for ln in lines), lines


@pytest.mark.parametrize("argv", [("analyze", "parts/triangle.toml", "--json"),
                                  ("poses", "parts/boss-lever.toml", "--json"),
                                  ("design", "parts/triangle.toml", "--json", "--no-report", "--jaws", "none",
                                   "--no-robustness", "-o", "{tmp}/o")])
@pytest.mark.slow   # a whole design (or pose table) through the CLI: quick selection stays quick
def test_a_closed_pipe_ends_quietly(argv, tmp_path):
    """Issue 16.4: `... --json | head -1` ended in "internal error: BrokenPipeError"; now exit 0, nothing
    said."""
    import os
    import subprocess
    import sys

    read_end, write_end = os.pipe()
    os.close(read_end)                                         # the reader is gone before the first byte
    try:
        p = subprocess.run(
            [sys.executable, "-m", "jawgen", *[a.format(tmp=tmp_path) for a in argv]],
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT_PARTS.parent,
            timeout=300,
        )
    finally:
        os.close(write_end)
    assert p.returncode in (0, 141), p.stderr
    assert "Error" not in p.stderr and "internal error" not in p.stderr, p.stderr


def test_verify_without_mujoco_writes_the_design_and_exits_2(tmp_path):
    """Issue 16.4: `design --verify` without MuJoCo exited 3 ("internal error") and wrote nothing."""
    import os
    import subprocess
    import sys

    fake = tmp_path / "no_mujoco" / "mujoco"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ImportError('No module named mujoco (test stand-in)')\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(fake.parent), str(ROOT_PARTS.parent)])}
    out = tmp_path / "o"
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "jawgen",
            "design",
            "parts/triangle.toml",
            "-o",
            str(out),
            "--verify",
            "--no-report",
            "--jaws",
            "none",
            "--no-robustness",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT_PARTS.parent,
        env=env,
        timeout=300,
    )
    assert p.returncode == 2, p.stdout + p.stderr
    assert "pip install -e '.[sim]'" in p.stderr and "internal error" not in p.stderr
    assert json.loads((out / "design.json").read_text())["feasible"] is True
    assert not (out / "verify.json").exists()


def test_install_command_outside_a_source_tree(tmp_path):
    from jawgen.sim import install_command

    assert install_command() == "pip install -e '.[sim]'"              # this checkout is a source tree
    (tmp_path / "site-packages" / "jawgen").mkdir(parents=True)
    assert install_command(package_dir=tmp_path / "site-packages" / "jawgen") == "pip install 'jawgen[sim]'"


@pytest.mark.slow   # a whole design (or pose table) through the CLI: quick selection stays quick
def test_design_pins_heights_and_picks_an_alternative(tmp_path):
    """Issue 16.3: reasons say "raise A", so the CLI sets heights: --d-A, --d-A-prime, --alternative K."""
    base = ("design", "parts/triangle.toml", "--no-report", "--jaws", "none", "--no-robustness", "--json")
    best = json.loads(run_cli(*base, "-o", tmp_path / "a").stdout)
    alt = best["alternatives"][1]
    r = run_cli(*base, "-o", tmp_path / "b", "--alternative", "2")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["tips"] == alt["tips"]
    r = run_cli(*base, "-o", tmp_path / "c", "--d-A", "5", "--d-A-prime", "1.5")
    doc = json.loads(r.stdout)
    assert r.returncode == 1 and not doc["feasible"]
    assert any("with dA = 5 mm and dA' = 1.5 mm" in x and "raise A" in x for x in doc["reasons"]), doc[
        "reasons"
    ]
    r = run_cli(*base, "-o", tmp_path / "d", "--d-A", "39.5")
    assert r.returncode == 0 and json.loads(r.stdout)["tips"]["d_A"] == 39.5
    r = run_cli(*base, "-o", tmp_path / "e", "--alternative", "99")
    assert r.returncode == 2 and "alternative: 99 is not one of the" in r.stderr


def test_target_edge_beyond_theta_n_names_the_edges_that_land(tmp_path):
    """Issue 16.3: `target_edge = 2` said only that it lands beyond θn; now which edges land on the way, and
    where."""
    text = (ROOT_PARTS / "videotape-lever.toml").read_text()
    part = tmp_path / "lever-e2.toml"
    part.write_text(re.sub(r"(?m)^target_angle = .*$", "target_edge = 2", text))
    r = run_cli("analyze", part)
    assert r.returncode == 2
    assert "the edges that land on the way are e6 at 37.05°, e5 at 126.87°" in r.stderr, r.stderr


@pytest.mark.slow   # a whole design through the CLI or the server (~3 s of CPU): quick selection stays quick
def test_design_reports_dropped_outline_points(tmp_path):
    """Issue 16.4: points the hull drops were reported by `analyze` only; now by design, design.json,
    report.html."""
    text = (ROOT_PARTS / "triangle.toml").read_text()
    part = tmp_path / "notched.toml"
    part.write_text(text.replace("outline = [[0, 0], [30, 0], [18, 40]]",
                                 "outline = [[0, 0], [15, 0], [30, 0], [18, 40], [16, 20]]"))
    out = tmp_path / "o"
    r = run_cli("design", part, "-o", out, "--jaws", "none", "--no-robustness")
    assert r.returncode == 0, r.stderr
    assert "note: 2 outline point(s) inside the convex hull or collinear were dropped" in r.stdout
    assert json.loads((out / "design.json").read_text())["dropped_points"] == 2
    assert (
        'id="dropped"' in (out / "report.html").read_text()
        and "2 outline point(s)" in (out / "report.html").read_text()
    )


@pytest.mark.parametrize(
    "argv",
    [
        ("analyze", "parts/triangle.toml"),
        ("-q", "analyze", "parts/triangle.toml"),
        (
            "design",
            "parts/triangle.toml",
            "--jaws",
            "none",
            "--no-report",
            "--no-robustness",
            "-o",
            "{tmp}/o",
        ),
    ],
)
def test_quiet_prints_one_line(argv, tmp_path):
    """Issue 16.4: `-q` printed nothing at all; its help says "print only errors and the result"."""
    r = run_cli(*[a.format(tmp=tmp_path) for a in argv], *(() if "-q" in argv else ("-q",)))
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) == 1 and r.stdout.startswith("triangle: "), r.stdout


class _Stream:
    def __init__(self, tty):
        self.tty, self.text = tty, ""

    def isatty(self):
        return self.tty

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_design_progress_bar_waits_then_draws_in_place_on_a_terminal_and_by_tenths_in_a_log():
    from jawgen.cli.design import progress_bar

    quiet = _Stream(tty=True)
    bar = progress_bar(quiet, delay=60.0)
    for k in range(1, 11):
        bar(k, 10, "right jaw: 3D clearance")
    assert quiet.text == ""  # a run shorter than the delay draws nothing
    tty = _Stream(tty=True)
    bar = progress_bar(tty, delay=0.0)
    for k in range(1, 101):
        bar(k, 100, "left jaw: 3D clearance")
    assert tty.text.count("\r") == 100 and tty.text.endswith("\n") and tty.text.count("\n") == 1
    assert "[########################] 100/100" in tty.text and "left jaw: 3D clearance" in tty.text
    log = _Stream(tty=False)
    bar = progress_bar(log, delay=0.0)
    for k in range(1, 101):
        bar(k, 100, "right jaw: 3D sweep")
    lines = log.text.splitlines()
    assert (
        "\r" not in log.text and 10 <= len(lines) <= 12 and lines[-1].startswith("[" + "#" * 24 + "] 100/100")
    )
