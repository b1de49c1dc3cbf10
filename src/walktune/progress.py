"""Progress on stderr, one rule for every command (tqdm underneath).

- On a terminal: tqdm's live bar, redrawn in place.
- Piped or redirected (a log file, CI): plain lines, never a carriage
  return. A line when the work starts, then at a finished run or trial once
  at least `LOG_INTERVAL` s have passed since the last line, and a last line
  when the work ends, e.g.::

      speed range: 4/12 runs [00:10 elapsed, 00:20 left]

`progress_bar` returns a tqdm object either way (`update`, `set_postfix_str`,
`close`, usable as a context manager), so callers do not branch.
"""
from __future__ import annotations

import re
import sys
from typing import Any, TextIO

from tqdm.std import tqdm

__all__ = ["progress_bar", "is_terminal", "LOG_INTERVAL", "LINE_FORMAT"]

#: Least time between two progress lines when the output is not a terminal, s.
LOG_INTERVAL = 5.0

#: The text of a progress line when piped (tqdm's bar_format fields).
LINE_FORMAT = "{desc}: {n_fmt}/{total_fmt} {unit}s [{elapsed} elapsed, {remaining} left{postfix}]"


def is_terminal(stream: Any) -> bool:
    """True when `stream` is an open terminal."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed file
        return False


class _LineStream:
    """A file for tqdm that turns each status it writes ('\\r' + text +
    padding) into one line of text, and drops the empty clears; a line equal
    to the previous one is not repeated."""

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream
        self._last = ""

    def write(self, text: str) -> int:
        for piece in re.split(r"[\r\n]", str(text)):
            piece = piece.rstrip()
            if piece and piece != self._last:
                self._stream.write(piece + "\n")
                self._last = piece
        self.flush()
        return len(text)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except (AttributeError, ValueError):
            pass

    def isatty(self) -> bool:
        return False


def progress_bar(*, total: int | None, desc: str, unit: str = "run", enabled: bool = True, initial: int = 0,
                 leave: bool = False, stream: TextIO | None = None, interval: float = LOG_INTERVAL) -> Any:
    """A progress indicator over `total` items (runs, trials) on `stream`
    (default: sys.stderr), following the module's rule.

    desc: what is being counted ("speed range", a study's name); unit: the
    singular noun ("run", "trial"); enabled: False gives a silent bar;
    initial: items already done (a resumed study); leave: keep the finished
    bar on a terminal (a piped log always keeps its last line); interval: s
    between piped lines.
    """
    stream = sys.stderr if stream is None else stream
    if not enabled:
        return tqdm(total=total, initial=initial, desc=desc, unit=unit, disable=True)
    if is_terminal(stream):
        # deferred: the notebook-aware tqdm.auto (~25 ms more) only for a live bar on a terminal
        from tqdm.auto import tqdm as live_tqdm

        return live_tqdm(total=total, initial=initial, desc=desc, unit=unit, leave=leave, file=stream,
                         dynamic_ncols=True)
    return tqdm(total=total, initial=initial, desc=desc, unit=unit, leave=True, file=_LineStream(stream),
                mininterval=interval, maxinterval=max(interval, 10.0), miniters=1, bar_format=LINE_FORMAT,
                ascii=True)
