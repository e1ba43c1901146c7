"""Regenerate the README's pictures from a real run of the lever (both jaw styles, the full report).

    python docs/make_pictures.py          # writes docs/img/lever-graph.png and docs/img/lever-grasp.png

The pictures are the report's own figures (report.html's toppling graph and grasp strip), so the README shows
exactly what a user's `jawgen design parts/videotape-lever.toml` draws.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

from jawgen.part import load_part
from jawgen.pipeline import run
from jawgen.web.jobs import report_figure

HERE = Path(__file__).resolve().parent
PICTURES = {"graph": "lever-graph.png", "grasp": "lever-grasp.png"}


def main() -> None:
    part = load_part(HERE.parent / "parts" / "videotape-lever.toml")
    with tempfile.TemporaryDirectory() as tmp:
        res = run(part, Path(tmp) / "lever")
        if res.exit_code != 0:
            raise SystemExit(f"the lever's run exited {res.exit_code}: {res.messages}")
        html = (Path(tmp) / "lever" / "report.html").read_text(encoding="utf-8")
    for section, name in PICTURES.items():
        found = report_figure(html, section)
        if found is None:
            raise SystemExit(f"report.html has no {section} figure")
        (HERE / "img" / name).write_bytes(found[1])
        print(f"wrote docs/img/{name} ({len(found[1]) // 1024} KB)")


if __name__ == "__main__":
    main()
