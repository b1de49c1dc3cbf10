"""Configuration I/O: validated YAML loading, the one path for every file walktune reads.

- `load_yaml(path)`: the mapping of a YAML file, or a one-line ConfigError
  "FILE: ..." (missing, unreadable, malformed, duplicate key, not a mapping).
- `Fields`, `check_keys`, `to_number`: checked reading of keys and numbers,
  errors naming the file and the dotted field path (``states.2.k_d3``).
- `atomic_write`, `write_text_atomic`: files that are never half-written;
  `check_writable`: an output path checked before any work.
- `finite_or_none`: the lenient reading of a result number (NaN, inf -> None).
- `data_file`, `gains_path`, `resolve_gains_path`, `resolve_study_path`,
  `DEFAULT_GAINS`: the packaged defaults, gain sets and studies
  (walktune/data, read with importlib.resources), usable by name;
  `repo_configs_dir()`: the repository's configs/ folder (their user copies).
- `load_initial_states`, `InitialStateSpec`: the paper's initial states.
"""
from walktune.config._yaml import dump_yaml, load_yaml, parse_yaml
from walktune.config.atomic import atomic_write, check_writable, write_text_atomic
from walktune.config.fields import (
    NONNEGATIVE_HINT,
    Fields,
    check_keys,
    did_you_mean,
    field_path,
    finite_or_none,
    show_value,
    to_number,
)
from walktune.config.initial_states import (
    CONTACT_POINTS,
    InitialStateSpec,
    default_initial_states_path,
    load_initial_state_file,
    load_initial_states,
)
from walktune.config.paths import (
    DEFAULT_GAINS,
    REPO_COPIES,
    data_file,
    gains_path,
    is_bare_name,
    packaged_gain_names,
    packaged_study_names,
    repo_configs_dir,
    resolve_gains_path,
    resolve_study_path,
)

__all__ = [
    "CONTACT_POINTS",
    "DEFAULT_GAINS",
    "NONNEGATIVE_HINT",
    "REPO_COPIES",
    "Fields",
    "InitialStateSpec",
    "atomic_write",
    "check_keys",
    "check_writable",
    "data_file",
    "default_initial_states_path",
    "did_you_mean",
    "dump_yaml",
    "field_path",
    "finite_or_none",
    "gains_path",
    "is_bare_name",
    "load_initial_state_file",
    "load_initial_states",
    "load_yaml",
    "packaged_gain_names",
    "packaged_study_names",
    "parse_yaml",
    "repo_configs_dir",
    "resolve_gains_path",
    "resolve_study_path",
    "show_value",
    "to_number",
    "write_text_atomic",
]
