"""`jawgen verify DESIGN.json`: simulate a written design (needs the [sim] extra) and write verify.json beside
it."""
from __future__ import annotations

import sys
from pathlib import Path

from ..pipeline import write_json
from ..verify import verify_file
from ._output import EXIT_BAD_INPUT, emit_json, log

DESCRIPTION = (
    "Rigid-body simulation of the grasp in design.json: a toppling run (A and A') and a full run (all "
    "four tips, then a 2 cm lift). Writes verify.json beside it."
)


def cmd_verify(args) -> int:
    path = Path(args.design)
    if path.is_dir():
        path = path / "design.json"
    if not path.is_file():
        print(
            f"jawgen: error: design: no design.json at {path}; run `jawgen design PART` first",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    try:
        res = verify_file(path, simulate_with=args.simulate_with)
    except ImportError as exc:
        print(f"jawgen: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as exc:
        print(f"jawgen: error: design: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    write_json(path.parent / "verify.json", res)
    if args.json:
        emit_json(res)
    else:
        f = res["full"]
        word = "SUCCESS" if res["success"] else "FAILED"
        log(args, f"{res['part']}: {word} — toppling run reached {res['toppling']['final_angle_deg']:.2f}°, "
                  f"full run held at {f['final_angle_deg']:.2f}° (B first touch "
                  f"{_deg(f['first_touch_deg'].get('B'))}, B' {_deg(f['first_touch_deg'].get('B_prime'))}), "
                  f"{res['toppling']['wall_time_s'] + f['wall_time_s']:.2f} s", 0)
        for r in res["reasons"]:
            log(args, f"  - {r}", 0)
    return 0 if res["success"] else 1


def _deg(v):
    return "never" if v is None else f"{v:.2f}°"


def verify_arguments(v) -> None:
    v.add_argument("design", help="design.json (or the folder holding it)")
    v.add_argument("--simulate-with", choices=("capsules", "jaws"), default="capsules",
                   help="tips as capsules (default) or the generated swept jaws as convex pieces")
    v.add_argument("--json", action="store_true", help="print verify.json only")
