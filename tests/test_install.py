"""What an installed jawgen carries (issue 14): the shipped parts by name (`jawgen parts`, `jawgen design
NAME`), `jawgen --version` with the libraries' versions, a wheel that holds every module and shipped part, and
the dependency policy (pyproject's lower bounds are what CI installs as lowest)."""
import subprocess
import sys
import zipfile

import pytest
from conftest import PARTS, ROOT, run_cli

from jawgen import cli
from jawgen.cli import analyze as cli_analyze
from jawgen.environment import LIBRARIES
from jawgen.part import part_file, shipped_parts


def test_version_names_every_library_python_and_platform():
    r = run_cli("--version")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("jawgen ")
    for name in LIBRARIES + ("python", "platform", "parts"):
        assert any(ln.split()[0] == name for ln in lines[1:]), name
    assert f"numpy       {__import__('numpy').__version__}" in r.stdout


def test_internal_error_points_to_version(monkeypatch, capsys):
    def broken(path, strict):
        raise RuntimeError("boom")

    # what `jawgen analyze` loads its part with
    monkeypatch.setattr(cli_analyze, "load_part_checked", broken)
    assert cli.main(["analyze", "videotape-lever"]) == 3
    err = capsys.readouterr().err
    assert "internal error: RuntimeError: boom" in err and "jawgen --version" in err


def test_shipped_parts_are_the_parts_folder():
    assert list(shipped_parts().items()) == sorted((p.stem, p.resolve()) for p in PARTS.glob("*.toml"))


def test_parts_lists_every_shipped_part():
    r = run_cli("parts")
    assert r.returncode == 0, r.stderr
    names = [ln.split()[0] for ln in r.stdout.splitlines() if ln.strip()]
    assert names == sorted(p.stem for p in PARTS.glob("*.toml"))
    assert "videotape-lever  cm  outline" in r.stdout and "boss-lever       mm  mesh" in r.stdout


def test_a_shipped_part_by_name_from_any_folder(tmp_path):
    r = run_cli("analyze", "videotape-lever", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert '"target_angle_deg": 37.0' in r.stdout
    out = tmp_path / "tri"
    r = run_cli("design", "triangle.toml", "--jaws", "none", "--no-report", "--no-robustness", "-o", out,
                cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (out / "design.json").is_file()


def test_a_file_wins_over_a_shipped_name(tmp_path):
    (tmp_path / "triangle").write_text("units = 'mm'\n")      # a file of that name: it is what is read
    r = run_cli("analyze", "triangle", cwd=tmp_path)
    assert r.returncode == 2 and "missing required field" in r.stderr


def test_an_unknown_name_exits_2_naming_the_closest_parts(tmp_path):
    r = run_cli("design", "videotap-levr", cwd=tmp_path)
    assert r.returncode == 2
    assert "no part file at videotap-levr" in r.stderr
    assert "closest shipped parts: videotape-lever" in r.stderr
    with pytest.raises(Exception, match="closest shipped parts: triangle"):
        part_file(tmp_path / "triangel.toml")


@pytest.mark.slow   # a whole design through the CLI or the server (~3 s of CPU): quick selection stays quick
def test_parts_copy_writes_the_part_and_its_mesh_then_refuses_to_overwrite(tmp_path):
    r = run_cli("parts", "copy", "boss-lever", tmp_path / "mine")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "mine" / "boss-lever.toml").read_bytes() == (PARTS / "boss-lever.toml").read_bytes()
    mesh = "meshes/boss-lever.stl"
    assert (tmp_path / "mine" / mesh).read_bytes() == (PARTS / mesh).read_bytes()
    again = run_cli("parts", "copy", "boss-lever", tmp_path / "mine")
    assert again.returncode == 2 and "already exist" in again.stderr
    r = run_cli("parts", "copy", "videotape-lever", cwd=tmp_path)                # default: the current folder
    assert r.returncode == 0 and (tmp_path / "videotape-lever.toml").is_file()
    r = run_cli("analyze", tmp_path / "mine" / "boss-lever.toml")               # the copy works on its own
    assert r.returncode == 0, r.stderr
    bad = run_cli("parts", "copy", "hexagn", tmp_path)
    assert bad.returncode == 2 and "closest shipped parts: hexagon" in bad.stderr


@pytest.mark.slow
def test_the_wheel_holds_every_module_and_every_shipped_part(tmp_path):
    """`pip wheel .` (what a user installs) carries jawgen's modules and parts/ as jawgen/shipped_parts/."""
    pip = [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "-q", "-w", str(tmp_path)]
    r = subprocess.run(pip, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    (wheel,) = tmp_path.glob("jawgen-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    modules = {p.relative_to(ROOT).as_posix() for p in (ROOT / "jawgen").rglob("*.py")}
    assert modules - names == set(), "modules missing from the wheel: add their package to pyproject.toml"
    shipped = {"jawgen/shipped_parts/" + p.relative_to(PARTS).as_posix()
               for p in PARTS.rglob("*") if p.is_file() and p.suffix in (".toml", ".stl")}
    assert len(shipped) >= 12 and shipped - names == set()
    static = {
        p.relative_to(ROOT).as_posix() for p in (ROOT / "jawgen" / "web" / "static").rglob("*") if p.is_file()
    }
    assert static and static - names == set(), "the web page's files are package data (pyproject.toml)"


def test_every_folder_of_the_package_is_listed_in_packages():
    """Each folder the wheel takes files from (modules or data: web/static, the parts' meshes and grippers) is
    in pyproject's `packages` (setuptools warns at install about a folder Python could import that is not)."""
    import tomllib

    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    source = {name: ROOT / folder for name, folder in setuptools["package-dir"].items()}
    source.setdefault("jawgen", ROOT / "jawgen")
    folders = set()
    for name, top in source.items():
        for f in top.rglob("*"):
            if f.is_file() and "__pycache__" not in f.parts and not f.name.startswith("."):
                rel = f.parent.relative_to(top).parts
                folders.add(".".join((name, *rel)))
    assert folders - set(setuptools["packages"]) == set(), "add these folders to pyproject's packages"


def _requirements():
    """{name: (lower, upper)} of every bounded requirement in pyproject.toml (runtime and extras)."""
    import re

    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = project["dependencies"] + [r for extra in project["optional-dependencies"].values() for r in extra]
    bounds = {}
    for req in reqs:
        m = re.fullmatch(r"([A-Za-z0-9_.-]+)(?:\[[^]]*\])?>=([0-9.]+),<([0-9.]+)", req.split(";")[0].strip())
        if m:
            bounds[m.group(1).lower()] = (m.group(2), m.group(3))
        else:
            assert "python_version" in req, f"{req}: every dependency needs a lower and an upper bound"
    return bounds


def _release(version: str) -> tuple:
    """"1.24.0" -> (1, 24): the release numbers without trailing zeros."""
    parts = [int(x) for x in version.split(".")]
    while parts and parts[-1] == 0:
        parts.pop()
    return tuple(parts)


def test_every_lower_bound_is_what_ci_installs_as_lowest():
    """The dependency policy (README): each lower bound is pinned in ci/constraints-lowest.txt (CI's
    lowest)."""
    text = (ROOT / "ci/constraints-lowest.txt").read_text()
    pins = dict(ln.split("==") for ln in text.splitlines() if "==" in ln and not ln.startswith("#"))
    pins = {k.lower(): v for k, v in pins.items()}
    for name, (lower, upper) in _requirements().items():
        assert name in pins, f"{name} has no pin in ci/constraints-lowest.txt"
        assert _release(pins[name]) == _release(lower), f"{name}: pyproject >={lower}, CI tests {pins[name]}"
        assert _release(lower) < _release(upper)
