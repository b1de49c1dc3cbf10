"""An exported entry of the library read back: its gains and its 'library' provenance."""
from __future__ import annotations

import os
from typing import Any

from walktune.controller.gains import Gains

__all__ = ["load_entry"]


def load_entry(path: str | os.PathLike) -> tuple[Any, dict[str, Any]]:
    """(gains, the 'library' provenance: speed, figures, checks, command, ...) of an exported entry."""
    gains, provenance = Gains.load_with_provenance(path)
    return gains, dict(provenance.get("library", {}))
