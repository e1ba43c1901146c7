"""Every shipped part file designs, or the README says why it is there (issue 16.4): the README's table of
shipped parts is read and compared with what `jawgen.design` gives for each file in parts/."""
import re
from pathlib import Path

import pytest

import jawgen
from jawgen.grasp.search import design

ROOT = Path(__file__).resolve().parents[1]


def readme_parts() -> dict:
    """{file name: (designs: bool, why)} from the README's "part file | design | why it is there" table."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    head = text.index("| part file | design | why it is there |")
    rows = {}
    for line in text[head:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        name, verdict, why = (c.strip() for c in line.strip("|").split("|"))
        assert verdict in ("yes", "no"), line
        rows[re.fullmatch(r"`(.+)`", name).group(1)] = (verdict == "yes", why)
    return rows


def test_the_readme_lists_every_shipped_part_and_no_other():
    assert set(readme_parts()) == {p.name for p in (ROOT / "parts").glob("*.toml")}


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "parts").glob("*.toml")))
def test_each_shipped_part_does_what_the_readme_says(name):
    designs, why = readme_parts()[name]
    d = design(jawgen.load_part(ROOT / "parts" / name))
    assert d.feasible is designs, (
        f"README says {name} {'designs' if designs else 'has no design'}: {d.reasons}"
    )
    assert why
    if not designs:                                   # the reasons a user reads say where it fails
        assert d.reasons and all(r.strip() for r in d.reasons)
