"""ci/check_imports.py: jawgen's own imports against the layers, cycles and private names (issue 19), with a
ratchet (today's violations allowed, each line still occurring; nothing new). The detector is tested on a
small package written here, so that each kind of violation is known to be found."""
import importlib.util
import subprocess
import sys
import textwrap

from conftest import ROOT

SCRIPT = ROOT / "ci" / "check_imports.py"
_spec = importlib.util.spec_from_file_location("check_imports", SCRIPT)
check_imports = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(check_imports)


def test_the_repository_has_no_import_violation_beyond_the_allow_list():
    r = subprocess.run([sys.executable, str(SCRIPT)], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.startswith("check_imports: ") and "0 new, 0 stale" in r.stdout


def test_the_cli_package_and_the_folder_check_are_clean():
    _, found = check_imports.scan()
    assert not [v for v in found if v.split()[1].startswith(("jawgen.cli", "jawgen.folder_check"))], found
    assert not [v for v in check_imports.ALLOWED if "jawgen.cli" in v.split(" -> ")[0]]


def _package(tmp_path, files: dict):
    for name, text in files.items():
        path = tmp_path / "jawgen" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))
    return tmp_path


def test_each_kind_of_violation_is_found(tmp_path):
    root = _package(tmp_path, {
        "__init__.py": "",
        "part.py": "from .checks import Check\n_secret = 1\n",             # part imports a higher layer
        "checks.py": "from . import part\nCheck = part._secret\n",       # a private attribute; a cycle
        "mechanics/__init__.py": "",
        "mechanics/rolling.py": "def f():\n    from .. import part\n    return part\n",
        "mechanics/toppling.py": "from .rolling import _hidden\nfrom ..cli import _output\n",
        "cli/__init__.py": "from . import _output\nfrom ._output import log\n",   # its own private module
        "cli/_output.py": "def log():\n    pass\n",
        "batch.py": "import importlib\n\ndef warm(name):\n    importlib.import_module(name)\n",
    })
    graph, found = check_imports.scan(root)
    assert "cycle jawgen.checks, jawgen.part" in found
    assert "upward-import jawgen.part -> jawgen.checks" in found
    assert "private-attribute jawgen.checks -> jawgen.part._secret" in found
    assert "function-import jawgen.mechanics.rolling -> jawgen.part" in found
    assert "private-name jawgen.mechanics.toppling -> jawgen.mechanics.rolling:_hidden" in found
    assert "private-module jawgen.mechanics.toppling -> jawgen.cli._output" in found
    assert "upward-import jawgen.mechanics.toppling -> jawgen.cli._output" in found
    assert "dynamic-import jawgen.batch" in found
    assert not [v for v in found if v.split()[1] == "jawgen.cli"]
    assert graph["jawgen.cli"] == {"jawgen.cli._output"}


def test_the_ratchet_fails_on_a_new_violation_and_on_a_stale_entry():
    found = ["function-import a -> b", "cycle c, d"]
    allowed = ["function-import a -> b", "private-name e -> f:_g", "# a comment", ""]
    new, stale = check_imports.ratchet(found, allowed)
    assert new == ["cycle c, d"] and stale == ["private-name e -> f:_g"]


def test_no_function_is_over_80_lines(tmp_path):
    """ci/longest_functions.py over jawgen/: no function runs over 80 lines (issue 19: long functions split
    into named steps); and the measure counts a long function written into a module, so it can fail."""
    spec = importlib.util.spec_from_file_location("longest_functions", ROOT / "ci" / "longest_functions.py")
    longest = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(longest)
    assert [row for row in longest.function_lengths() if row[0] > 80] == []
    (tmp_path / "jawgen").mkdir()
    body = "".join(f"    x{k} = {k}\n" for k in range(85))
    (tmp_path / "jawgen" / "m.py").write_text(f"def long():\n{body}    return 0\n")
    assert longest.function_lengths(tmp_path)[0] == (87, "jawgen/m.py:1", "long")
