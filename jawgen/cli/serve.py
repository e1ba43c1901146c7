"""`jawgen serve`: the design tool in a browser (the optional extra [web]; jawgen/web, docs/serve.md)."""
from __future__ import annotations

import sys
from pathlib import Path

from ..errors import MissingExtra
from ..web.app import Settings, require_web, serve
from ._output import EXIT_BAD_INPUT, EXIT_OK

DESCRIPTION = ("A local web app: pick, upload or draw a part (or upload a mesh and pick its poses), run the "
               "design, see the report's figures, the jaws in 3D, download the output folder as a zip. Binds "
               "127.0.0.1 unless --host.")


def cmd_serve(args) -> int:
    """Run the server (web.app.serve); exit 2 on a bad flag or without the [web] extra (how to install it).
    starlette and uvicorn are imported here (`require_web`), not when the CLI starts."""
    try:
        require_web()
    except MissingExtra as exc:  # the [web] extra is not installed: say how to install it
        print(f"jawgen: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.port < 0 or args.port > 65535 or args.max_upload_mb <= 0 or args.workers < 1:
        print("jawgen: error: --port must be 0..65535, --max-upload-mb > 0, --workers >= 1", file=sys.stderr)
        return EXIT_BAD_INPUT
    shipped = Path(__file__).resolve().parent.parent.parent / "parts"
    settings = Settings(root=Path(args.jobs_dir), max_upload=int(args.max_upload_mb * (1 << 20)),
                        workers=args.workers, parts_dir=Path(args.parts) if args.parts else shipped)
    serve(settings, host=args.host, port=args.port, open_browser=args.open)
    return EXIT_OK


def serve_arguments(s) -> None:
    s.add_argument("--port", type=int, default=8765, help="port (default 8765)")
    s.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1; others warn)")
    s.add_argument("--open", action="store_true", help="open the page in a browser")
    s.add_argument("--jobs-dir", default="out/serve", help="folder of the job folders (default out/serve)")
    s.add_argument("--max-upload-mb", type=float, default=20.0, help="largest upload (default 20 MB)")
    s.add_argument("--workers", type=int, default=2, help="design processes (default 2)")
    s.add_argument("--parts", help="folder of the shipped parts to list (default the repository's parts/)")
