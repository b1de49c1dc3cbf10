"""MkDocs hook: the pages generated at build time, never written by hand.

- cli.md, the command-line reference, walked from walktune.cli's argparse
  parser (`walktune.cli.build_parser`): every subcommand's description,
  usage and options, as `walktune COMMAND --help` prints them;
- api.md, the Python API: one mkdocstrings block per object of walktune's
  public surface (`walktune._EXPORTS`) and per public module listed below.
"""
from __future__ import annotations

import argparse

from mkdocs.structure.files import File

#: Modules documented whole on the API page, after the package's own surface.
API_MODULES = (
    "walktune.tuning.evaluate", "walktune.tuning.spec", "walktune.tuning.study", "walktune.tuning.results",
    "walktune.stability.analysis", "walktune.animation", "walktune.report.page", "walktune.progress",
    "walktune.errors",
)


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _options(parser: argparse.ArgumentParser) -> list[str]:
    rows = ["| option | value | default | what |", "| --- | --- | --- | --- |"]
    for action in parser._actions:  # argparse keeps no public list of a parser's arguments
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        name = ", ".join(f"`{o}`" for o in action.option_strings) or f"`{action.metavar or action.dest}`"
        value = "" if action.nargs == 0 else f"`{action.metavar or action.dest.upper()}`"
        if action.choices:
            value = " \\| ".join(f"`{c}`" for c in action.choices)
        default = action.default
        shown = "" if default in (None, False, argparse.SUPPRESS, []) or action.nargs == 0 else f"`{default}`"
        if action.required and action.option_strings:
            shown = "required"
        rows.append(f"| {name} | {value} | {shown} | {_cell(action.help or '')} |")
    return rows


def cli_reference() -> str:
    """The CLI reference page (Markdown), from the parser itself."""
    from walktune.cli import SUBCOMMANDS, build_parser

    parser = build_parser()
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    lines = ["# Command-line reference", "",
             "Generated from walktune's argparse parser when the site is built (`docs/_hooks/generated_pages.py`):"
             " the same text as `walktune COMMAND --help`. Exit status: 0 done, 1 a run that failed, 2 bad input"
             " (one line naming the file, field and value), 130 / 143 interrupted by SIGINT / SIGTERM.", "",
             "## walktune", "", _cell(parser.description), "", "```text", parser.format_usage().strip(), "```", "",
             *_options(parser), ""]
    for name in SUBCOMMANDS:
        sub = subparsers.choices[name]
        lines += [f"## walktune {name}", "", _cell(sub.description or ""), "", "```text",
                  sub.format_usage().strip(), "```", "", *_options(sub), ""]
    return "\n".join(lines)


def _in_regular_packages(module: str) -> bool:
    """True when every package on the way to `module` has an __init__.py
    (mkdocstrings' loader, griffe, does not find a namespace subpackage)."""
    import importlib.util
    from pathlib import Path

    parts = module.split(".")
    for k in range(1, len(parts)):
        spec = importlib.util.find_spec(".".join(parts[:k]))
        if spec is None or spec.origin is None or Path(spec.origin).name != "__init__.py":
            return False
    return True


def _inspected(module: str, name: str) -> list[str]:
    """The object's signature and docstring read by `inspect` (for a module
    of a namespace subpackage, which mkdocstrings cannot load)."""
    import importlib
    import inspect

    import enum

    obj = getattr(importlib.import_module(module), name)
    kind = "class" if inspect.isclass(obj) else "def"
    if inspect.isclass(obj) and issubclass(obj, enum.Enum):
        signature = f"{name}({', '.join(f'{m.name} = {m.value!r}' for m in obj)})"
    else:
        signature = f"{name}{inspect.signature(obj)}"
    lines = [f"Defined in `{module}`.", "", "```python", f"{kind} {signature}", "```", "",
             "```text", inspect.getdoc(obj) or "(no docstring)", "```", ""]
    if inspect.isclass(obj):
        for member, value in vars(obj).items():
            if member.startswith("_") or not (inspect.isfunction(value) or isinstance(value, (property,
                                                                                                classmethod,
                                                                                                staticmethod))):
                continue
            doc = inspect.getdoc(value)
            if doc:
                lines += [f"- `{name}.{member}`: {_cell(doc.split(chr(10) * 2)[0])}"]
        lines.append("")
    return lines


def api_reference() -> str:
    """The Python API page (Markdown with mkdocstrings blocks)."""
    import walktune

    lines = ["# Python API", "",
             "Generated from the docstrings when the site is built (mkdocstrings). The package's own surface"
             " (`import walktune as wt`, loaded lazily), then the modules of tuning, stability, animation and the"
             " report.", "", "## The package: `walktune`", ""]
    for name in sorted(walktune._EXPORTS):
        module = walktune._EXPORTS[name]
        lines += [f"### `walktune.{name}`", ""]
        if _in_regular_packages(module):
            lines += [f"::: {module}.{name}", "    options:", "      show_root_heading: false",
                      "      heading_level: 4", ""]
        else:
            lines += _inspected(module, name)
    for module in API_MODULES:
        lines += [f"## `{module}`", "", f"::: {module}", "    options:", "      show_root_heading: false",
                  "      heading_level: 3", ""]
    return "\n".join(lines)


def on_files(files, config):
    """Add the generated pages to the site's files."""
    files.append(File.generated(config, "cli.md", content=cli_reference()))
    files.append(File.generated(config, "api.md", content=api_reference()))
    return files
