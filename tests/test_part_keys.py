"""Mistyped part-file keys (issue 17, item 3): unknown keys warn with the closest known key, `--strict` makes
them exit 2, an `[extra]` table and `x_` keys pass through silently; the batch records the warnings per
part."""
from __future__ import annotations

import csv

import pytest

from jawgen.part import load_part, part_from_dict

try:
    from .conftest import PARTS, run_cli
except ImportError:  # pragma: no cover
    from conftest import PARTS, run_cli

TRIANGLE = (PARTS / "triangle.toml").read_text(encoding="utf-8")


def _write(folder, name, text):
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def test_unknown_gripper_key_warns_and_strict_exits_2(tmp_path):
    path = _write(tmp_path, "tri.toml", TRIANGLE + "[gripper]\ntip_radus = 3\n")
    r = run_cli("analyze", path)
    assert r.returncode == 0, r.stderr
    assert "gripper.tip_radus" in r.stderr and "did you mean tip_radius?" in r.stderr
    s = run_cli("analyze", path, "--strict")
    assert s.returncode == 2 and "gripper.tip_radus" in s.stderr and "did you mean tip_radius?" in s.stderr
    d = run_cli("design", path, "--strict", "-o", tmp_path / "out", "--no-report")
    assert d.returncode == 2 and not (tmp_path / "out").exists()


def test_mistyped_target_angle_is_named_in_the_error(tmp_path):
    path = _write(tmp_path, "tri.toml", TRIANGLE.replace("target_angle = 45", "target_angl = 30"))
    r = run_cli("analyze", path)
    assert r.returncode == 2
    assert "target_angle" in r.stderr and "target_angl:" in r.stderr and "typo" in r.stderr


def test_extra_table_and_x_keys_are_silent(tmp_path):
    text = (
        TRIANGLE.replace("epsilon", 'x_colour = "red"\nepsilon')
        + "[gripper]\nx_cost = 3\n[extra]\nowner = 1\n"
    )
    path = _write(tmp_path, "tri.toml", text)
    for args in ((), ("--strict",)):
        r = run_cli("analyze", path, *args)
        assert r.returncode == 0 and "warning" not in r.stderr, r.stderr
    part = load_part(path)
    assert part.warnings == () and part.extra["extra"] == {"owner": 1} and part.extra["x_colour"] == "red"


@pytest.mark.parametrize("key, hint", [("tip_radus", "tip_radius"), ("angle_tol", "angle_tol_deg"),
                                       ("mount_spacng", "mount_spacing")])
def test_warnings_are_values_naming_the_closest_key(key, hint):
    base = load_part(PARTS / "triangle.toml")
    assert base.warnings == ()
    data = {"units": "mm", "outline": base.outline.tolist(), "com": base.com.tolist(), "thickness": 5,
            "mu_table": 0.3, "mu_tip": 0.1, "target_angle": 45, "gripper": {key: 1.0}, "colr": 1}
    part = part_from_dict(data)
    fields = [w.field for w in part.warnings]
    assert fields == ["colr", f"gripper.{key}"]
    assert (
        part.warnings[1].suggestion == f"gripper.{hint}"
        and f"did you mean {hint}?" in part.warnings[1].message
    )
    assert part.warnings[0].suggestion is None                 # nothing close to "colr"


@pytest.mark.slow   # two batches through the CLI (~4 s of CPU)
def test_batch_records_warnings_and_strict_makes_bad_input(tmp_path):
    parts = tmp_path / "parts"
    parts.mkdir()
    _write(
        parts, "a.toml", TRIANGLE.replace('name = "triangle"', 'name = "a"') + "[gripper]\ntip_radus = 3\n"
    )
    _write(parts, "b.toml", TRIANGLE.replace('name = "triangle"', 'name = "b"'))
    opts = ("--jaws", "none", "--no-report", "--no-robustness")
    r = run_cli("batch", parts, "-o", tmp_path / "out", *opts)
    assert r.returncode == 0, r.stderr
    rows = {
        row["file"]: row for row in csv.DictReader(open(tmp_path / "out" / "summary.csv", encoding="utf-8"))
    }
    assert "did you mean tip_radius?" in rows["a.toml"]["warnings"] and rows["a.toml"]["status"] == "ok"
    assert rows["b.toml"]["warnings"] == ""
    s = run_cli("batch", parts, "-o", tmp_path / "strict", *opts, "--strict")
    assert s.returncode == 2
    rows = {
        row["file"]: row
        for row in csv.DictReader(open(tmp_path / "strict" / "summary.csv", encoding="utf-8"))
    }
    assert rows["a.toml"]["status"] == "bad input" and "gripper.tip_radus" in rows["a.toml"]["message"]
    assert rows["b.toml"]["status"] == "ok" and not (tmp_path / "strict" / "a").exists()
