"""Each file format's declared schema drives its errors, and docs/file-formats.md shows the schemas.

For every mapping of the gain file, the study file, the search space and
the speed-library file, and for every field its schema declares: a
misspelt key is refused with "did you mean FIELD?" naming the file and the
field path; a value below (above) a declared bound is refused naming the
file, the field path and the value; a required field left out is named as
missing. One bad file per format exits 2 from the CLI with one line.

Run as a script (``python tests/test_file_formats.py``), it writes the
tables of docs/file-formats.md again from the schemas.
"""
from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from walktune.cli import main
from walktune.config.schema import Field, Kind, Schema, render_tables
from walktune.controller.gain_file_schema import GAIN_FILE, LEG_TABLE, STATE_ROW
from walktune.controller.gains import Gains
from walktune.errors import ConfigError
from walktune.library.schema import LIBRARY, MFPT_CHECK, MODEL_ERROR_CHECK, PER_SPEED, PUSH_CHECK, REFINE, VERIFY
from walktune.library.spec import load_library_spec
from walktune.optimize.selection import SPACE_FILE, load_selection
from walktune.testing.fake import fake_rollout
from walktune.tuning.space import ANGLE_ENTRY, GAIN_ENTRY
from walktune.tuning.spec import load_study_spec
from walktune.tuning.study_schema import CONSTRAINT, FAMILY, FAMILY_PUSH, PUSH, SCENARIO, STUDY, TARGET_SPEED

REPO = Path(__file__).resolve().parents[1]
TABLE2 = REPO / "configs" / "gains" / "table2.yaml"
PAGE = REPO / "docs" / "file-formats.md"


def _gains() -> dict[str, Any]:
    return yaml.safe_load(TABLE2.read_text())


def _per_leg_gains() -> dict[str, Any]:
    data = _gains()
    states = data.pop("states")
    return {**data, "right": {"states": states}, "left": {"states": copy.deepcopy(states)}}


def _study() -> dict[str, Any]:
    return {
        "name": "tiny", "base_gains": str(TABLE2), "seed": 3, "n_trials": 5, "sampler": "tpe",
        "space": {"k_d2@1": {"low": 500, "high": 900}, "th_b": {"low": 84, "high": 91}},
        "scenarios": [{"initial": "fig4", "duration": 6, "pushes": [{"at": 3, "duration": 0.2, "force": -200}],
                       "family": {"episodes": 2, "max_steps": 5, "push": {"force": 100, "window": [1, 2]}}}],
        "objectives": [{"minimize": "cot"}],
        "constraints": {"target_speed": {"value": 0.81, "tol": 0.05}, "model_error": {"min": 0.5}},
    }


def _library() -> dict[str, Any]:
    study = _study()
    for key in ("name", "n_trials"):
        study.pop(key)
    study["scenarios"] = [{"initial": "fig4", "duration": 6}]
    study["constraints"] = {"survival_time": {"min": 1.0}}
    return {**study, "name": "lib", "speeds": [0.7, 0.81], "trials_per_speed": 4,
            "per_speed": {0.81: {"trials": 4}}, "refine": {"rounds": 2},
            "verify": {"candidates": 2, "pushes": {"force": 100}, "model_error": {"draws": 10, "walked_min": 9},
                       "mfpt": {"episodes": 4, "max_steps": 20}}}


def _space() -> dict[str, Any]:
    return {"space": {"k_d2@1": {"low": 500, "high": 900}, "th_b": {"low": 84, "high": 91}}}


def _load_gains(path: Path) -> Any:
    return Gains.from_yaml(path)


def _load_space(path: Path) -> Any:
    table2 = Gains.from_yaml(TABLE2)
    return load_selection(spec=str(path), start=table2, reference=table2)


#: (schema, a valid document, the loader, the path of the schema's mapping in the document)
CASES: list[tuple[Schema, Callable[[], dict[str, Any]], Callable[[Path], Any], tuple[Any, ...]]] = [
    (GAIN_FILE, _gains, _load_gains, ()),
    (LEG_TABLE, _per_leg_gains, _load_gains, ("left",)),
    (STATE_ROW, _gains, _load_gains, ("states", 2)),
    (STUDY, _study, load_study_spec, ()),
    (SCENARIO, _study, load_study_spec, ("scenarios", 0)),
    (PUSH, _study, load_study_spec, ("scenarios", 0, "pushes", 0)),
    (FAMILY, _study, load_study_spec, ("scenarios", 0, "family")),
    (FAMILY_PUSH, _study, load_study_spec, ("scenarios", 0, "family", "push")),
    (TARGET_SPEED, _study, load_study_spec, ("constraints", "target_speed")),
    (CONSTRAINT, _study, load_study_spec, ("constraints", "model_error")),
    (GAIN_ENTRY, _study, load_study_spec, ("space", "k_d2@1")),
    (ANGLE_ENTRY, _study, load_study_spec, ("space", "th_b")),
    (SPACE_FILE, _space, _load_space, ()),
    (LIBRARY, _library, load_library_spec, ()),
    (PER_SPEED, _library, load_library_spec, ("per_speed", 0.81)),
    (VERIFY, _library, load_library_spec, ("verify",)),
    (PUSH_CHECK, _library, load_library_spec, ("verify", "pushes")),
    (MODEL_ERROR_CHECK, _library, load_library_spec, ("verify", "model_error")),
    (MFPT_CHECK, _library, load_library_spec, ("verify", "mfpt")),
    (REFINE, _library, load_library_spec, ("refine",)),
]
IDS = [schema.name for schema, *_ in CASES]


def _at(data: dict[str, Any], where: tuple[Any, ...]) -> dict[str, Any]:
    for key in where:
        data = data[key]
    return data


def _refused(tmp_path: Path, data: dict[str, Any], load: Callable[[Path], Any]) -> str:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ConfigError) as exc:
        load(path)
    message = str(exc.value)
    assert message.startswith(f"{path}: ") and "\n" not in message, message
    return message.removeprefix(f"{path}: ")


def _prefix(where: tuple[Any, ...]) -> str:
    return "".join(f"{k}." for k in where)


@pytest.mark.parametrize("schema, make, load, where", CASES, ids=IDS)
def test_the_valid_document_of_each_schema_loads(schema, make, load, where, tmp_path):
    """The documents the other tests spoil are valid as they are (so each refusal is the spoilt field's)."""
    path = tmp_path / "good.yaml"
    path.write_text(yaml.safe_dump(make(), sort_keys=False))
    load(path)


@pytest.mark.parametrize("schema, make, load, where", CASES, ids=IDS)
def test_a_misspelt_key_names_the_declared_one(schema, make, load, where, tmp_path):
    for field in schema.fields:
        data = make()
        _at(data, where)[field.key + field.key[-1]] = 1
        message = _refused(tmp_path, data, load)
        assert message.startswith(f"{_prefix(where)}{field.key}{field.key[-1]}: unknown key (allowed: "), message
        assert f"; did you mean {field.key}?" in message and ", ".join(schema.keys) in message, message


def _out_of_bounds(field: Field) -> list[Any]:
    values: list[Any] = []
    if field.lo is not None:
        values.append(field.lo if field.lo_strict else field.lo - 1)
    if field.hi is not None:
        values.append(field.hi if field.hi_strict else field.hi + 1)
    return [int(v) if field.kind is Kind.WHOLE else float(v) for v in values]


BOUNDED = [(schema, make, load, where, field, value) for schema, make, load, where in CASES
           for field in schema.fields for value in _out_of_bounds(field)]


@pytest.mark.parametrize("schema, make, load, where, field, value", BOUNDED,
                         ids=[f"{c[0].name}.{c[4].key}={c[5]}" for c in BOUNDED])
def test_a_value_out_of_its_declared_bounds_names_field_and_value(schema, make, load, where, field, value, tmp_path):
    data = make()
    _at(data, where)[field.key] = [value, value] if field.kind is Kind.NUMBERS else value
    message = _refused(tmp_path, data, load)
    path = f"{_prefix(where)}{field.key}" + (".0" if field.kind is Kind.NUMBERS else "")
    shown = str(value) if isinstance(value, int) else repr(value)
    assert message.startswith(f"{path} = {shown}: "), message
    bound = field.lo if value == (field.lo if field.lo_strict else (field.lo or 0) - 1) else field.hi
    assert f"{bound:g}" in message, message


REQUIRED = [(schema, make, load, where, field) for schema, make, load, where in CASES
            for field in schema.fields if field.required and field.key in _at(make(), where)]


@pytest.mark.parametrize("schema, make, load, where, field", REQUIRED,
                         ids=[f"{c[0].name}.{c[4].key}" for c in REQUIRED])
def test_a_required_field_left_out_is_named(schema, make, load, where, field, tmp_path):
    data = make()
    del _at(data, where)[field.key]
    message = _refused(tmp_path, data, load)
    assert message.startswith(f"{_prefix(where)}{field.key}: missing"), message


def test_the_schemas_hold_what_the_readers_build():
    """The declared defaults are the dataclasses' (one source): the library's checks and refine settings."""
    from walktune.library.refine_settings import RefineSettings
    from walktune.library.spec import MfptCheck, ModelErrorCheck, PushCheck

    for schema, cls in ((PUSH_CHECK, PushCheck), (MODEL_ERROR_CHECK, ModelErrorCheck), (MFPT_CHECK, MfptCheck),
                        (REFINE, RefineSettings)):
        assert {f.key: f.default for f in schema.fields} == vars(cls()), schema.name


@pytest.mark.parametrize("args, edit", [
    (["simulate", "--gains", "{bad}", "--duration", "1"], lambda: {**_gains(), "th_bb": 80}),
    (["tune", "{bad}"], lambda: {**_study(), "n_trials": 0}),
    (["optimize", "--actuation", "ideal", "--space", "{bad}", "--out", "{out}"],
     lambda: {"space": {"th_b": {"low": 84, "high": 900}}}),
    (["library", "{bad}", "--report"], lambda: {**_library(), "speed_tol": -1}),
], ids=["gains", "study", "space", "library"])
def test_a_bad_file_of_each_format_exits_2_with_one_line(args, edit, tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(edit(), sort_keys=False))
    argv = [a.format(bad=bad, out=tmp_path / "o.yaml") for a in args]
    assert main(argv, rollout=fake_rollout) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(bad) in err, err
    assert not (tmp_path / "o.yaml").exists()


def test_the_docs_tables_are_the_schemas():
    """docs/file-formats.md shows every schema of this file, each table as `markdown_table` makes it."""
    text = PAGE.read_text()
    assert render_tables(text) == text, "docs/file-formats.md is stale: run python tests/test_file_formats.py"
    for schema, *_ in CASES:
        assert f":{_name_of(schema)} -->" in text, schema.name


def _name_of(schema: Schema) -> str:
    """The name this file imports `schema` by (the name the page's marker gives)."""
    return next(k for k, v in globals().items() if v is schema)


if __name__ == "__main__":
    PAGE.write_text(render_tables(PAGE.read_text()))
