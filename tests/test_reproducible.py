"""Tests for jawgen.reproducible: the date written files carry (SOURCE_DATE_EPOCH or a fixed epoch)."""

import datetime as dt
import subprocess
import sys
from pathlib import Path

import pytest

from jawgen.part import PartError
from jawgen.reproducible import FIXED_EPOCH, source_date

ROOT = Path(__file__).resolve().parent.parent
UTC = dt.timezone.utc


def test_source_date_is_the_fixed_epoch_unless_the_environment_gives_one():
    assert FIXED_EPOCH == dt.datetime(2000, 1, 1, tzinfo=UTC).timestamp()
    assert source_date({}) == source_date({"SOURCE_DATE_EPOCH": " "}) == dt.datetime(2000, 1, 1, tzinfo=UTC)
    when = dt.datetime(2023, 11, 14, 22, 13, 20, tzinfo=UTC)
    assert source_date({"SOURCE_DATE_EPOCH": "1700000000"}) == when
    assert source_date({"SOURCE_DATE_EPOCH": "0"}) == dt.datetime(1970, 1, 1, tzinfo=UTC)


def test_source_date_reads_os_environ_by_default(monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "86400")
    assert source_date() == dt.datetime(1970, 1, 2, tzinfo=UTC)
    monkeypatch.delenv("SOURCE_DATE_EPOCH")
    assert source_date().timestamp() == FIXED_EPOCH


@pytest.mark.parametrize("bad", ["abc", "-5", "1e9", "17.5", "0x10", "\u0661", "99999999999999999"])
def test_a_malformed_source_date_epoch_is_bad_input(bad):
    with pytest.raises(PartError, match="SOURCE_DATE_EPOCH: .*fix it or unset it") as info:
        source_date({"SOURCE_DATE_EPOCH": bad})
    assert info.value.field == "SOURCE_DATE_EPOCH"


def test_cli_refuses_a_malformed_source_date_epoch_with_exit_2(tmp_path):
    """Refused before any command runs (numpy's f2py, which scipy imports, fails on it with a traceback)."""
    env = {"SOURCE_DATE_EPOCH": "tomorrow", "PATH": "/usr/bin:/bin", "PYTHONPATH": str(ROOT)}
    part = str(ROOT / "parts" / "videotape-lever.toml")
    r = subprocess.run([sys.executable, "-m", "jawgen", "analyze", part], capture_output=True, text=True,
                       env=env, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().splitlines() == [
        "jawgen: error: SOURCE_DATE_EPOCH: must be a whole number of seconds since 1970-01-01 UTC, got "
        "'tomorrow': fix it or unset it"
    ]
