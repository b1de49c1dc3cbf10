"""walktune.config: YAML loading, field checks, atomic writes, initial states."""
from __future__ import annotations

import math
import subprocess
import sys

import pytest

from walktune.config import (
    Fields,
    InitialStateSpec,
    atomic_write,
    check_keys,
    check_writable,
    finite_or_none,
    load_initial_state_file,
    load_initial_states,
    load_yaml,
    repo_configs_dir,
    to_number,
    write_text_atomic,
)
from walktune.errors import ConfigError


def write(tmp_path, text, name="x.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def one_line_error(excinfo) -> str:
    message = str(excinfo.value)
    assert "\n" not in message
    return message


# ---- load_yaml ------------------------------------------------------------


def test_load_yaml_reads_a_mapping_and_floats_without_a_dot(tmp_path):
    path = write(tmp_path, "a: 1\nb: 1e3\nc: -2.5E-4\nd: '700'\nnested: {x: [1, 2]}\n")
    data = load_yaml(path)
    assert data == {"a": 1, "b": 1000.0, "c": -2.5e-4, "d": "700", "nested": {"x": [1, 2]}}
    assert isinstance(data["b"], float)


@pytest.mark.parametrize(
    "content, expected",
    [
        (None, "file not found"),
        ("a: [1, 2\n", "malformed YAML at line"),
        ("a: 1\na: 2\n", "duplicate key 'a'"),
        ("- 1\n- 2\n", "top level is a list"),
        ("just text\n", "top level is a single str"),
        ("", "empty file"),
        (b"a: \xff\xfe\n", "not a UTF-8 text file"),
        ("a: " + "9" * 5000 + "\n", "malformed YAML at line 1, column 4: an integer of 5000 characters"),
        ("k_d1: 1" + "0" * 4400 + "\n", "more than Python reads (4300 digits)"),
        ("a: " + "[" * 20000 + "]" * 20000 + "\n", "malformed YAML: nested too deeply"),
        ("a: " + "{b: " * 20000 + "1" + "}" * 20000 + "\n", "malformed YAML: nested too deeply"),
        ("x: [" + ", ".join(["1.5"] * 100000) + "]\n", "too large for a walktune YAML file (488 KiB, at most 256 KiB"),
    ],
    ids=lambda v: v if isinstance(v, str) and len(v) < 40 else None,
)
def test_load_yaml_errors_name_the_file(tmp_path, content, expected):
    path = tmp_path / "bad.yaml"
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    with pytest.raises(ConfigError) as excinfo:
        load_yaml(path)
    message = one_line_error(excinfo)
    assert message.startswith(f"{path}: ")
    assert expected in message


def test_the_size_bound_holds_before_parsing_and_a_file_at_the_bound_loads(tmp_path):
    """MAX_YAML_BYTES is checked on the size before a byte is parsed (a 12 MB
    file is refused at once); a file of exactly that size still loads, and a
    device that never ends is read only up to the bound."""
    import time

    from walktune.config._yaml import MAX_YAML_BYTES

    head = "a: 1\n"
    at_bound = tmp_path / "at.yaml"
    at_bound.write_text(head + "#" * (MAX_YAML_BYTES - len(head) - 1) + "\n")
    assert at_bound.stat().st_size == MAX_YAML_BYTES and load_yaml(at_bound) == {"a": 1}
    over = tmp_path / "over.yaml"
    over.write_text(head + "#" * (MAX_YAML_BYTES - len(head)) + "\n")
    with pytest.raises(ConfigError, match="too large for a walktune YAML file"):
        load_yaml(over)
    huge = tmp_path / "huge.yaml"
    huge.write_text("x: [" + ", ".join(["1.5"] * 3_000_000) + "]\n")   # 14 MB
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match=r"huge.yaml: too large for a walktune YAML file \(14648 KiB"):
        load_yaml(huge)
    assert time.perf_counter() - t0 < 0.5
    with pytest.raises(ConfigError, match=r"/dev/zero: too large for a walktune YAML file \(more than 256 KiB"):
        load_yaml("/dev/zero")


def test_load_yaml_rejects_a_directory(tmp_path):
    with pytest.raises(ConfigError, match="is a directory"):
        load_yaml(tmp_path)


# ---- field checks -----------------------------------------------------------


def test_check_keys_names_field_path_and_allowed_keys():
    with pytest.raises(ConfigError) as excinfo:
        check_keys({"k_d2": 1, "k_d3x": 2}, ["k_d2", "k_d3"], source="f.yaml", where="states.2")
    message = one_line_error(excinfo)
    assert message.startswith("f.yaml: states.2.k_d3x: unknown key")
    assert "allowed: k_d2, k_d3" in message
    assert "did you mean k_d3?" in message


def test_check_keys_reports_a_missing_required_key():
    with pytest.raises(ConfigError, match=r"^f.yaml: states.1.b_d4: missing \(required\)$"):
        check_keys({}, ["b_d4"], source="f.yaml", where="states.1", required=["b_d4"])


def test_to_number_accepts_ints_and_floats():
    assert to_number(700, source="f", field="k") == 700.0
    assert isinstance(to_number(700, source="f", field="k"), float)
    assert to_number(-1.5, source="f", field="k") == -1.5


@pytest.mark.parametrize(
    "value, expected",
    [
        ("700", "f.yaml: states.1.k_d2 = '700': expected a number, got text (write it without quotes)"),
        ("abc", "f.yaml: states.1.k_d2 = 'abc': expected a number"),
        (True, "f.yaml: states.1.k_d2 = true: expected a number, got a boolean"),
        (None, "f.yaml: states.1.k_d2 = null: expected a number, got nothing"),
        (float("nan"), "f.yaml: states.1.k_d2 = nan: expected a finite number"),
        (float("inf"), "f.yaml: states.1.k_d2 = inf: expected a finite number"),
        # YAML reads nan, inf unquoted as text (its floats are .nan, .inf): not a number to unquote
        ("nan", "f.yaml: states.1.k_d2 = 'nan': expected a finite number"),
        ("-inf", "f.yaml: states.1.k_d2 = '-inf': expected a finite number"),
        ([1], "f.yaml: states.1.k_d2 = [1]: expected a number"),
    ],
)
def test_to_number_rejects_non_numbers(value, expected):
    with pytest.raises(ConfigError) as excinfo:
        to_number(value, source="f.yaml", field="states.1.k_d2")
    assert one_line_error(excinfo) == expected


def test_to_number_bounds():
    with pytest.raises(ConfigError, match=r"f: k = -5: must be >= 0 \(no negatives\)$"):
        to_number(-5, source="f", field="k", min=0, hint="no negatives")
    with pytest.raises(ConfigError, match=r"f: k = 2: must be <= 1$"):
        to_number(2, source="f", field="k", max=1)
    assert to_number(0, source="f", field="k", min=0, max=1) == 0.0


def test_fields_give_dotted_paths_for_nested_values():
    top = Fields({"a": {"b": {"c": "x"}, "l": [1, "two"]}}, "f.yaml")
    inner = top.mapping("a")
    with pytest.raises(ConfigError, match=r"^f.yaml: a.b.c = 'x': expected a number$"):
        inner.mapping("b").number("c")
    with pytest.raises(ConfigError, match=r"^f.yaml: a.l.1 = 'two': expected a number$"):
        inner.numbers("l")
    with pytest.raises(ConfigError, match=r"^f.yaml: a.l = \[1, 'two'\]: expected a list of 3 items, got 2$"):
        inner.numbers("l", 3)
    with pytest.raises(ConfigError, match=r"^f.yaml: a.missing: missing \(required\)$"):
        inner.number("missing")
    assert inner.number("missing", default=None) is None
    with pytest.raises(ConfigError, match=r"^f.yaml: a.b = .*: expected text$"):
        inner.string("b")


# ---- atomic writes ------------------------------------------------------------


def test_atomic_write_replaces_whole_file_and_keeps_old_on_failure(tmp_path):
    target = tmp_path / "sub" / "out.txt"
    write_text_atomic(target, "first\n")
    assert target.read_text() == "first\n"
    with pytest.raises(RuntimeError):
        with atomic_write(target) as handle:
            handle.write("half of the second")
            raise RuntimeError("writer failed")
    assert target.read_text() == "first\n"
    assert sorted(p.name for p in target.parent.iterdir()) == ["out.txt"]  # no temporary left


def test_atomic_write_into_a_file_path_is_a_config_error(tmp_path):
    blocker = write(tmp_path, "x", name="blocker")
    with pytest.raises(ConfigError, match="cannot write"):
        write_text_atomic(blocker / "out.txt", "x")


_UMASK_CHILD = """
import os, sys
from pathlib import Path
os.umask(0o027)
from walktune.config.atomic import current_umask, write_text_atomic
from walktune.config.starter import write_starter
d = Path(sys.argv[1])
assert current_umask() == 0o027 and current_umask() == 0o027  # read, and left as it was
write_text_atomic(d / "atomic.txt", "x")
(d / "plain.txt").write_text("x")
write_starter(d / "starter")
os.mkdir(d / "plain_dir")
print(*(oct(os.stat(d / n).st_mode & 0o777) for n in ("atomic.txt", "plain.txt", "starter", "plain_dir")))
"""


def test_atomic_files_and_the_starter_folder_get_the_modes_of_the_umask(tmp_path):
    """Under umask 027 (in a child process), an atomic write and `walktune init`'s folder get the modes the
    system gives a plain open() and os.mkdir, though both are made as temporaries first."""
    out = subprocess.run([sys.executable, "-c", _UMASK_CHILD, str(tmp_path)], check=True, capture_output=True,
                         text=True).stdout.split()
    assert out == ["0o640", "0o640", "0o750", "0o750"]


def test_check_writable_walks_up_to_an_existing_folder_and_creates_nothing(tmp_path):
    target = tmp_path / "a" / "b" / "out.png"
    assert check_writable(target, option="--plot") == target
    assert check_writable(tmp_path / "a" / "b", option="--out", folder=True) == tmp_path / "a" / "b"
    assert list(tmp_path.iterdir()) == []
    blocker = write(tmp_path, "x", name="blocker")
    with pytest.raises(ConfigError) as err:
        check_writable(blocker / "sub" / "out.png", option="--plot")
    assert one_line_error(err) == (f"--plot {blocker / 'sub' / 'out.png'}: cannot write there"
                                   f" ({blocker} is not a writable directory)")
    with pytest.raises(ConfigError, match=r"^--out .*blocker: cannot write there"):
        check_writable(blocker, option="--out", folder=True)


def test_finite_or_none_keeps_only_finite_numbers():
    import numpy as np

    assert [finite_or_none(x) for x in (1, 2.5, np.float64(-3.0), "4", True)] == [1.0, 2.5, -3.0, 4.0, 1.0]
    assert [finite_or_none(x) for x in (math.nan, math.inf, -math.inf, None, "x", [1], np.nan)] == [None] * 7


# ---- initial states ----------------------------------------------------------------


def test_repo_configs_dir_finds_the_checkout_configs():
    configs = repo_configs_dir()
    assert (configs / "initial_states.yaml").is_file()
    assert (configs.parent / "pyproject.toml").is_file()


def test_initial_states_of_the_paper():
    states = load_initial_states()
    assert list(states) == ["fig4", "fig5", "fig6"]
    fig4, fig5, fig6 = states["fig4"], states["fig5"], states["fig6"]
    assert fig4.q == (0, 1.27, 1.57, 1.82, 1.78, 0.2, 1.31, 1.04, -0.35)
    assert fig5.q == (0, 1.24, 1.5, 1.86, 1.86, 0, 1.23, 1.23, 0)
    assert fig6.q == (0, 1.25, 1.3, 1.75, 1.75, 0, 1.2, 1.2, 0)
    assert fig4.contact == ("heel_r", "toe_l")
    assert fig5.contact == ("toe_r", "heel_r", "toe_l", "heel_l")
    assert fig6.contact == ("toe_r", "heel_r")
    for spec in states.values():
        assert spec.qdot == (0.0,) * 9  # all at rest
        assert spec.q[4] - spec.q[3] <= 0 and spec.q[7] - spec.q[6] <= 0  # knees flexed (model.md)
    with pytest.raises(Exception):
        fig4.q = (0.0,) * 9  # frozen


@pytest.mark.parametrize(
    "text, expected",
    [
        ("states: {a: {q: [0, 1, 2]}}\n", "states.a.q = [0, 1, 2]: expected a list of 9 items, got 3"),
        ("states: {a: {q: [0, 1, 2, 3, 4, 5, 6, 7, .nan]}}\n", "states.a.q.8 = nan: expected a finite number"),
        ("states: {a: {q: [0, 1, 2, 3, 4, 5, 6, 7, 8], contact: [toe_x]}}\n", "states.a.contact.0 = 'toe_x'"),
        ("states: {a: {q: [0, 1, 2, 3, 4, 5, 6, 7, 8], speed: 1}}\n", "states.a.speed: unknown key"),
        ("states: {a: {description: no q}}\n", "states.a.q: missing (required)"),
        ("fig4: {q: [0, 1, 2, 3, 4, 5, 6, 7, 8]}\n", "fig4: unknown key (allowed: states)"),
    ],
)
def test_bad_initial_state_files(tmp_path, text, expected):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as excinfo:
        load_initial_states(path)
    message = one_line_error(excinfo)
    assert message.startswith(f"{path}: ")
    assert expected in message


def test_single_initial_state_file(tmp_path):
    path = write(tmp_path, "q: [0, 1.2, 1.5, 1.8, 1.8, 0, 1.2, 1.2, 0]\nqdot: [0.5, 0, 0, 0, 0, 0, 0, 0, 0]\n",
                 name="mine.yaml")
    spec = load_initial_state_file(path)
    assert spec.name == "mine"
    assert spec.q[1] == 1.2 and spec.qdot[0] == 0.5 and spec.contact == ()


def test_initial_state_spec_validates_when_built():
    with pytest.raises(ConfigError, match="q must be 9 finite numbers"):
        InitialStateSpec("s", q=(0.0,) * 8)
    with pytest.raises(ConfigError, match="q must be 9 finite numbers"):
        InitialStateSpec("s", q=(0.0,) * 8 + (math.inf,))
    with pytest.raises(ConfigError, match="contact"):
        InitialStateSpec("s", q=(0.0,) * 9, contact=("heel_r", "heel_r"))


def test_a_text_outside_its_choices_says_which_is_close():
    from walktune.config.fields import Fields

    f = Fields({"mode": "jionts", "far": "zzz", "many": ["ideal", "idael"]}, "f.yaml")
    with pytest.raises(ConfigError, match=r"^f\.yaml: mode = 'jionts': expected one of joints, ideal; did you mean joints\?$"):
        f.string("mode", choices=("joints", "ideal"))
    with pytest.raises(ConfigError, match=r"^f\.yaml: far = 'zzz': expected one of joints, ideal$"):   # none close
        f.string("far", choices=("joints", "ideal"))
    with pytest.raises(ConfigError, match=r"did you mean ideal\?$"):
        f.strings("many", choices=("joints", "ideal"))
