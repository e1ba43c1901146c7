"""The shipped parts against their golden dump (tests/golden.py): the same designs, check verdicts and jaw
volumes under every library version CI installs (manifold3d 3.5 and 4.x among them).  Regenerate the dump
after an intended change with `python -m tests.golden --update`."""
import copy

import golden
import pytest

GOLDEN = golden.load_golden()


def test_every_shipped_part_has_a_golden_record():
    assert sorted(GOLDEN) == golden.shipped_names(), "run `python -m tests.golden --update`, review the diff"


#: in the quick selection: the lever (a design, its jaws and checks), l-bracket (a mesh part) and the plate
#: (no design); each other part takes 4-6 s of CPU and runs with the slow tests (CI runs every one)
QUICK = ("videotape-lever", "l-bracket", "no-grasp-plate")


@pytest.mark.parametrize("name", [n if n in QUICK else pytest.param(n, marks=pytest.mark.slow)
                                  for n in golden.shipped_names()])
def test_shipped_part_matches_golden(name):
    got = golden.dump_part(name)
    diffs = golden.part_differences(name, GOLDEN.get(name, {}), got)
    assert not diffs, "\n".join(diffs[:30] + ["(intended? `python -m tests.golden --update`)"])


def test_comparison_sees_changes_beyond_the_tolerances():
    want = GOLDEN["videotape-lever"]
    assert golden.part_differences("videotape-lever", want, copy.deepcopy(want)) == []
    moved = copy.deepcopy(want)
    moved["design"]["tips.d_A"] *= 1 + 1e-8                                   # beyond 1e-9 relative
    moved["design"]["margins.early_touch_clearance"] += 1e-4                  # cm: 1 µm, inside 2 µm
    jaw = sorted(moved["jaw_volumes_mm3"])[0]
    moved["jaw_volumes_mm3"][jaw] *= 1 + 5e-5                                 # inside 1e-4 relative
    first_check = sorted(moved["checks"])[0]
    moved["checks"][first_check] = not moved["checks"][first_check]
    del moved["design"]["margins.toppling"]
    diffs = golden.part_differences("videotape-lever", want, moved)
    assert [d.split(":")[0] for d in diffs] == [
        f"videotape-lever/checks/{first_check}", "videotape-lever/design/margins.toppling",
        "videotape-lever/design/tips.d_A"]
