"""Shared fixtures: the shipped parts and a helper to run the CLI in-process or as a subprocess."""
from __future__ import annotations

import contextlib
import ctypes
import gc
import io
import logging
import os
import signal
import subprocess as _subprocess
import sys
import tempfile
import traceback
import warnings
from pathlib import Path

import numpy as np
import pytest

from jawgen.cli import main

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


def run_cli(*args, cwd=None, timeout=300, subprocess=False, env=None):
    """`jawgen ARGS` as a user runs it, in folder `cwd` (default: the checkout); a CompletedProcess (text).

    By default in this process: `jawgen.cli.main(ARGS)` with what a fresh `python -m jawgen` would see around
    it (`in_process_cli`), which saves the interpreter's and the libraries' start-up each call costs as a
    subprocess (0.4-0.7 s of CPU, measured). `subprocess=True` (or an `env`) runs the real `python -m jawgen`:
    for what only a new process shows (start-up imports, environment variables read at import time, pipes,
    signals, the interpreter's own exit). `timeout` (s) bounds the subprocess only."""
    argv = [str(a) for a in args]
    if subprocess or env is not None:
        return _subprocess.run([sys.executable, "-m", "jawgen", *argv], capture_output=True, text=True,
                               cwd=cwd or ROOT, timeout=timeout, env=env)
    return in_process_cli(argv, cwd or ROOT)


#: the warnings filters of a fresh interpreter without -W or PYTHONWARNINGS, first match first (Python 3.11's
#: `python -c "import warnings; print(warnings.filters)"`)
_FRESH_WARNING_FILTERS = (
    ("default", DeprecationWarning, "__main__"),
    ("ignore", DeprecationWarning, ""),
    ("ignore", PendingDeprecationWarning, ""),
    ("ignore", ImportWarning, ""),
    ("ignore", ResourceWarning, ""),
)


class _LastResort(logging.Handler):
    """What `logging.lastResort` prints in a fresh process (a WARNING or worse, its message alone, on stderr)
    for a record that meets no handler on its way to the root: pytest's own handlers on the root logger, which
    a fresh process does not have, do not count."""

    def __init__(self, stream):
        super().__init__(logging.WARNING)
        self.stream = stream

    def emit(self, record):
        logger = logging.getLogger(record.name)
        while logger is not None:
            if any(h is not self and not type(h).__module__.startswith("_pytest") for h in logger.handlers):
                return                                  # a library's own (Null)Handler: nothing printed
            logger = logger.parent if logger.propagate else None
        self.stream.write(record.getMessage() + "\n")


def _global_state() -> dict:
    """What a command must leave as it found it when run in-process (as a notebook calls the library)."""
    return {"cwd": os.getcwd(), "environ": dict(os.environ), "sys.path": list(sys.path),
            "root logger handlers": list(logging.getLogger().handlers),
            "root logger level": logging.getLogger().level,
            "signal handlers": {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)},
            "numpy errstate": np.geterr(),
            "garbage collector": (gc.isenabled(), gc.get_threshold(), gc.get_freeze_count()),
            "open matplotlib figures": _open_figures()}


def _open_figures() -> list:
    """The numbers of pyplot's open figures (none when pyplot is not loaded): a command that leaves one open
    leaks its memory in a notebook and, past 20, makes pyplot warn."""
    pyplot = sys.modules.get("matplotlib.pyplot")
    return [] if pyplot is None else pyplot.get_fignums()


_LIBC = ctypes.CDLL(None)


def in_process_cli(argv: list[str], cwd) -> _subprocess.CompletedProcess:
    """`jawgen.cli.main(argv)` run in folder `cwd` with its output captured, as a fresh process would show it:
    stdout and stderr both at Python level and at file-descriptor level (what a C library prints), Python's
    warnings with a fresh interpreter's filters printed to stderr, a logging record that meets no handler
    printed as logging's last resort does, an uncaught exception as a traceback with exit code 1, SystemExit
    as its code.  Fails (AssertionError) when the command leaves changed global state behind: the working
    folder (`cwd` at the end), the environment, sys.path, the root logger, signal handlers, numpy's error
    state (all restored first), pyplot's open figures."""
    before = _global_state()
    out, err = io.StringIO(), io.StringIO()
    fd_out, fd_err = tempfile.TemporaryFile(), tempfile.TemporaryFile()
    sys.stdout.flush(), sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    last_resort = _LastResort(err)

    def show(message, category, filename, lineno, file=None, line=None):
        err.write(warnings.formatwarning(message, category, filename, lineno, line))

    root = logging.getLogger()
    os.chdir(cwd)
    start = os.getcwd()
    try:
        os.dup2(fd_out.fileno(), 1), os.dup2(fd_err.fileno(), 2)
        root.addHandler(last_resort)
        with warnings.catch_warnings(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            warnings.resetwarnings()
            for action, category, module in reversed(_FRESH_WARNING_FILTERS):
                warnings.filterwarnings(action, category=category, module=module)
            warnings.showwarning = show
            try:
                code = main(argv)
            except SystemExit as exc:                   # argparse: --help, --version, usage errors
                code = exc.code
                if code is not None and not isinstance(code, int):
                    print(code, file=sys.stderr)
                    code = 1
            except Exception:                           # what the interpreter does with an uncaught one
                traceback.print_exc()
                code = 1
    finally:
        left = os.getcwd()
        root.removeHandler(last_resort)
        _LIBC.fflush(None)                              # a C library's buffered output, as a process's exit
        os.dup2(saved[0], 1), os.dup2(saved[1], 2)
        os.close(saved[0]), os.close(saved[1])
        os.chdir(before["cwd"])
    captured = []
    for f in (fd_out, fd_err):
        f.seek(0)
        captured.append(f.read().decode("utf-8", "replace"))
        f.close()
    after = _global_state()
    changed = ["the working folder"] * (left != start) + [k for k in before if before[k] != after[k]]
    if "environ" in changed:
        keys = sorted(k for k in {*before["environ"], *after["environ"]}
                      if before["environ"].get(k) != after["environ"].get(k))
        changed[changed.index("environ")] = f"environ ({', '.join(keys)})"
    if changed:
        os.environ.clear(), os.environ.update(before["environ"])
        sys.path[:] = before["sys.path"]
        root.handlers[:] = before["root logger handlers"]
        root.setLevel(before["root logger level"])
        for signum, handler in before["signal handlers"].items():
            signal.signal(signum, handler)
        np.seterr(**before["numpy errstate"])
        for num in set(after["open matplotlib figures"]) - set(before["open matplotlib figures"]):
            sys.modules["matplotlib.pyplot"].close(num)
    assert not changed, f"`jawgen {' '.join(argv)}` in-process changed {', '.join(changed)}"
    return _subprocess.CompletedProcess(["jawgen", *argv], 0 if code is None else code,
                                        out.getvalue() + captured[0], err.getvalue() + captured[1])


@pytest.fixture
def cli():
    return run_cli
