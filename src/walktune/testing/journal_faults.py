"""Journal corruptions for the tests and the soak: a TESTING HOOK only.

Each `Fault` turns the bytes of a good journal (one JSON record per line)
into a damaged one, the way a crash, a full disk, a bad copy or a foreign
tool does. `tail` faults damage only the last line (a writer or
`walktune storage repair` moves it aside, keeping every good record);
the others damage a line with good records after it (corruption in the
middle: every reader and `storage check` must name the line, nothing can
repair it). `newline` is the one fault readers take as it is (a complete
last record without its newline).
"""
from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["FAULTS", "Fault", "TAIL_FAULTS"]


@dataclass(frozen=True)
class Fault:
    """name; apply(good journal bytes) -> damaged bytes; tail: only the last
    line is bad (repairable); readable: readers take it as it is."""

    name: str
    apply: Callable[[bytes], bytes]
    tail: bool
    readable: bool = False


def _lines(data: bytes) -> list[bytes]:
    return data.rstrip(b"\n").split(b"\n")


def _join(lines: list[bytes]) -> bytes:
    return b"\n".join(lines) + b"\n"


def _first(lines: list[bytes], op_code: int) -> int:
    """The index of the first record with this op_code."""
    return next(i for i, line in enumerate(lines) if json.loads(line).get("op_code") == op_code)


def _without(line: bytes, key: str) -> bytes:
    record = json.loads(line)
    record.pop(key)
    return json.dumps(record).encode()


def _with(line: bytes, **fields) -> bytes:
    record = json.loads(line)
    record.update(fields)
    return json.dumps(record).encode()


def _middle(lines: list[bytes], i: int, bad: bytes) -> bytes:
    return _join(lines[:i] + [bad] + lines[i + 1:])


def _torn(data: bytes) -> bytes:
    lines = _lines(data)
    return _join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2]


def _state_index(lines: list[bytes]) -> int:
    return _first(lines, 6)  # SET_TRIAL_STATE_VALUES


FAULTS: tuple[Fault, ...] = (
    Fault("torn last record", _torn, tail=True),
    Fault("garbage last line", lambda d: d + b"garbage left by a bad copy\n", tail=True),
    Fault("unknown op_code, last", lambda d: d + b'{"op_code": 99, "worker_id": "w"}\n', tail=True),
    Fault("missing key, last", lambda d: d + b'{"op_code": 6, "worker_id": "w", "state": 1, "values": [1.0],'
          b' "datetime_complete": null}\n', tail=True),  # a trial's state, without its trial_id
    Fault("unknown op_code, middle", lambda d: _join(_lines(d)[:2] + [b'{"op_code": 99, "worker_id": "w"}']
                                                   + _lines(d)[2:]), tail=False),
    Fault("missing key, middle", lambda d: _middle(_lines(d), 0, _without(_lines(d)[0], "study_name")), tail=False),
    Fault("wrong state, middle", lambda d: _middle(_lines(d), _state_index(_lines(d)),
                                                   _with(_lines(d)[_state_index(_lines(d))], state=99)), tail=False),
    Fault("not an object, middle", lambda d: _join(_lines(d)[:1] + [b"[1, 2]"] + _lines(d)[1:]), tail=False),
    Fault("not JSON, middle", lambda d: _join(_lines(d)[:3] + [b"{not json"] + _lines(d)[3:]), tail=False),
    Fault("last newline missing", lambda d: d.rstrip(b"\n"), tail=True, readable=True),
)

#: The faults a writer repairs by itself (the soak applies them between its runs).
TAIL_FAULTS = tuple(f for f in FAULTS if f.tail and not f.readable)
