"""The typed plant layer: variants, a mode's flags, the per-state gains."""
import numpy as np
import pytest

import walktune as wt
from walktune.config.paths import repo_configs_dir
from walktune.controller.leg_state import leg_state
from walktune.plant.gains import gain_table, state_gains
from walktune.plant.layout import P
from walktune.plant.mode import FLAGS, N_FLAGS, Mode
from walktune.plant.variant import VARIANTS, Actuation, PlantVariant, Sliding


def test_variant_names_are_the_kernel_names_and_read_back():
    """Every (actuation, sliding, model_error, ground, actuators, friction) point has one
    name, the one the compiled libraries carry, and `of_name` reads it back
    (a robot's actuators in joints only)."""
    names = {PlantVariant(actuation=a, sliding=s, model_error=e, ground=g, actuators=r, friction=c).name
             for a in Actuation for s in Sliding for e in (False, True) for g in (False, True) for r in (False, True)
             for c in (False, True)
             if (a is Actuation.JOINTS or s is Sliding.NONE) and (a is Actuation.JOINTS or not r)}
    held = PlantVariant(actuation=Actuation.JOINTS, actuators=True, sampled=True)  # the sampled controller's
    assert names | {held.name} == set(VARIANTS) and len(VARIANTS) == 37 + 36 and held.name == "held"
    assert VARIANTS[:37] == tuple(v for v in VARIANTS if not v.endswith("_fric"))  # today's first
    assert PlantVariant(actuation=Actuation.IDEAL, ground=True, friction=True).name == "ideal_ground_fric"
    assert all(PlantVariant.of_name(n).name == n for n in VARIANTS)
    assert PlantVariant(actuation=Actuation.JOINTS, model_error=True, ground=True).name == "joints_err_ground"
    assert PlantVariant(actuation=Actuation.JOINTS, sliding=Sliding.QP1, model_error=True, actuators=True).name == (
        "qp1_act_err")
    assert PlantVariant(actuation=Actuation.JOINTS, model_error=True, actuators=True, ground=True).name == (
        "joints_act_err_ground")
    with pytest.raises(ValueError, match="joints only"):
        PlantVariant(actuation=Actuation.IDEAL, actuators=True)
    with pytest.raises(ValueError, match="sampled controller needs"):
        PlantVariant(actuation=Actuation.JOINTS, sampled=True)
    with pytest.raises(ValueError, match="sampled controller needs"):
        PlantVariant(actuation=Actuation.JOINTS, actuators=True, sampled=True, ground=True)
    assert PlantVariant(actuation=Actuation.JOINTS, sliding=Sliding.BLEND).name == "slide"
    assert PlantVariant(actuation=Actuation.JOINTS, sliding=Sliding.QP1, model_error=True).name == "qp1_err"
    assert PlantVariant(actuation=Actuation.IDEAL, model_error=True).name == "ideal_err"
    for name in VARIANTS:
        assert PlantVariant.of_name(name).name == name


def test_a_string_or_positional_variant_fails_with_a_clear_error():
    with pytest.raises(TypeError, match="actuation must be an Actuation, got 'joints'"):
        PlantVariant(actuation="joints")
    with pytest.raises(TypeError):
        PlantVariant(Actuation.JOINTS)  # keyword-only
    with pytest.raises(ValueError, match="actuation ideal has no sliding qp"):
        PlantVariant(actuation=Actuation.IDEAL, sliding=Sliding.QP)
    with pytest.raises(ValueError, match="kernel variant 'joint': expected one of ideal, ideal_err, joints"):
        PlantVariant.of_name("joint")


def test_mode_flags_are_the_layouts_entries():
    """Mode.flags against the parameter layout packed by name."""
    for act, slide, fwd in ((0b010011, 0, 0b01), (0b110011, 0b000001, 0b10), (0b001111, 0b000100, 0b11)):
        mode = Mode(act, slide, fwd)
        p = P.pack({"act": [act >> i & 1 for i in range(6)], "slide": [slide >> i & 1 for i in range(6)],
                    "mon": mode.monitored(), "fwd": [fwd & 1, fwd >> 1 & 1]})
        assert mode.flags().shape == (N_FLAGS,) and np.array_equal(mode.flags(), p[FLAGS])


def test_state_gains_pick_the_leg_states_of_fig3():
    """The symbolic per-state selection of the flow (0/1 weights) gives the
    gains of `leg_state` (bit logic) for every held set and forward flags:
    brute-force over all 64 x 4."""
    gains = wt.Gains.from_yaml(repo_configs_dir() / "gains" / "tuned_efficient.yaml")  # every state's gains differ
    table = gain_table(gains)
    for act in range(64):
        for fwd in range(4):
            a = [float(act >> i & 1) for i in range(6)]
            f = [float(fwd & 1), float(fwd >> 1 & 1)]
            got = np.array(state_gains(table, a, f)).ravel()
            want = gains.vector(leg_state(act, 0, fwd), leg_state(act, 1, fwd))
            assert np.array_equal(got, want), (act, fwd)
