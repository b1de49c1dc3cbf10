"""Sign conventions of the guards, the mode selection and event location
(as Drake's compass-gait witness-function tests): each guard is >= 0 while
the mode may go on and crosses below zero at its event."""
import numpy as np
import pytest

from walktune.sim import guards as G
from walktune.sim import reset
from walktune.plant.layout import AUX, GUARDS
from walktune.plant.mode import Mode
from walktune.plant.variant import Sliding
from walktune.sim.modes import Preference, candidate_modes, violation

TOE_R, HEEL_R, TOE_L, HEEL_L, KNEE_R, KNEE_L = (1 << i for i in range(6))


def aux_with(force=None, gdd=None, alpha=None, nu=None):
    """An aux vector with the given constraint forces (6,), gap accelerations, alpha, nu."""
    lam = np.zeros(10)
    if force is not None:
        lam[[0, 1, 2, 3, 8, 9]] = force
    return AUX.pack({"lam": lam, "gdd": np.zeros(6) if gdd is None else gdd,
                     "alpha": np.zeros(6) if alpha is None else alpha, "nu": np.zeros(6) if nu is None else nu})


# violation: the sign of each condition -------------------------------------
def test_held_contact_pushing_is_consistent_pulling_is_not():
    mode = Mode(HEEL_R)
    assert violation(mode, HEEL_R, aux_with(force=[0, 50.0, 0, 0, 0, 0])) == 0.0
    assert violation(mode, HEEL_R, aux_with(force=[0, -50.0, 0, 0, 0, 0])) == pytest.approx(0.05)


def test_free_candidate_separating_is_consistent_penetrating_is_not():
    mode = Mode(0)
    assert violation(mode, TOE_L, aux_with(gdd=[0, 0, 2.0, 0, 0, 0])) == 0.0
    assert violation(mode, TOE_L, aux_with(gdd=[0, 0, -2.0, 0, 0, 0])) == pytest.approx(2.0 - 1e-7)
    # a point that is not a candidate (in the air) is not judged
    assert violation(mode, 0, aux_with(gdd=[0, 0, -2.0, 0, 0, 0])) == 0.0


def test_locked_knee_is_not_watched():
    # heel_r held, knee_r at its stop: state 1, knee locked (bilateral): any force sign is fine
    mode = Mode(HEEL_R | KNEE_R)
    assert mode.monitored()[4] == 0.0
    assert violation(mode, HEEL_R | KNEE_R, aux_with(force=[0, 10.0, 0, 0, -100.0, 0])) == 0.0


def test_sliding_blend_inside_zero_one_is_consistent():
    mode = Mode(HEEL_R, slide=HEEL_R)
    assert violation(mode, HEEL_R, aux_with(alpha=[0, 0.4, 0, 0, 0, 0]), "blend") == 0.0
    assert violation(mode, HEEL_R, aux_with(alpha=[0, 1.5, 0, 0, 0, 0]), "blend") > 0.0
    assert violation(mode, HEEL_R, aux_with(alpha=[0, -0.5, 0, 0, 0, 0]), "blend") > 0.0


def test_sliding_qp_needs_nonnegative_multiplier_and_release_force():
    mode = Mode(HEEL_R, slide=HEEL_R)
    assert violation(mode, HEEL_R, aux_with(alpha=[0, 3.0, 0, 0, 0, 0], nu=[0, 2.0, 0, 0, 0, 0]), "qp") == 0.0
    assert violation(mode, HEEL_R, aux_with(alpha=[0, 3.0, 0, 0, 0, 0], nu=[0, -2.0, 0, 0, 0, 0]), "qp") > 0.0
    assert violation(mode, HEEL_R, aux_with(alpha=[0, -3.0, 0, 0, 0, 0], nu=[0, 2.0, 0, 0, 0, 0]), "qp") > 0.0


# candidate_modes: order and admissibility ----------------------------------
def test_candidate_modes_prefer_larger_held_sets_and_stay_within_candidates():
    cand = TOE_R | HEEL_R | TOE_L
    modes = list(candidate_modes(cand, sliding=False))
    assert modes[0] == Mode(cand)
    assert modes[-1] == Mode(0)
    assert all(m.act & ~cand == 0 and m.slide == 0 for m in modes)
    sizes = [m.act.bit_count() for m in modes]
    assert sizes == sorted(sizes, reverse=True)
    assert len(modes) == len(set(modes)) == 8  # every subset once


def test_candidate_modes_sliding_subsets_of_held():
    cand = TOE_R | HEEL_R
    modes = list(candidate_modes(cand, sliding=True, max_sliding=1))
    assert all(m.slide & ~m.act == 0 for m in modes)
    assert all(m.slide.bit_count() <= 1 for m in modes)
    assert Mode(cand, HEEL_R) in modes and Mode(cand, TOE_R) in modes
    # 'contacts': each plain mode before its sliding variants
    assert modes.index(Mode(cand)) < modes.index(Mode(cand, HEEL_R))
    natural = list(candidate_modes(cand, sliding=True, max_sliding=1, prefer=Preference.NATURAL))
    plain = [m for m in natural if not m.slide]
    assert natural[:len(plain)] == plain


def test_a_locked_knee_cannot_be_left_free():
    # heel on the ground (state 1) with the knee at its stop: the knee is locked
    cand = HEEL_R | KNEE_R
    modes = list(candidate_modes(cand, sliding=False))
    assert Mode(HEEL_R) not in modes            # heel held, locked knee left free: excluded
    assert Mode(HEEL_R | KNEE_R) in modes and Mode(KNEE_R) in modes
    # a locked knee never slides
    assert all(not m.slide & KNEE_R for m in candidate_modes(cand, sliding=True))


def test_select_mode_takes_the_first_consistent_and_reports_inconsistency():
    cand = TOE_R | HEEL_R

    def pulls_unless_free(x, mode):  # held points pull; free ones separate
        return np.zeros(GUARDS.size), aux_with(force=[-5.0, -5.0, 0, 0, 0, 0], gdd=[1.0, 1.0, 0, 0, 0, 0])

    sel = reset.select_mode(pulls_unless_free, np.zeros(18), cand, 0b11, sliding=False, max_sliding=4,
                            prefer=Preference.CONTACTS, resolution=Sliding.QP)
    assert sel.mode == Mode(0) and sel.consistent

    def always_pulls(x, mode):
        return np.zeros(GUARDS.size), aux_with(force=[-5.0, -5.0, 0, 0, 0, 0], gdd=[-1.0, -1.0, 0, 0, 0, 0])

    sel = reset.select_mode(always_pulls, np.zeros(18), cand, 0b11, sliding=False, max_sliding=4,
                            prefer=Preference.CONTACTS, resolution=Sliding.QP)
    assert not sel.consistent and sel.violation > 0 and sel.mode is not None


def test_event_kinds():
    assert reset.event_kind(Mode(TOE_L | HEEL_L), Mode(HEEL_R | TOE_L | HEEL_L), [1])[0] == "strike"
    assert reset.event_kind(Mode(HEEL_R), Mode(HEEL_R | TOE_R), [0])[0] == "touchdown"
    assert reset.event_kind(Mode(HEEL_R), Mode(HEEL_R | KNEE_R), [4]) == ("knee_stop", "knee_r")
    assert reset.event_kind(Mode(HEEL_R | TOE_R), Mode(TOE_R), []) == ("liftoff", "heel_r")
    assert reset.event_kind(Mode(TOE_R, fwd=0b01), Mode(TOE_R, fwd=0b11), [])[0] == "forward"


# guards ----------------------------------------------------------------------
def test_thresholds_force_on_held_gap_on_free():
    thr = G.thresholds(HEEL_R | KNEE_L)
    c = GUARDS.get(thr, "contact")
    assert c[1] == G.THR_FORCE and c[5] == G.THR_FORCE
    assert c[0] == c[2] == c[3] == c[4] == G.THR_GAP
    # a sticking foot's friction margin mu F_n - |F_t| is a force too
    assert (GUARDS.get(thr, "stick") == G.THR_FORCE).all()
    others = np.r_[GUARDS.slice("contact"), GUARDS.slice("stick")]
    assert (np.delete(thr, others) == G.THR_GAP).all()


def test_violated_and_arrival_and_fall():
    thr = G.thresholds(HEEL_R)
    g = np.ones(GUARDS.size)
    assert G.violated(g, thr) == []
    g[GUARDS.index("contact", 0)] = -1e-3        # toe_r (free) below the ground: an arrival
    g[GUARDS.index("contact", 1)] = -1e-3        # heel_r (held) pulls: a liftoff
    g[GUARDS.index("fall", 2)] = -1e-3           # left knee on the ground
    viol = G.violated(g, thr)
    assert viol == [0, 1, GUARDS.index("fall", 2)]
    assert G.is_arrival(0, HEEL_R) and not G.is_arrival(1, HEEL_R)
    assert not G.is_arrival(GUARDS.index("fall", 0), 0)
    assert G.fall_reason(viol) == "left knee touched the ground"
    assert G.fall_reason([0, 1]) is None
    armed = np.ones(GUARDS.size, bool)
    armed[0] = False
    assert G.violated(g, thr, armed) == [1, GUARDS.index("fall", 2)]
    # just above minus the threshold is not an event
    g2 = np.ones(GUARDS.size)
    g2[0] = -0.5 * G.THR_GAP
    assert G.violated(g2, thr) == []


@pytest.mark.parametrize("guard,expect_side", [(0, "before"), (1, "after")])
def test_locate_brackets_the_crossing(guard, expect_side):
    """A gap guard (an arrival) is located just before its crossing, a force
    guard just after, both to 1e-9 s."""
    t_cross, act = 0.37e-3, HEEL_R   # guard 0 (toe_r) free: a gap; guard 1 (heel_r) held: a force
    thr = G.thresholds(act)
    x0 = np.zeros(18)

    def advance(tau):
        x = x0.copy()
        x[0] = tau
        return x

    def guards_at(x):
        g = np.ones(GUARDS.size)
        g[guard] = (t_cross - x[0]) * 7.0 + 0.3 * (t_cross - x[0]) ** 2 * 1e3  # decreasing through 0
        return g

    tau, x, i = G.locate(advance, guards_at, x0, 1e-3, [guard], thr, act)
    assert i == guard
    crossing = t_cross + thr[guard] / 7.0  # where g = -thr (to first order)
    assert abs(tau - crossing) < 1e-9
    g_at = guards_at(x)[guard]
    if expect_side == "before":
        assert g_at >= -thr[guard]
    else:
        assert g_at < -thr[guard]
