"""jawgen's version, in a module that imports nothing, so every layer can import it at top level (the
package's `__init__` imports the layers, so they cannot take it from there).  pyproject.toml carries the same
number."""

__version__ = "0.1.0"
