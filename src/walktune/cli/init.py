"""`walktune init DIR`: a new folder with the quickstart study and the packaged configs."""
from __future__ import annotations

import argparse

_HELP = "write the quickstart study and the packaged configs into a new folder"
_DESCRIPTION = (
    "Write a starter folder: DIR/studies/ (the packaged study files, among them quickstart.yaml) and "
    "DIR/configs/ (the biped, the initial states, the gain sets of configs/gains/ and the speed library's "
    "configs/gains/speeds/), laid out as in the repository, so that the README's commands run from DIR. DIR "
    "must be new or empty. Then it prints the command to run next. Example: walktune init mywalker."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `init` subcommand."""
    parser = subparsers.add_parser("init", help=_HELP, description=_DESCRIPTION)
    parser.add_argument("folder", metavar="DIR", help="the folder to create (new or empty)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    import shlex

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config.starter import QUICKSTART_COMMAND, write_starter

    written = write_starter(args.folder)
    studies = sum(name.startswith("studies/") for name in written)
    print(f"wrote {args.folder}: {studies} study files in studies/, {len(written) - studies} config files in"
          " configs/")
    print(f"next: cd {shlex.quote(args.folder)} && {QUICKSTART_COMMAND}")
    return 0
