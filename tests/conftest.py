"""Shared fixtures: the shipped parts and a helper to run the CLI in-process or as a subprocess."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PARTS = ROOT / "parts"


def _import_every_jawgen_module() -> None:
    """Hypothesis (6.13x+) also draws constants found in the project's loaded modules, so which examples even
    a derandomized test sees depends on what earlier tests imported. Importing every jawgen module up front
    makes the examples the same in any test order, in one process or spread over xdist workers."""
    import importlib
    import pkgutil

    import jawgen

    for info in pkgutil.walk_packages(jawgen.__path__, "jawgen."):
        if info.name.endswith("__main__"):                # running it would start the command line
            continue
        try:
            importlib.import_module(info.name)
        except ImportError:  # an optional extra (mujoco, dask) that is not installed
            pass


_import_every_jawgen_module()


#: modules collected first, heaviest first (measured with `--durations`): with two xdist workers a long test
#: near the end of the run is a tail that only one core works on, while short tests at the end fill both cores
HEAVY_FIRST = (
    "test_fuzz.py",
    "test_verify.py",
    "test_batch.py",
    "test_sim.py",
    "test_sweep3d.py",
    "test_cli.py",
    "test_robust.py",
    "test_robust_io.py",
    "test_step.py",
    "test_report.py",
)
#: modules whose tests share an expensive module-scoped fixture (a design run, a server, a browser): each runs
#: on one xdist worker (`--dist loadgroup` in pyproject.toml), so the fixture is built once, not once per
#: worker
SHARED_FIXTURES = (
    "test_batch.py",
    "test_batch_dask_nofs.py",
    "test_browser.py",
    "test_checks.py",
    "test_cli.py",
    "test_drawing.py",
    "test_export.py",
    "test_interface.py",
    "test_profiles.py",
    "test_report.py",
    "test_robust_io.py",
    "test_serve.py",
    "test_solids.py",
    "test_step.py",
    "test_sweep3d.py",
)


@pytest.hookimpl(tryfirst=True)  # before xdist reads the groups (pytest-xdist < 3.6 does it in this hook)
def pytest_collection_modifyitems(config, items):
    """Order the modules (HEAVY_FIRST, then collection order; each module's tests keep theirs and stay
    together, so module fixtures are built once) and group the SHARED_FIXTURES modules' tests onto one worker
    each."""
    rank = {name: i for i, name in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # a stable sort
    for item in items:
        if item.path.name in SHARED_FIXTURES:
            item.add_marker(pytest.mark.xdist_group(item.path.stem))


def pytest_report_header(config):
    """The libraries' versions at the top of every run (CI runs the suite under the newest and the lowest)."""
    from jawgen.environment import library_versions

    return "jawgen on " + ", ".join(f"{k} {v or '-'}" for k, v in library_versions().items())


@pytest.fixture(scope="session")
def lever():
    import jawgen

    return jawgen.load_part(PARTS / "videotape-lever.toml")


def run_cli(*args, cwd=None, timeout=300):
    """Run `python -m jawgen ARGS` as a user would; returns CompletedProcess (text)."""
    return subprocess.run([sys.executable, "-m", "jawgen", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or ROOT, timeout=timeout)


@pytest.fixture
def cli():
    return run_cli
