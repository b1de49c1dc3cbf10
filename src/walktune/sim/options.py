"""The simulator's numerical options: `SimOptions` and its `Integrator` axis.

The other axes of the options are their layers' enums: how sliding
constraints are held (`walktune.plant.variant.Sliding`) and the order of
the candidate modes (`walktune.sim.modes.Preference`).
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from walktune.plant.variant import Sliding
from walktune.sim.modes import Preference

__all__ = ["Integrator", "Preference", "SimOptions", "Sliding"]


class Integrator(StrEnum):
    """How a rollout steps the flow between events: DP5, Dormand-Prince 5(4)
    with error control in compiled C (`walktune.sim.adaptive`), or RK4, fixed
    steps of `SimOptions.dt`."""

    DP5 = "dp5"
    RK4 = "rk4"


@dataclass(frozen=True, kw_only=True)
class SimOptions:
    """Numerical options. dt: RK4 step, s; baumgarte: rate w of the drift
    terms, 1/s; h_min: torso CoM height under which the biped has fallen, m;
    touch_gap (m) / touch_vel (m/s): a point this close to its surface and
    not separating is a contact candidate; max_events: event budget;
    chatter_window (s) / chatter_events: more events than this within the
    window is chattering; max_wall: wall-time budget, s; sliding (a
    `Sliding`, QP or BLEND): how `joints` holds a contact that has no
    consistent mode: QP (eq. (13)
    with zero force on it: the torques minimize the acceleration error
    subject to a ground that cannot pull) or BLEND (the prototype's
    Filippov blend of the controllers with and without it); prefer (a
    `Preference`): the order in which consistent modes are preferred
    (`candidate_modes`);
    multi_step: RK4 takes runs of MULTI whole steps of dt where every
    guard is armed and the run ends by the next stop time (the compiled
    driver's io.multi; the same steps as single ones but where a stop time
    is within 1e-12 s of a run's end); max_sliding: at most
    this many constraints held by the equivalent control at once (`joints`);
    blend_states: the equivalent control blends the controllers of the leg
    states with and without the sliding constraint (True) or keeps the
    current mode's leg states on both sides (False); min_dt: a rollout
    that diverges at dt is run again at dt / 2, down to min_dt (s; RK4 at
    2 ms is accurate for walking gaits, but wild gain sets can blow it up);
    record_events: also record the state just before each reset (at the
    event time), so that the metrics' integrals end at the event;
    integrator (an `Integrator`): DP5 (the default: Dormand-Prince 5(4) with error control,
    stepped in compiled code, `walktune.sim.adaptive`; the work integrals of
    the costs of transport are integrated with the state) or RK4 (fixed
    steps of dt; `simulate(dt=...)` selects it); rtol, atol: the error
    tolerances of DP5 (relative, and absolute in rad, m, rad/s, m/s; the
    defaults hold every metric of bench/reference.json within 0.04 %);
    hmax: its largest step, s; wtol: absolute tolerance of the work
    integrals in its error norm, J (0: the state's error alone sets the
    step; the integrals are then still 5th order where the power is smooth).

    Keyword-only; the axes must be their enums (a string is refused with a
    TypeError that names the enum to use)."""

    dt: float = 2e-3
    baumgarte: float = 100.0
    h_min: float = 0.8
    touch_gap: float = 1e-5
    touch_vel: float = 1e-4
    max_events: int = 5000
    chatter_window: float = 0.05
    chatter_events: int = 100
    max_wall: float = 120.0
    sliding: Sliding = Sliding.QP
    prefer: Preference = Preference.CONTACTS
    multi_step: bool = True
    max_sliding: int = 4
    min_dt: float = 5e-4
    record_events: bool = True
    blend_states: bool = True
    integrator: Integrator = Integrator.DP5
    rtol: float = 1e-5
    atol: float = 1e-6
    hmax: float = 7e-3
    wtol: float = 0.0
    atol_rate: float | None = None

    def __post_init__(self) -> None:
        for name, enum, allowed in (("integrator", Integrator, tuple(Integrator)),
                                    ("sliding", Sliding, (Sliding.QP, Sliding.BLEND)),
                                    ("prefer", Preference, tuple(Preference))):
            value = getattr(self, name)
            if not isinstance(value, enum) or value not in allowed:
                choices = " or ".join(f"{enum.__name__}.{a.name}" for a in allowed)
                got = f"the {type(value).__name__} {value!r}" if not isinstance(value, enum) else f"{value!r}"
                raise TypeError(f"SimOptions: {name} must be {choices} ({enum.__module__}), got {got}")
