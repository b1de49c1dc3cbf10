"""The `walktune` command: one argparse parser, one small module per subcommand.

The CLI only parses and dispatches. Exit status: 0 done, 1 a run that failed
(where a subcommand says so, or a SimulationError), 2 bad input (usage
errors and ConfigError, printed as one line), 130 / 143 interrupted by
SIGINT / SIGTERM (`walktune.interrupt`: the signal sets a flag that the
rollouts check between kernel calls).
"""
from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from walktune.errors import ConfigError, WalktuneError

__all__ = ["main", "build_parser", "SUBCOMMANDS"]

# The subcommands, in the order `walktune --help` lists them. Each one is a
# module walktune.cli.<name> exposing `register(subparsers)`, which adds its
# parser (subparsers.add_parser(name, ...)) and sets `func=<run(args) -> int>`
# with set_defaults. A subcommand is added by writing cli/<name>.py and its
# name here; a listed module that is missing is an ImportError, never a
# subcommand silently left out.
# Every listed module is imported for `walktune --help`: keep heavy imports
# (numpy, casadi, optuna, matplotlib, the simulator) inside the run function.
SUBCOMMANDS = ("simulate", "animate", "tune", "studies", "best", "export", "compare", "reproduce", "push", "uncertainty",
               "sweep", "stability", "storage", "optimize", "pareto", "library", "cache")

_DESCRIPTION = (
    "walktune: a workbench for the dynamic walking controller of Braun & Goldfarb (2009): "
    "simulate the seven-link biped under a gain set, tune the gains, compare and reproduce the paper's figures."
)


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line (exit status 2)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see '{self.prog} --help')\n")


class _Version(argparse.Action):
    """--version, looked up only when asked (keeps `--help` light)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from walktune.version import version

        text = version()
        print(f"walktune {text}" + (" (not installed)" if text == "unknown" else ""))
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


def _print_error(exc: BaseException) -> None:
    print(f"walktune: error: {' '.join(str(exc).split())}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the `walktune` command with `argv` (default sys.argv[1:]); returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return _exit_code(exc.code)
    if args.verbose:
        logging.basicConfig(stream=sys.stderr, level=logging.DEBUG if args.verbose > 1 else logging.INFO,
                            format="walktune: %(levelname)s: %(name)s: %(message)s")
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
    except BrokenPipeError:  # e.g. `walktune studies | head`: the reader left
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    finally:
        interrupt.disarm()
