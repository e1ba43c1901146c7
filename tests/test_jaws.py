"""jaws.build_and_check's error contract (issue 19): a jaw that cannot be built (`InfeasibleGeometry` from the
CAD) is a failed check in checks.json and leaves no jaw files; any other exception is a bug and propagates."""
from __future__ import annotations

import json

import pytest

import jawgen
from jawgen import jaws
from jawgen.cad import profiles
from jawgen.errors import InfeasibleGeometry


@pytest.fixture(scope="module")
def lever_design(lever):
    return jawgen.design(lever)


def test_infeasible_profile_is_a_failed_check(lever_design, tmp_path, monkeypatch):
    def cannot(inputs):
        raise InfeasibleGeometry(f"{inputs.side} jaw (tips): the sweep cuts through the whole block")

    monkeypatch.setattr(profiles, "tips_profile", cannot)
    built = jaws.build_and_check(lever_design, tmp_path, styles=("tips",), fail_fast=True)
    assert not built.checks.ok and built.files == ["checks.json"]
    report = json.loads((tmp_path / "checks.json").read_text(encoding="utf-8"))
    failed = [c for c in report["checks"] if not c["ok"]]
    assert [c["name"] for c in failed] == ["profile", "profile"]
    assert {c["where"]["label"] for c in failed} == {"right jaw (tips)", "left jaw (tips)"}
    assert "cuts through the whole block" in failed[0]["message"]
    assert any("profile (right jaw (tips))" in f for f in built.failures)
    assert not list(tmp_path.glob("jaw_*"))


def test_a_bug_in_a_profile_propagates(lever_design, tmp_path, monkeypatch):
    def bug(inputs):
        raise ValueError("a bug, not a geometry that cannot be built")

    monkeypatch.setattr(profiles, "tips_profile", bug)
    with pytest.raises(ValueError, match="a bug"):
        jaws.build_and_check(lever_design, tmp_path, styles=("tips",), fail_fast=True)
