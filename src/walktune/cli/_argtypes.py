"""The argument types of the command line: each turns an option's text into a
value or a one-line usage error (argparse: exit 2), before any heavy work.

Counts (positive_int, worker_count), seeds, finite and bounded numbers,
simulated times and steps, pushes T:DUR:FX[:FY], frame sizes WxH, enum
choices (`enum_choices`), and the action of a deprecated option spelling
(`DeprecatedAlias`). Nothing here imports numpy, casadi or the simulator:
`walktune --help` imports every cli module.
"""
from __future__ import annotations

import argparse
import math
import sys
from enum import StrEnum
from typing import Any

__all__ = [
    "FRAME_SIDE",
    "MAX_SEED",
    "DeprecatedAlias",
    "duration_s",
    "enum_choices",
    "finite_float",
    "frame_size",
    "nonnegative_float",
    "positive_float",
    "positive_int",
    "push_spec",
    "seed_int",
    "step_s",
    "worker_count",
]


def _parse(text: str, convert: Any, noun: str) -> Any:
    """convert(text), or a usage error "expected {noun}, got 'text'"."""
    try:
        return convert(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {noun}, got {text!r}") from None


def positive_int(text: str) -> int:
    """A whole number >= 1 (counts: workers, trials, runs)."""
    value = _parse(text, int, "a whole number")
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def worker_count(text: str) -> int:
    """A number of worker processes: 1 to `walktune.processes.max_workers()`."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.processes import workers_problem

    value = _parse(text, int, "a whole number")
    problem = workers_problem(value)
    if problem is not None:
        raise argparse.ArgumentTypeError(f"{problem}, got {text!r}")
    return value


#: The largest seed of the command line (numpy's 32-bit seeds: 0 to 2**32 - 1).
MAX_SEED = 2 ** 32 - 1


def seed_int(text: str) -> int:
    """A seed: a whole number from 0 to MAX_SEED (numpy refuses a negative one)."""
    value = _parse(text, int, "a whole number")
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"expected a seed from 0 to {MAX_SEED}, got {text!r}")
    return value


def finite_float(text: str) -> float:
    """A finite number (rejects nan, inf)."""
    value = _parse(text, float, "a number")
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _float_above(text: str, bound: float, *, strict: bool) -> float:
    value = finite_float(text)
    if value < bound or (strict and value == bound):
        raise argparse.ArgumentTypeError(f"expected a number {'>' if strict else '>='} {bound:g}, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    return _float_above(text, 0.0, strict=True)


def nonnegative_float(text: str) -> float:
    """A finite number >= 0."""
    return _float_above(text, 0.0, strict=False)


def duration_s(text: str) -> float:
    """A simulated time, s: > 0 and at most `walktune.sim.run_length.MAX_DURATION`."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.sim.run_length import MAX_DURATION

    value = positive_float(text)
    if value > MAX_DURATION:
        raise argparse.ArgumentTypeError(f"expected at most {MAX_DURATION:g} s of simulated time (the paper's runs"
                                         f" are 10-25 s), got {text!r}")
    return value


def step_s(text: str) -> float:
    """A fixed integration step, s: at least `walktune.sim.run_length.MIN_DT`."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.sim.run_length import MIN_DT

    value = positive_float(text)
    if value < MIN_DT:
        raise argparse.ArgumentTypeError(f"expected a step of at least {MIN_DT:g} s (the default is 2 ms),"
                                         f" got {text!r}")
    return value


def push_spec(text: str) -> tuple[float, float, float, float]:
    """T:DUR:FX[:FY] -> (t_start s, duration s, fx N, fy N)."""
    parts = text.split(":")
    if len(parts) not in (3, 4):
        raise argparse.ArgumentTypeError(f"expected T:DUR:FX or T:DUR:FX:FY (s, s, N, N), got {text!r}")
    values = []
    for label, part in zip(("T", "DUR", "FX", "FY"), parts):
        try:
            value = float(part)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: {label} = {part!r} is not a number") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r}: {label} = {part!r} is not a finite number")
        values.append(value)
    if values[0] < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: the push cannot start before t = 0")
    if values[1] <= 0:
        raise argparse.ArgumentTypeError(f"{text!r}: the push duration must be > 0")
    if len(values) == 3:
        values.append(0.0)
    return tuple(values)  # type: ignore[return-value]


#: The frame sizes accepted by --size, pixels (each side).
FRAME_SIDE = (64, 4096)


def frame_size(text: str) -> tuple[int, int]:
    """WxH -> (width, height) pixels, each side from 64 to 4096."""
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels such as 800x500, got {text!r}")
    w, h = (int(p) for p in parts)
    lo, hi = FRAME_SIDE
    if not (lo <= w <= hi and lo <= h <= hi):
        raise argparse.ArgumentTypeError(f"expected each side from {lo} to {hi} pixels, got {text!r}")
    return w, h


def enum_choices(enum: type[StrEnum], *extra: str) -> dict[str, Any]:
    """`type=` and `choices=` of an option whose values are the members of
    `enum` (and the plain strings `extra`): the choices are the enum's values,
    and a parsed value is the enum member (an unknown one stays text, so that
    argparse's "invalid choice ... did you mean" names it)."""
    values = {m.value: m for m in enum}

    def parse(text: str) -> StrEnum | str:
        return values.get(text, text)

    parse.__name__ = enum.__name__  # argparse's messages name the type
    return {"type": parse, "choices": [*values, *extra]}


class DeprecatedAlias(argparse.Action):
    """An old spelling of an option: stores into the new option's dest and
    prints one deprecation line on stderr. Give `new=` (the new spelling)
    and `type=` as for the new option."""

    def __init__(self, option_strings, dest, new: str, **kwargs):
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"walktune: warning: {option_string} is deprecated, use {self.new}", file=sys.stderr)
        setattr(namespace, self.dest, values)
