"""Configuration I/O: validated YAML loading, the one path for every file walktune reads.

- `load_yaml(path)`: the mapping of a YAML file, or a one-line ConfigError
  "FILE: ..." (missing, unreadable, malformed, duplicate key, not a mapping).
- `Fields`, `check_keys`, `to_number`: checked reading of keys and numbers,
  errors naming the file and the dotted field path (``states.2.k_d3``).
- `atomic_write`, `write_text_atomic`: files that are never half-written.
- `repo_configs_dir()`: the repository's configs/ folder.
- `load_initial_states`, `InitialStateSpec`: the paper's initial states.
"""
from walktune.config._yaml import dump_yaml, load_yaml, parse_yaml
from walktune.config.atomic import atomic_write, write_text_atomic
from walktune.config.fields import NONNEGATIVE_HINT, Fields, check_keys, field_path, show_value, to_number
from walktune.config.initial_states import (
    CONTACT_POINTS,
    InitialStateSpec,
    default_initial_states_path,
    load_initial_state_file,
    load_initial_states,
)
from walktune.config.paths import repo_configs_dir

__all__ = [
    "CONTACT_POINTS",
    "NONNEGATIVE_HINT",
    "Fields",
    "InitialStateSpec",
    "atomic_write",
    "check_keys",
    "default_initial_states_path",
    "dump_yaml",
    "field_path",
    "load_initial_state_file",
    "load_initial_states",
    "load_yaml",
    "parse_yaml",
    "repo_configs_dir",
    "show_value",
    "to_number",
    "write_text_atomic",
]
