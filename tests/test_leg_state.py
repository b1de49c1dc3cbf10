"""The four-state machine of each leg (Fig. 3), read from the contact set."""
from walktune.contact.constraints import mask
from walktune.controller.leg_state import knee_locked, leg_state


def test_states_from_contacts():
    assert leg_state(mask(["heel_r"]), 0) == 1
    assert leg_state(mask(["toe_r", "heel_r"]), 0) == 1
    assert leg_state(mask(["toe_r"]), 0) == 2
    assert leg_state(mask([]), 0) == 3
    assert leg_state(mask(["knee_r"]), 0) == 4                 # extended, forward swing leg
    assert leg_state(mask(["knee_r"]), 0, fwd=0b10) == 3       # extended but behind the hip: still swinging
    assert leg_state(mask(["knee_l", "toe_r"]), 1, fwd=0b10) == 4
    assert leg_state(mask(["toe_l"]), 1) == 2 and leg_state(mask(["toe_l"]), 0) == 3


def test_knee_lock_in_states_1_and_4_only():
    assert knee_locked(mask(["heel_r", "knee_r"]), 0)
    assert knee_locked(mask(["knee_r"]), 0)
    assert not knee_locked(mask(["knee_r"]), 0, fwd=0)
    assert not knee_locked(mask(["toe_r", "knee_r"]), 0)
    assert not knee_locked(mask(["heel_r"]), 0)
