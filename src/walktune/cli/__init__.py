"""The `walktune` command: one argparse parser, one small module per subcommand.

The CLI only parses and dispatches. Exit status: 0 done, 1 a run that failed
(where a subcommand says so, or a SimulationError), 2 bad input (usage
errors and ConfigError, printed as one line), 1 also for a write that found
no room (a full disk, a quota, a read-only filesystem: one line saying what
could not be written and that what was stored before is intact), 130 / 143 interrupted by
SIGINT / SIGTERM (`walktune.interrupt`: the signal sets a flag that the
rollouts check between kernel calls).
"""
from __future__ import annotations

import argparse
import difflib
import importlib
import logging
import os
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NoReturn

from walktune.errors import ConfigError, WalktuneError
from walktune.version import version

if TYPE_CHECKING:
    from walktune.tuning.evaluate import Rollout

__all__ = ["main", "build_parser", "SUBCOMMANDS"]

# The subcommands, in the order `walktune --help` lists them. Each one is a
# module walktune.cli.<name> exposing `register(subparsers)`, which adds its
# parser (subparsers.add_parser(name, ...)) and sets `func=<run(args) -> int>`
# with set_defaults. A subcommand is added by writing cli/<name>.py and its
# name here; a listed module that is missing is an ImportError, never a
# subcommand silently left out.
# Every listed module is imported for `walktune --help`: keep heavy imports
# (numpy, casadi, optuna, matplotlib, the simulator) inside the run function.
SUBCOMMANDS = ("init", "simulate", "animate", "tune", "studies", "best", "export", "compare", "reproduce", "push",
               "uncertainty", "robustness", "sweep", "stability", "storage", "optimize", "pareto", "library", "report", "cache")

_DESCRIPTION = (
    "walktune: a workbench for the dynamic walking controller of Braun & Goldfarb (2009): "
    "simulate the seven-link biped under a gain set, tune the gains, compare and reproduce the paper's figures."
)


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line (exit status 2), and
    which suggests the closest option or subcommand for a mistyped one
    ("did you mean --n-trials?"; Python 3.14's suggest_on_error, by difflib).
    Subcommand parsers are of this class too (add_subparsers uses the
    parent's class), so an unknown option is reported by the subcommand that
    got it, with that subcommand's options to choose from."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see '{self.prog} --help')\n")

    def parse_known_args(self, args=None, namespace=None):
        namespace, extras = super().parse_known_args(args, namespace)
        for arg in extras:
            if arg.startswith("-") and len(arg) > 1 and not arg[1].isdigit() and arg != "--":
                name = arg.split("=", 1)[0]
                options = [o for o in self._option_string_actions if o.startswith("--")]
                close = difflib.get_close_matches(name, options, n=1, cutoff=0.75)
                self.error(f"unrecognized arguments: {name}" + (f"; did you mean {close[0]}?" if close else ""))
        return namespace, extras

    def _check_value(self, action, value):  # a mistyped subcommand or choice
        try:
            super()._check_value(action, value)
        except argparse.ArgumentError as exc:
            close = difflib.get_close_matches(str(value), [str(c) for c in action.choices or ()], n=1)
            if close:
                raise argparse.ArgumentError(action, f"{exc.message}; did you mean {close[0]}?") from None
            raise


class _Version(argparse.Action):
    """--version, looked up only when asked (keeps `--help` light)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"walktune {version()}")
        parser.exit(0)


def build_parser() -> argparse.ArgumentParser:
    """The full parser, with every subcommand of SUBCOMMANDS registered."""
    parser = _Parser(prog="walktune", description=_DESCRIPTION)
    parser.add_argument("--version", action=_Version, help="print the version and exit")
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="log progress to stderr (-v info, -vv debug)")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in SUBCOMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(subparsers)
    return parser


def _exit_code(code: object) -> int:
    if code is None:
        return 0
    return code if isinstance(code, int) else 2


def no_room_message(exc: OSError) -> str:
    """One line: what could not be written, why, and that what was written before survived."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config.atomic import no_room_hint

    what = f"cannot write {exc.filename}" if exc.filename else "cannot write a file"
    return (f"{what}: {exc.strerror or exc}; the data already stored (study trials, files written before) is"
            f" intact and no file was left half-written: {no_room_hint(exc)}")


def _print_error(exc: BaseException) -> None:
    print(f"walktune: error: {' '.join(str(exc).split())}", file=sys.stderr)


def main(argv: Sequence[str] | None = None, *, rollout: Rollout | None = None, walker: Any = None) -> int:
    """Run the `walktune` command with `argv` (default sys.argv[1:]); returns the exit status.

    rollout: the rollout the tuning commands score with (None: the real
    simulator; a test double of `walktune.testing.fake`), handed to the
    subcommand as ``args.rollout``; walker: the walker of `walktune
    robustness`'s episodes (None: the simulator, `walktune.robustness.episodes.walk`;
    a picklable test double such as `walktune.testing.bernoulli.BernoulliWalker`),
    as ``args.walker``."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return _exit_code(exc.code)
    args.rollout = rollout
    args.walker = walker
    if args.verbose:
        logging.basicConfig(stream=sys.stderr, level=logging.DEBUG if args.verbose > 1 else logging.INFO,
                            format="walktune: %(levelname)s: %(name)s: %(message)s")
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune import interrupt

    interrupt.reset()
    interrupt.install()
    try:
        status = int(args.func(args) or 0)
        if interrupt.requested() is not None and status == 0:  # arrived where nothing checked it
            print("walktune: interrupted", file=sys.stderr)
            return interrupt.exit_status()
        return status
    except ConfigError as exc:
        _print_error(exc)
        return 2
    except WalktuneError as exc:  # e.g. SimulationError: the run failed, the input was fine
        _print_error(exc)
        return 1
    except KeyboardInterrupt:
        print("walktune: interrupted", file=sys.stderr)
        return interrupt.exit_status()
    except BrokenPipeError:  # e.g. `walktune studies | head`: the reader left (before OSError: a subclass of it)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as exc:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.config.atomic import is_no_room

        if isinstance(exc, PermissionError) and exc.filename:  # e.g. a storage in a folder of another user
            print(f"walktune: error: cannot use {exc.filename}: {exc.strerror} (a file or folder this user may"
                  " not write: use another one)", file=sys.stderr)
            return 1
        if not is_no_room(exc):
            raise
        print(f"walktune: error: {no_room_message(exc)}", file=sys.stderr)
        return 1
    finally:
        interrupt.disarm()
