"""jawgen's exceptions, one hierarchy (the model: shapely/errors.py), and the constants every layer shares.

This module is the bottom layer: it imports nothing from jawgen, so the part model, the mechanics, the grasp
search and the CAD all take their errors and units from here without importing each other.

    JawgenError                     every error jawgen raises on purpose
    ├── PartError (ValueError)      bad input: `field` names the part-file field, the message says the fix
    ├── MeshError (ValueError)      an unusable mesh file or mesh argument: `field` names it
    ├── InfeasibleGeometry          the geometry cannot be built or placed (a jaw, a contact, a cut)
    └── MissingExtra (ModuleNotFoundError)   an optional dependency is missing: says which extra installs it

PartError and MeshError stay ValueErrors (and MissingExtra an ImportError) so that the `except` sites written
before this hierarchy keep working.  InfeasibleGeometry is a ValueError for the same reason, while the layers
that raise "cannot be built" as a bare ValueError today move to raising and catching it by type.
"""
from __future__ import annotations

from pathlib import Path

__all__ = ["JawgenError", "PartError", "MeshError", "InfeasibleGeometry", "MissingExtra", "install_command",
           "UNITS_MM"]

#: millimetres per unit of each accepted unit name (a part file's `units`).
UNITS_MM = {"mm": 1.0, "cm": 10.0, "in": 25.4, "m": 1000.0}


class JawgenError(Exception):
    """The base of every exception jawgen raises on purpose (catch it to tell jawgen's errors from bugs)."""


class PartError(JawgenError, ValueError):
    """Bad part input.  `field` names the part-file field, the message says what is wrong and how to fix
    it."""

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")


class MeshError(JawgenError, ValueError):
    """An unusable mesh file or mesh argument (jawgen.mesh).  `field` names the part-file field or argument
    (`mesh`, `com`, `initial_pose`, ...) so that a part file's loader can report it as that field's PartError;
    the message reads "field: what is wrong and the fix"."""

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")


class InfeasibleGeometry(JawgenError, ValueError):
    """The geometry cannot be built or placed: a jaw solid, a contact, a cut or a region that does not exist
    for these inputs.  A design step that meets it reports a failed check or an infeasible design, by this
    type (a ValueError from anywhere else is a bug and propagates)."""


class MissingExtra(JawgenError, ModuleNotFoundError):
    """An optional dependency is missing.  Raised when a feature that needs it is used (never on importing
    jawgen): "`what` needs `library` (the optional extra jawgen[extra]): install it with pip install -e
    '.[extra]'".
    `name` (ModuleNotFoundError's) is the missing module's top-level name, `extra` the extra that installs
    it."""

    def __init__(self, what: str, extra: str, module: str, library: str | None = None):
        self.extra = extra
        command = install_command(extra)
        super().__init__(f"{what} needs {library or module} (the optional extra jawgen[{extra}]): install it "
                         f"with {command}",
                         name=module)


def install_command(extra: str, package_dir=None) -> str:
    """The pip command that installs jawgen's optional `extra` here: editable in a source tree (a
    pyproject.toml beside the package folder `package_dir`, default this jawgen's), from the package index
    otherwise."""
    package_dir = Path(package_dir) if package_dir is not None else Path(__file__).resolve().parent
    source_tree = (package_dir.parent / "pyproject.toml").is_file()
    return f"pip install -e '.[{extra}]'" if source_tree else f"pip install 'jawgen[{extra}]'"
