"""Shared fixtures: the shipped parts and a helper to run the CLI in-process or as a subprocess."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PARTS = ROOT / "parts"


def _import_every_jawgen_module() -> None:
    """Hypothesis (6.13x+) also draws constants found in the project's loaded modules, so which examples even a
    derandomized test sees depends on what earlier tests imported. Importing every jawgen module up front makes the
    examples the same in any test order, in one process or spread over xdist workers."""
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
