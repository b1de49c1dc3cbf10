"""Reading and writing YAML: the one path every walktune configuration takes.

PyYAML does the parsing. Two adjustments to its safe loader:
- duplicate keys in a mapping are an error (PyYAML silently keeps the last);
- floats written without a dot, such as ``1e3`` or ``2E-4``, are floats
  (YAML 1.1, which PyYAML follows, would read them as strings).
"""
from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml

from walktune.errors import ConfigError

__all__ = ["load_yaml", "dump_yaml", "parse_yaml"]


class _Loader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate keys and reads ``1e3`` as a float."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
            except TypeError:  # unhashable key: the base class reports it
                break
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def parse_yaml(text: str, source: str = "<string>") -> Any:
    """Parse YAML text with walktune's loader; errors name `source`.

    Returns whatever the document holds (None for an empty document).
    """
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 (_Loader is a SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = exc.problem or exc.context or "cannot parse"
        raise ConfigError(f"{source}: malformed YAML{where}: {_one_line(problem)}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: malformed YAML: {_one_line(exc)}") from None


def load_yaml(path: str | os.PathLike) -> dict:
    """Read a YAML file whose top level is a mapping, and return that mapping.

    Raises ConfigError "FILE: ..." (one line) when the file is missing, is a
    directory, cannot be read, is not UTF-8 text, is malformed YAML, has a
    duplicate key, or its top level is not a mapping.
    """
    source = os.fspath(path)
    p = Path(path)
    if not p.exists():
        raise ConfigError(f"{source}: file not found")
    if p.is_dir():
        raise ConfigError(f"{source}: is a directory, expected a YAML file")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{source}: not a UTF-8 text file, expected YAML") from None
    except OSError as exc:
        raise ConfigError(f"{source}: cannot read: {exc.strerror or exc}") from None
    data = parse_yaml(text, source)
    if data is None:
        raise ConfigError(f"{source}: empty file, expected a mapping of `key: value` lines")
    if not isinstance(data, dict):
        kind = "a list" if isinstance(data, list) else f"a single {type(data).__name__} value"
        raise ConfigError(f"{source}: the top level is {kind}, expected a mapping of `key: value` lines")
    return data


def dump_yaml(data: Any) -> str:
    """YAML text for plain data (dict/list/str/float/int/bool/None).

    Keys keep their order; mappings and lists that hold only scalars are
    written on one line (``1: {k_d1: 400, ...}``), so gain tables read like
    the paper's tables.
    """
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, allow_unicode=True, width=100)
