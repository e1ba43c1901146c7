"""Shared fixtures: the shipped parts and a helper to run the CLI in-process or as a subprocess."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PARTS = ROOT / "parts"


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
