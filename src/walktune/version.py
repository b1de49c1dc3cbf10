"""walktune's version: stated here once; pyproject.toml reads it (setuptools' dynamic version), and the
package, the CLI's --version and the provenance of results import it from here."""
from __future__ import annotations

__all__ = ["__version__", "version"]

__version__ = "0.1.0"


def version() -> str:
    """The version of this code (the installed package's metadata says the same: it is read from here)."""
    return __version__
