"""What jawgen runs on: its version, the libraries' versions, Python and the platform (`jawgen --version`),
so that a bug report carries them."""
from __future__ import annotations

import platform
import sys
from importlib import metadata

from ._version import __version__
from .part import shipped_parts

__all__ = ["LIBRARIES", "library_versions", "version_report"]

#: the distributions jawgen imports (pyproject.toml), the optional ones last.
LIBRARIES = ("numpy", "scipy", "shapely", "trimesh", "manifold3d", "ezdxf", "matplotlib", "networkx",
             "mujoco", "dask")


def library_versions() -> dict[str, str | None]:
    """{distribution: installed version, or None when it is not installed}, read from the installed metadata
    (nothing is imported)."""
    found = {}
    for name in LIBRARIES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = None
    return found


def version_report() -> str:
    """Multi-line text: jawgen's version, every library's version ("not installed"), Python, the platform and
    where the shipped parts are."""
    parts = shipped_parts()
    lines = [f"jawgen {__version__}"]
    lines += [f"  {name:<11} {v or 'not installed'}" for name, v in library_versions().items()]
    lines += [f"  {'python':<11} {platform.python_version()} ({sys.executable})",
              f"  {'platform':<11} {platform.platform()}",
              f"  {'parts':<11} {len(parts)} shipped in {next(iter(parts.values())).parent}" if parts else
              f"  {'parts':<11} none found (reinstall jawgen)"]
    return "\n".join(lines)
