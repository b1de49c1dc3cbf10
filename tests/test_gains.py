"""walktune.controller.gains: Tables II/III as Gains, YAML I/O, flat names."""
from __future__ import annotations

import math
import random
from dataclasses import replace

import numpy as np
import pytest

from walktune.config import repo_configs_dir
from walktune.controller.gains import Gains
from walktune.controller.leg_gains import LegStateGains
from walktune.errors import ConfigError

GAINS = repo_configs_dir() / "gains"
D = math.radians

# Table II of the paper, columns k_d2, k_d3, k_d4, b_d2, b_d3, b_d4, th_l (deg), th_a (deg).
TABLE2_LEG = {
    1: (700, 30, 20, 300, 5, 15, 68, 0),
    2: (70, 30, 20, 1, 5, 15, 122, 0),
    3: (70, 0, 5, 1, 1, 1, 122, 10),
    4: (0, 30, 5, 0, 5, 1, None, 0),
}


def expected_vector(k1, b1, thb, right, left):
    def leg(row):
        *kb, thl, tha = row
        return [*kb, 0.0 if thl is None else D(thl), D(tha)]

    return np.array([k1, b1, D(thb), *leg(right), *leg(left)])


@pytest.fixture
def table2() -> Gains:
    return Gains.from_yaml(GAINS / "table2.yaml")


def test_table2_vector_matches_the_table(table2):
    assert table2.name == "table2"
    for sr in range(1, 5):
        for sl in range(1, 5):
            v = table2.vector(sr, sl)
            assert v.shape == (19,)
            np.testing.assert_array_equal(v, expected_vector(400, 50, 87.5, TABLE2_LEG[sr], TABLE2_LEG[sl]))
    assert table2.right[3].th_l is None  # the table's "-"
    assert table2.th_b == pytest.approx(1.52716, abs=1e-5)  # 87.5 deg in rad
    assert table2.symmetric


def test_table3_and_the_speed_variants():
    t3 = Gains.from_yaml(GAINS / "table3.yaml")
    np.testing.assert_array_equal(
        t3.vector(3, 2),
        expected_vector(500, 35, 84, (65, 0, 5, 1.5, 1.25, 2, 125, 5), (65, 40, 10, 1.5, 3, 10, 125, 0)),
    )
    assert t3.get("b_d4@4") == 2 and t3.get("th_l@1") == 67
    table2 = Gains.from_yaml(GAINS / "table2.yaml")
    slow = Gains.from_yaml(GAINS / "table2_slow.yaml")
    fast = Gains.from_yaml(GAINS / "table2_fast.yaml")
    assert slow == table2.with_values({"k_d2@1": 600})  # Fig. 6
    assert fast == table2.with_values({"k_d2@1": 800})  # Fig. 5
    assert slow != table2


def test_vector_rejects_bad_leg_states(table2):
    with pytest.raises(ValueError):
        table2.vector(0, 1)
    with pytest.raises(ValueError):
        table2.vector(1, 5)


def test_yaml_round_trip_is_exact(tmp_path, table2):
    path = tmp_path / "g.yaml"
    table2.to_yaml(path)
    back = Gains.from_yaml(path)
    assert back == table2
    assert back.name == "table2"
    np.testing.assert_array_equal(back.vector(2, 4), table2.vector(2, 4))
    # Tuned angles (deg) that a plain radians -> degrees -> radians trip would change
    rng = random.Random(3)
    hard = []
    while len(hard) < 6:
        d = rng.uniform(-20, 130)
        if D(math.degrees(D(d))) != D(d):
            hard.append(d)
    values = {f"th_a@{s}": hard[s - 1] for s in range(1, 5)}
    values.update({"th_b": hard[4], "right.th_l@1": hard[5], "k_d2@2": rng.uniform(0, 100)})
    tuned = table2.with_values(values)
    tuned.to_yaml(path)
    assert Gains.from_yaml(path) == tuned


def test_provenance_is_kept_apart(tmp_path, table2):
    path = tmp_path / "best.yaml"
    table2.to_yaml(path, provenance={"study": "s1", "trial": np.int64(17), "value": np.float64(0.25)})
    gains, provenance = Gains.load_with_provenance(path)
    assert gains == table2
    assert provenance == {"study": "s1", "trial": 17, "value": 0.25}
    assert Gains.from_yaml(path) == table2
    assert "provenance" not in gains.to_dict()
    assert Gains.load_with_provenance(GAINS / "table2.yaml")[1] == {}


def test_to_yaml_with_bad_provenance_leaves_the_file_alone(tmp_path, table2):
    path = tmp_path / "g.yaml"
    table2.to_yaml(path)
    before = path.read_text()
    with pytest.raises(ConfigError):
        table2.to_yaml(path, provenance=["not", "a", "mapping"])
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["g.yaml"]


def test_right_left_files(tmp_path, table2):
    text = (GAINS / "table2.yaml").read_text()
    states = text[text.index("states:"):]
    indented = "\n".join("  " + line for line in states.splitlines())
    left = indented.replace("k_d4: 20,", "k_d4: 25,", 1)  # left leg, state 1
    path = tmp_path / "asym.yaml"
    path.write_text(f"th_b: 87.5\nright:\n{indented}\nleft:\n{left}\n")
    gains = Gains.from_yaml(path)
    assert not gains.symmetric
    assert gains.right == table2.right
    assert gains.left[0].k_ankle == 25 and gains.left[1:] == table2.left[1:]
    assert gains.vector(1, 1)[5] == 20 and gains.vector(1, 1)[13] == 25
    assert gains.get("right.k_d4@1") == 20 and gains.get("left.k_d4@1") == 25
    with pytest.raises(ConfigError, match="k_d4@1 differs between the legs"):
        gains.get("k_d4@1")
    out = tmp_path / "out.yaml"
    gains.to_yaml(out)
    assert "right" in gains.to_dict() and "states" not in gains.to_dict()
    assert Gains.from_yaml(out) == gains
    assert table2.with_values({"left.k_d4@1": 25}) == gains


def test_flat_names_get_and_with_values(table2):
    names = table2.names()
    assert names[:4] == ["th_b", "k_d1", "b_d1", "k_d2@1"] and names[-1] == "th_a@4"
    assert "th_l@4" not in names and "th_l@3" in names
    assert len(names) == 3 + 4 * 8 - 1
    per_leg = table2.names(per_leg=True)
    assert "right.k_d2@1" in per_leg and "left.th_a@4" in per_leg and "k_d2@1" not in per_leg
    assert {n: table2.get(n) for n in ("th_b", "k_d1", "b_d1", "k_d2@1", "th_l@2", "th_a@3")} == {
        "th_b": 87.5, "k_d1": 400, "b_d1": 50, "k_d2@1": 700, "th_l@2": 122, "th_a@3": 10,
    }
    new = table2.with_values({"th_b": 85, "k_d2@1": 650, "right.th_a@3": 12, "k_d2@4": 5, "th_l@4": 100})
    assert new is not table2 and table2.get("k_d2@1") == 700  # the original is unchanged
    assert new.th_b == D(85) and new.get("k_d2@1") == 650
    assert new.right[2].th_a == D(12) and new.left[2].th_a == D(10)
    assert new.right[3].k_hip == 5 and new.left[3].th_l == D(100)
    assert new.with_values({"k_d2@4": 0, "th_l@4": None}).right[3] == table2.right[3]
    # every name round-trips through get/with_values
    for name in names:
        assert table2.with_values({name: table2.get(name)}) == table2


@pytest.mark.parametrize(
    "values, expected",
    [
        ({"k_d5@1": 1}, "with_values: 'k_d5@1': unknown gain name; names are th_b"),
        ({"k_d2@5": 1}, "'k_d2@5': unknown gain name"),
        ({"k_d2@1": -1}, "with_values: k_d2@1 = -1: must be >= 0 (stiffness and damping cannot be negative)"),
        ({"k_d2@1": "700"}, "with_values: k_d2@1 = '700': expected a number"),
        ({"b_d1": float("nan")}, "with_values: b_d1 = nan: expected a finite number"),
        ({"k_d2@4": 10}, "with_values: right leg, state 4: th_l may be unset ('-') only where k_d2 = b_d2 = 0"
                          " (Table II's '-'); here k_d2 = 10, b_d2 = 0; set th_l@4 too"),
        ({"th_l@1": None}, "right leg, state 1: th_l may be unset ('-') only where k_d2 = b_d2 = 0"),
        ({"k_d2@1": 1, "right.k_d2@1": 2}, "right.k_d2@1: right leg's k_d2@1 is also set by k_d2@1"),
    ],
)
def test_with_values_errors(table2, values, expected):
    with pytest.raises(ConfigError) as excinfo:
        table2.with_values(values)
    assert "\n" not in str(excinfo.value)
    assert expected in str(excinfo.value)


def test_get_unset_th_l(table2):
    with pytest.raises(ConfigError, match="th_l@4 is not set"):
        table2.get("th_l@4")


def test_dataclasses_validate_when_built(table2):
    row = table2.right[0]
    with pytest.raises(ConfigError, match="k_hip = -1: must be >= 0"):
        replace(row, k_hip=-1)
    with pytest.raises(ConfigError, match="th_a = nan"):
        replace(row, th_a=math.nan)
    with pytest.raises(ConfigError, match=r"LegStateGains: th_l = None: th_l may be unset \('-'\) only where k_d2 = b_d2 = 0"):
        replace(row, th_l=None)
    with pytest.raises(ConfigError, match="b_torso = inf"):
        replace(table2, b_torso=math.inf)
    with pytest.raises(ConfigError, match="right must be 4 LegStateGains"):
        replace(table2, right=table2.right[:3])
    with pytest.raises(Exception):
        table2.k_torso = 1.0  # frozen
    assert LegStateGains(1, 2, 3, 4, 5, 6, 0.5, 0.1).as_tuple() == (1, 2, 3, 4, 5, 6, 0.5, 0.1)


def table2_text() -> str:
    return (GAINS / "table2.yaml").read_text()


# Each bad file: (file text, the field the message must name, a phrase of the message).
BAD_FILES = {
    "malformed YAML": (table2_text().replace("states:", "states: [", 1), "malformed YAML at line", ""),
    "unknown key": (table2_text().replace("k_d3: 30", "k_d3x: 30", 1), "states.1.k_d3x", "unknown key"),
    "unknown top-level key": (table2_text() + "speed: 1\n", "speed", "unknown key"),
    "number as text": (table2_text().replace("k_d2: 700", "k_d2: '700'", 1), "states.1.k_d2 = '700'",
                       "expected a number"),
    "not a number": (table2_text().replace("k_d2: 700", "k_d2: abc", 1), "states.1.k_d2 = 'abc'",
                     "expected a number"),
    "NaN": (table2_text().replace("b_d3: 5,", "b_d3: .nan,", 1), "states.1.b_d3 = nan", "finite"),
    "negative gain": (table2_text().replace("k_d4: 5,", "k_d4: -5,", 1), "states.3.k_d4 = -5",
                      "must be >= 0 (stiffness and damping cannot be negative)"),
    "th_l null with nonzero k_d2": (table2_text().replace("th_l: 122, th_a: 10", "th_l: null, th_a: 10"),
                                    "states.3.th_l = null", "may be unset ('-') only where k_d2 = b_d2 = 0"),
    "unequal k_d1": (table2_text().replace("2: {k_d1: 400", "2: {k_d1: 450"), "states.2.k_d1 = 450",
                     "torso gains never switch"),
    "unequal b_d1": (table2_text().replace("4: {k_d1: 400, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 50",
                                           "4: {k_d1: 400, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 5"),
                     "states.4.b_d1 = 5", "states.1.b_d1 = 50"),
    "missing state": ("\n".join(line for line in table2_text().splitlines() if not line.startswith("  3:")),
                      "states.3", "missing"),
    "state 5": (table2_text().replace("  4: {", "  5: {"), "states.5", "unknown key"),
    "missing column": (table2_text().replace("th_a: 10", "", 1).replace(", }", "}"), "states.3.th_a",
                       "missing"),
    "missing th_b": (table2_text().replace("th_b: 87.5", ""), "th_b", "missing"),
    "states and right": (table2_text() + "right: {states: {}}\n", "states", "not both"),
    "right without left": (table2_text().replace("states:", "right:\n states:"), "left", "missing"),
    "name not text": (table2_text().replace("name: table2", "name: [a]"), "name", "expected text"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_gain_files(tmp_path, case):
    text, field, phrase = BAD_FILES[case]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as excinfo:
        Gains.from_yaml(path)
    message = str(excinfo.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: {field}"), message
    assert phrase in message, message


def test_missing_gain_file(tmp_path):
    with pytest.raises(ConfigError, match=r"missing\.yaml: file not found$"):
        Gains.from_yaml(tmp_path / "missing.yaml")


def test_from_dict_names_its_source():
    with pytest.raises(ConfigError, match=r"^<dict>: th_b: missing \(required\)$"):
        Gains.from_dict({"states": {}})


# ---- the one gain layout (controller/gain_layout.py) -------------------------------------------------------


def test_gain_table_and_vector_share_one_layout(tmp_path):
    """Every entry of the kernels' table (67,) is the same number as the vector
    (19,) of eq. (16) for that leg state, and both are the file's table."""
    from walktune.controller import gain_layout as GL

    text = (GAINS / "table3.yaml").read_text()
    states = "\n".join("  " + line for line in text[text.index("states:"):].splitlines())
    path = tmp_path / "asym.yaml"
    path.write_text(f"th_b: 84\nright:\n{states}\nleft:\n{states.replace('k_d4: 10,', 'k_d4: 12,', 1)}\n")
    gains = Gains.from_yaml(path)  # the legs differ: a swapped leg index would show
    table = gains.table()
    assert table.shape == (GL.N_TABLE,) == (67,) and GL.N_VECTOR == 19
    np.testing.assert_array_equal(table[:3], [500, 35, D(84)])
    for sr in GL.LEG_STATES:
        for sl in GL.LEG_STATES:
            g = gains.vector(sr, sl)
            for leg, state in ((0, sr), (1, sl)):
                for col in range(GL.N_LEG):
                    assert g[GL.vector_index(leg, col)] == table[GL.table_index(leg, state, col)]
    # the named columns against the paper's Table III (left k_d4@1 changed to 12)
    assert table[GL.table_index(1, 1, GL.K_ANKLE)] == 12 and table[GL.table_index(0, 1, GL.K_ANKLE)] == 10
    assert table[GL.table_index(0, 3, GL.B_KNEE)] == 1.25 and table[GL.table_index(1, 2, GL.TH_L)] == D(125)
    assert table[GL.table_index(0, 4, GL.TH_L)] == 0.0  # Table III's "-"
    assert sorted(GL.table_index(leg, s, c) for leg in (0, 1) for s in GL.LEG_STATES for c in range(8)) == list(
        range(3, 67))  # every slot once
    np.testing.assert_array_equal(gains.leg_table()[1, 0], table[GL.table_index(1, 1, 0):GL.table_index(1, 1, 8)])


def test_feedback_reads_the_layout(table2):
    """Q_d of eq. (16) with one gain raised in the vector changes the element that gain belongs to."""
    from walktune.controller import gain_layout as GL
    from walktune.controller.feedback import elements

    q = np.array([0, 1, 1.5, 1.3, 1.2, 0.1, 1.9, 1.7, 0.05])
    qd = np.zeros(9)
    g = table2.vector(1, 3)
    tau, _ = elements(q, qd, g)
    # element order: torso, right thigh, knee, ankle, left thigh, knee, ankle
    for (leg, col), element in {(0, GL.K_HIP): 1, (0, GL.K_ANKLE): 3, (1, GL.K_KNEE): 5, (1, GL.K_ANKLE): 6}.items():
        g2 = g.copy()
        g2[GL.vector_index(leg, col)] += 1.0
        changed = np.flatnonzero(elements(q, qd, g2)[0] != tau)
        assert changed.tolist() == [element], (leg, col)


# ---- angles: an error beyond 360 degrees, a warning outside the meaningful range ---------------------


@pytest.mark.parametrize("old, new, field", [
    ("th_l: 68,", "th_l: 6800,", "states.1.th_l = 6800: must be <= 360 (angles are in degrees)"),
    ("th_a: 10}", "th_a: -361}", "states.3.th_a = -361: must be >= -360 (angles are in degrees)"),
    ("th_b: 87.5", "th_b: 1527.16", "th_b = 1527.16: must be <= 360 (angles are in degrees)"),
])
def test_angles_beyond_a_turn_are_errors(tmp_path, old, new, field):
    path = tmp_path / "bad.yaml"
    path.write_text(table2_text().replace(old, new, 1))
    with pytest.raises(ConfigError) as excinfo:
        Gains.from_yaml(path)
    assert str(excinfo.value) == f"{path}: {field}"


def test_angles_outside_the_meaningful_range_warn(tmp_path, caplog):
    path = tmp_path / "odd.yaml"
    path.write_text(table2_text().replace("th_l: 68,", "th_l: 200,", 1).replace("th_a: 10}", "th_a: -95}", 1))
    with caplog.at_level("WARNING", logger="walktune.controller.gains_io"):
        gains = Gains.from_yaml(path)
    assert gains.right[0].th_l == D(200)  # loaded
    assert [r.getMessage() for r in caplog.records] == [
        f"{path}: states.1.th_l = 200: outside the physically meaningful range [0, 180] deg for th_l",
        f"{path}: states.3.th_a = -95: outside the physically meaningful range [-90, 90] deg for th_a",
    ]


def test_the_papers_angles_are_in_range(caplog):
    """Tables II-III, the speed variants and the slope gains of Figs. 13-14 load without a warning."""
    from walktune.controller.leg_gains import ANGLE_RANGE_DEG
    from walktune.experiments.slopes import SLOPE_CASES, VARIANT_CASES, slope_overrides

    with caplog.at_level("WARNING"):
        sets = [Gains.from_yaml(p) for p in sorted(GAINS.glob("*.yaml"))]
    assert caplog.records == [] and len(sets) >= 5
    for case in SLOPE_CASES + VARIANT_CASES:
        for name, value in slope_overrides(case).items():
            key = name.split("@")[0]
            if key in ANGLE_RANGE_DEG:
                low, high = ANGLE_RANGE_DEG[key]
                assert low <= value <= high, (case.key, name, value)


def test_flat_angles_beyond_a_turn_are_errors(table2):
    with pytest.raises(ConfigError, match=r"^--grid: th_b = 400: must be <= 360 \(angles are in degrees\)$"):
        table2.with_values({"th_b": 400}, source="--grid")
    with pytest.raises(ConfigError, match=r"left.th_a@2 = -720: must be >= -360"):
        table2.with_values({"left.th_a@2": -720})
    with pytest.raises(ConfigError, match=r"LegStateGains: th_l = 7.0: must be <= 6.28"):
        replace(table2.right[0], th_l=7.0)  # rad, built directly


def test_cli_reports_a_bad_angle_in_one_line(tmp_path, capsys):
    from walktune.cli import main

    path = tmp_path / "bad.yaml"
    path.write_text(table2_text().replace("th_l: 68,", "th_l: 6800,", 1))
    assert main(["simulate", "--gains", str(path), "--duration", "0.1"]) == 2
    err = capsys.readouterr().err
    assert err == f"walktune: error: {path}: states.1.th_l = 6800: must be <= 360 (angles are in degrees)\n"


def test_study_space_angles_beyond_a_turn_are_errors(table2):
    """A study's bounds on an angle are degrees too: beyond 360 is an error when the file is read."""
    from walktune.config import Fields
    from walktune.tuning.space import load_space

    space = load_space(Fields({"th_l@1": {"low": -30, "high": 150}}, "s.yaml", "space"), table2)
    assert space.parameters[0].low == -30  # within a turn: accepted (angles may be negative)
    with pytest.raises(ConfigError, match=r"^s\.yaml: space\.th_b\.high = 6800: must be <= 360 \(angles are in "
                                          r"degrees\)$"):
        load_space(Fields({"th_b": {"low": 80, "high": 6800}}, "s.yaml", "space"), table2)
    with pytest.raises(ConfigError, match=r"space\.k_d2@1\.low = -1: must be >= 0"):
        load_space(Fields({"k_d2@1": {"low": -1, "high": 5}}, "s.yaml", "space"), table2)
