"""Every public command through the CLI, as a user runs it (subprocesses): analyze, plot-graph, design, check,
verify, poses; exit codes and output contracts (DESIGN.md)."""
import json

import pytest

import jawgen
from conftest import run_cli


def test_version_and_help():
    r = run_cli("--version")
    assert r.returncode == 0 and "jawgen" in r.stdout
    for cmd in ("analyze", "plot-graph", "design", "check", "verify", "poses", "batch"):
        h = run_cli(cmd, "--help")
        assert h.returncode == 0 and "usage" in h.stdout.lower(), cmd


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


def test_check_command(lever_out):
    out, _ = lever_out
    r = run_cli("check", out, "--json")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["ok"] and any(c["name"] == "file_matches_design" for c in res["checks"])


def test_check_command_catches_a_tampered_file(lever_out, tmp_path):
    import shutil

    out, _ = lever_out
    bad = tmp_path / "bad"
    shutil.copytree(out, bad)
    import trimesh

    m = trimesh.load(bad / "jaw_right_tips.stl", force="mesh")
    m.apply_scale(1.01)
    m.export(bad / "jaw_right_tips.stl")
    r = run_cli("check", bad)
    assert r.returncode == 1 and "file_matches_design" in r.stdout
    assert "written by" not in r.stdout                        # same version: no hint


def test_check_names_the_version_that_wrote_an_old_folder(lever_out, tmp_path):
    """design.json records the jawgen version; a folder from another version whose jaws differ gets a hint."""
    import shutil

    import trimesh

    out, _ = lever_out
    assert json.loads((out / "design.json").read_text())["jawgen_version"] == jawgen.__version__
    old = tmp_path / "old"
    shutil.copytree(out, old)
    doc = json.loads((old / "design.json").read_text())
    del doc["jawgen_version"]                                  # as folders written before it was recorded
    (old / "design.json").write_text(json.dumps(doc))
    m = trimesh.load(old / "jaw_right_swept.stl", force="mesh")
    m.apply_scale(1.01)                                        # a jaw of another shape
    m.export(old / "jaw_right_swept.stl")
    r = run_cli("check", old)
    assert r.returncode == 1
    assert "written by an older jawgen" in r.stdout and "re-run `jawgen design`" in r.stdout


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


def test_mesh_part_end_to_end_with_3d_sweep(tmp_path):
    out = tmp_path / "boss"
    r = run_cli("design", "parts/boss-lever.toml", "-o", out, "--no-report", "--sweep", "3d", "--no-robustness")
    assert r.returncode == 0, r.stdout + r.stderr
    checks = json.loads((out / "checks.json").read_text())
    assert checks["ok"]
    c3 = [c for c in checks["checks"] if c["name"] == "body_clearance_3d"]
    assert len(c3) == 2 and all(c["ok"] for c in c3)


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
    from jawgen.cli_design import progress_bar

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
    assert "\r" not in log.text and 10 <= len(lines) <= 12 and lines[-1].startswith("[" + "#" * 24 + "] 100/100")
