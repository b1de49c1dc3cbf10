"""The build's JSON records (WORK_DIR/status, verified, refine), read back checked.

Every record is written atomically (`walktune.config.write_text_atomic`),
so a record that is not a JSON object was damaged outside walktune (an
editor, a full disk before the atomic writes, another program): reading it
is a one-line ConfigError naming the file and what to do, never a
JSONDecodeError traceback.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from walktune.errors import ConfigError

__all__ = ["read_record"]


def read_record(path: str | os.PathLike, *, what: str, required: tuple[str, ...] = ()) -> dict[str, Any]:
    """The JSON object in `path` (a record of the build: `what` names it in
    the error, e.g. 'status record'), with every key of `required`; else a
    ConfigError "PATH: ...: delete it, the next build writes it again"."""
    p = Path(path)
    fix = "delete it, the next `walktune library` run writes it again"
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ConfigError(f"{os.fspath(path)}: a damaged {what} (not UTF-8 text); {fix}") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{os.fspath(path)}: a damaged {what} (not JSON: {exc.msg}, line {exc.lineno},"
                          f" column {exc.colno}); {fix}") from None
    except OSError as exc:
        raise ConfigError(f"{os.fspath(path)}: cannot read the {what}: {exc.strerror or exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{os.fspath(path)}: a damaged {what} (a JSON {type(data).__name__}, expected an"
                          f" object); {fix}")
    missing = [k for k in required if k not in data]
    if missing:
        raise ConfigError(f"{os.fspath(path)}: a damaged {what} (no {missing[0]!r}); {fix}")
    return data
