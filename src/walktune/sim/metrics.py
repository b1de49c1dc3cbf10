"""Metrics of a rollout (a typed `Metrics` result) over the sustained window (Fig. 7: T1 = 5 s, T2 = 10 s).

Costs of transport are work / (M g distance) (the paper's specific
mechanical cost of transport c_mt, adapted from the specific resistance):
- cot_positive: positive work of the six joint actuators of eq. (15)
  (Collins et al. 2005, the paper's ref. [14]), the headline and the paper's c_mt;
- cot_absolute: absolute work of the six actuators;
- cot_elements: positive work of the seven spring-damper elements of eq. (16);
- cot_total: positive work of the six actuators plus the motors' copper
  losses and the work dissipated by the joint friction (a robot profile's
  motor model and friction, `walktune.robot`; equal to cot_positive without them).
"""
from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from walktune.plant.layout import AUX
from walktune.sim.landings import landings, restrikes, step_times
from walktune.sim.status import Status

if TYPE_CHECKING:  # (result imports metrics)
    from walktune.sim.result import Event

__all__ = ["FRICTION_MIN_LOAD", "T1", "T2", "Metrics", "friction_ratio", "measure", "slip_friction", "window"]

T1, T2 = 5.0, 10.0
_NAN = float("nan")
#: fraction of the body weight a foot must carry for its friction ratio to
#: count (near touch-down and lift-off F_n -> 0 and |F_t| / F_n is ill-defined)
FRICTION_MIN_LOAD = 0.02
_NAN6 = (_NAN,) * 6
#: N m: a joint whose applied torque differs from eq. (15)'s by more than this is saturated
SATURATED_TOL = 1e-9


def window(duration: float) -> tuple[float, float]:
    """[T1, T2] of Fig. 7 for a 10 s run; the second half of shorter runs."""
    if duration >= T2:
        return T1, T2
    return duration / 2, duration


def _integral(t: np.ndarray, y: np.ndarray) -> float:
    if len(t) < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


@dataclass(frozen=True)
class Metrics(Mapping[str, Any]):
    """The metrics of one rollout, over the window of `window(duration)`.

    Read as attributes (`m.speed`) or as a read-only mapping (`m["speed"]`,
    `m.items()`, `dict(m)`); "stability" is read as `stride_spread` (its
    former name). NaN where a metric cannot be measured (a fall, too few
    strikes, a stall for the costs of transport).

    status, reason: how the rollout ended (`walktune.sim.status`);
    actuation: 'joints' or 'ideal'; t_end: s, simulated time reached;
    impacts: number of impacts of eq. (5); inconsistent_modes: mode
    selections with no consistent mode; events: number of events; steps:
    the steps taken over the run (`walktune.sim.landings.step_times`: a foot
    landing ahead of the other, not a bounce; the robustness episodes count
    the same); speed: m/s along the ground over the window (over the
    whole run after a fall); cot_positive, cot_absolute, cot_elements: costs
    of transport (module docstring), 1; double_support: fraction of the
    window with both feet on the ground; ground_pull: fraction of the window
    in which the eq. (15) torques need the ground to pull; peak_torque: N m,
    the largest joint torque; step_period: s and step_length: m, means over
    the window's strikes (its heel landings alone when a heel re-strikes,
    `walktune.sim.landings`); stride_spread: mean change of the state (q without
    x, and qdot; SI units mixed) between successive same-leg heel landings,
    0 on a limit cycle; wall_time: s, the rollout's wall time;
    inconsistent_time: s, time spent after a selection with no consistent
    mode; dt: s, the RK4 step of the rollout (after any halving), or the
    adaptive integrator's mean step (simulated time / accepted steps);
    terrain: the ground walked, as its spec (`walktune.ground.Terrain.spec`:
    'flat', 'slope:3', 'rough:sigma=0.01,corr=0.3,seed=1', ...);
    max_friction_ratio: over the whole run, the largest |F_t| / F_n of a foot
    on the ground (F_n: the normal forces of its held points, F_t: its
    no-slip force along the ground, eq. (7)), where F_n is at least
    `FRICTION_MIN_LOAD` of the body weight: the least friction coefficient
    under which no held foot would slip (today's feet never slip; NaN when
    no foot carried that load); max_impact_friction_ratio: the same for the
    impulses of the impacts of eq. (5) (`walktune.sim.reset.impact_friction_ratio`:
    a foot's tangential over its normal impulse, feet with a normal impulse
    of at least 0.01 N s).
    cot_total: 1, cot_positive plus the copper losses and joint friction
    (module docstring); peak_torque_joints: N m, the largest |u| per joint
    (right hip, knee, ankle, left hip, knee, ankle); saturated_fraction: 1,
    the fraction of the window in which each joint's torque is held at its
    limit (differs from eq. (15)'s); peak_power: W, the largest |u omega|
    of any joint. Over the window, like the others.
    friction: the feet's Coulomb coefficient mu (inf: no slip);
    slip_distance: m, over the whole run, the distance each foot (right,
    left) slid along the ground; friction_work: J, over the whole run, the
    work of the ground's friction forces on the slipping feet (never
    positive; 0 without slip); friction_loss: J, the same over the window,
    as a loss (>= 0); window_slip: m, the distance both feet slid over the
    window; tangential_impacts: the tangential impacts without collision
    taken where no mode was consistent (`walktune.sim.tangential`: a slipping
    foot stuck at once; 0 without friction).
    """

    status: Status
    reason: str
    actuation: str
    t_end: float
    impacts: int
    inconsistent_modes: int
    events: int
    steps: int
    speed: float = _NAN
    cot_positive: float = _NAN
    cot_absolute: float = _NAN
    cot_elements: float = _NAN
    double_support: float = _NAN
    ground_pull: float = _NAN
    peak_torque: float = _NAN
    step_period: float = _NAN
    step_length: float = _NAN
    stride_spread: float = _NAN
    wall_time: float = _NAN
    inconsistent_time: float = 0.0
    dt: float = _NAN
    terrain: str = "flat"
    max_friction_ratio: float = _NAN
    max_impact_friction_ratio: float = _NAN
    cot_total: float = _NAN
    peak_torque_joints: tuple[float, ...] = _NAN6
    saturated_fraction: tuple[float, ...] = _NAN6
    peak_power: float = _NAN
    friction: float = math.inf
    slip_distance: tuple[float, float] = (0.0, 0.0)
    friction_work: float = 0.0
    friction_loss: float = _NAN
    window_slip: float = _NAN
    tangential_impacts: int = 0

    _ALIASES: ClassVar[dict[str, str]] = {"stability": "stride_spread"}

    def __getitem__(self, key: str) -> Any:
        key = self._ALIASES.get(key, key)
        if key not in self._names():
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __len__(self) -> int:
        return len(self._names())

    @classmethod
    def _names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def with_(self, **changes: Any) -> Metrics:
        """A copy with some fields changed."""
        return replace(self, **changes)


def measure(biped: Any, *, t: np.ndarray, q: np.ndarray, active: np.ndarray, events: Sequence[Event],
            aux: np.ndarray, duration: float, slope: float, work: np.ndarray | None = None,
            friction: float = math.inf) -> dict[str, Any]:
    """Measured metrics of a trajectory: a dict with the `Metrics` fields
    from speed to stride_spread, `steps`, and `measured` (False when the
    window has too few samples or was not reached: only speed, over the
    whole run, is then measured); `run_speed` is the speed over the whole run.

    t: (N,) s; q: (N, 9); active: (N,) bit masks; events: `Event`s;
    aux: (N, AUX.size) kernel outputs at the samples; duration: s; slope: rad;
    work: (N, 3) or None: the work integrals at the samples (J; integrated
    with the state by the adaptive integrator, `walktune.plant.aux.work_rates`):
    the costs of transport are then their differences over the window, else
    the trapezoid of the sampled powers. friction: the feet's Coulomb
    coefficient (finite: the friction metrics from the aux entries slip,
    f_t, v_t of the friction variants).
    """
    a, b = window(duration)
    sel = (t >= a - 1e-9) & (t <= b + 1e-9)
    strikes = [e for e in events if e.kind == "strike"]
    fric = math.isfinite(friction)
    m: dict[str, Any] = {"steps": len(step_times(biped, events, None)[0]), "measured": False, "run_speed": _NAN,
                         "max_friction_ratio": friction_ratio(aux, active, biped.params.M * biped.params.g,
                                                              slipping=fric)}
    if fric:
        m.update(slip_friction(t, aux))
        if sel.sum() >= 2:
            w = slip_friction(t[sel], aux[sel])
            m["friction_loss"], m["window_slip"] = 0.0 - w["friction_work"], sum(w["slip_distance"])
    if len(t) > 1 and t[-1] > 0:
        m["run_speed"] = float((q[-1, 0] - q[0, 0]) / t[-1])
    if sel.sum() < 3 or t[-1] < b - 1e-6:
        m["speed"] = m["run_speed"]
        return m
    m["measured"] = True
    ts = t[sel]
    tdir = np.array([math.cos(slope), math.sin(slope)])
    pos = q[sel][:, 0:2] @ tdir
    dist = float(pos[-1] - pos[0])
    m["speed"] = dist / (ts[-1] - ts[0])
    A = aux[sel]
    u, om = AUX.get(A.T, "u").T, AUX.get(A.T, "omega").T
    pj = u * om
    pe = AUX.get(A.T, "tau_el").T * AUX.get(A.T, "omega_el").T
    Mg = biped.params.M * biped.params.g
    denom = Mg * dist if dist > 1e-6 else _NAN
    if work is not None:
        W = np.asarray(work)[sel]
        pos, absolute, elements = ((W[-1] - W[0]) / denom).tolist()
    else:
        pos = _integral(ts, np.clip(pj, 0, None).sum(1)) / denom
        absolute = _integral(ts, np.abs(pj).sum(1)) / denom
        elements = _integral(ts, np.clip(pe, 0, None).sum(1)) / denom
    # a robot's losses (copper, friction; 0 without a motor model and friction):
    # the trapezoid of the sampled powers
    loss = AUX.get(A.T, "loss").T
    copper, friction = _integral(ts, loss[:, 0]) / denom, _integral(ts, loss[:, 1]) / denom
    m["cot_positive"], m["cot_absolute"], m["cot_elements"] = pos, absolute, elements
    m["cot_total"] = pos + copper + friction
    act = active[sel]
    both = ((act & 0b0011) > 0) & ((act & 0b1100) > 0)
    dts = np.diff(ts)
    m["double_support"] = float(np.sum(dts * both[:-1]) / (ts[-1] - ts[0]))
    pull = AUX.get(A.T, "pull")[0]
    m["ground_pull"] = float(np.sum(dts * (pull[:-1] < -1e-6)) / (ts[-1] - ts[0]))
    m["peak_torque"] = float(np.abs(u).max())
    m["peak_torque_joints"] = tuple(float(v) for v in np.abs(u).max(axis=0))
    sat = np.abs(AUX.get(A.T, "u_cut").T) > SATURATED_TOL
    m["saturated_fraction"] = tuple(float(v) for v in (dts[:, None] * sat[:-1]).sum(0) / (ts[-1] - ts[0]))
    m["peak_power"] = float(np.abs(pj).max())
    # the heel landings, by the rule over the whole run (`walktune.sim.landings`);
    # the steps: every strike of the window, or, when a heel re-strikes in it
    # (it bounces), the landings alone
    hl = [e for e in landings(strikes) if a <= e.t <= b]
    bounces = [e for e in restrikes(strikes) if a <= e.t <= b]
    wl = hl if bounces else [e for e in strikes if a <= e.t <= b]
    if len(wl) >= 2:
        st = np.array([e.t for e in wl])
        m["step_period"] = float(np.mean(np.diff(st)))
        xs = []
        for e in wl:
            P = biped.points(e.q)
            names = [n for n in e.detail.split(",") if n]
            xs.append(np.mean([P[n] @ tdir for n in names]))
        m["step_length"] = float(np.mean(np.abs(np.diff(xs))))
    # limit cycle: the change of the state (q without x, and qdot) between
    # successive heel landings of the same leg, both legs, over the window
    diffs = []
    for side in ("_r", "_l"):
        S = np.array([np.r_[e.q[1:], e.qdot] for e in hl if "heel" + side in e.detail])
        if len(S) >= 2:
            diffs += list(np.linalg.norm(np.diff(S, axis=0), axis=1))
    m["stride_spread"] = float(np.mean(diffs)) if len(diffs) >= 2 else _NAN
    return m


def slip_friction(t: np.ndarray, aux: np.ndarray) -> dict[str, Any]:
    """slip_distance ((2,) m) and friction_work (J) of `Metrics` over the
    samples t (N,), aux (N, AUX.size) of a friction variant: the trapezoid
    of |v_t| and of F_t v_t over each interval between two samples at which
    the foot slips the same way. A sample whose friction force is not finite
    (an event located where the mode's contact problem of eq. (7) with
    friction has no solution: its KKT matrix singular, at the Painleve-like
    states of `walktune.sim.tangential`) counts with the value at the other
    end of its interval (a rectangle instead of the trapezoid); an interval
    with neither end finite is left out. (A rollout records such an event's
    sample from the new mode's side, `Rollout._defined_event_sample`: this
    is the defence for a record that still has one.)"""
    t = np.asarray(t, float)
    aux = np.asarray(aux, float)
    if len(t) < 2:
        return {"slip_distance": (0.0, 0.0), "friction_work": 0.0}
    sl, ft, vt = AUX.get(aux.T, "slip").T, AUX.get(aux.T, "f_t").T, AUX.get(aux.T, "v_t").T
    dt = np.diff(t)
    dist: list[float] = []
    work = 0.0
    for foot in (0, 1):
        both = (sl[1:, foot] != 0) & (sl[1:, foot] == sl[:-1, foot])
        dist.append(float(np.sum(both * dt * 0.5 * (np.abs(vt[1:, foot]) + np.abs(vt[:-1, foot])))))
        pw = ft[:, foot] * vt[:, foot]
        ok = np.isfinite(pw)
        if ok.all():
            work += float(np.sum(both * dt * 0.5 * (pw[1:] + pw[:-1])))
        else:  # (see the docstring: the finite end of an interval stands for a non-finite one)
            a, b = np.where(ok[:-1], pw[:-1], pw[1:]), np.where(ok[1:], pw[1:], pw[:-1])
            use = both & (ok[:-1] | ok[1:])
            work += float(np.sum(np.where(use, dt * 0.5 * (a + b), 0.0)))
    return {"slip_distance": (dist[0], dist[1]), "friction_work": work}


def friction_ratio(aux: np.ndarray, active: np.ndarray, weight: float, slipping: bool = False) -> float:
    """The largest |F_t| / F_n of a foot over the samples (Metrics.max_friction_ratio).

    aux: (N, AUX.size); active: (N,) held sets; weight: M g, N. A foot's F_n
    is the sum of its held points' normal forces (lam rows 0-3), its F_t the
    sum of their no-slip forces (rows 4-7: a flat foot's heel row is not
    used, its force is on the toe's row); slipping: Coulomb friction, F_t is
    the aux entry f_t (the no-slip force, or -mu s F_n on a slipping foot)."""
    aux = np.asarray(aux, float)
    if aux.ndim != 2 or not len(aux):
        return _NAN
    lam = AUX.get(aux.T, "lam").T
    act = np.asarray(active, np.int64)
    best = _NAN
    for foot in (0, 1):
        fn, ft = np.zeros(len(aux)), np.zeros(len(aux))
        for k in (0, 1):
            held = (act >> (2 * foot + k) & 1).astype(bool)
            fn += np.where(held, lam[:, 2 * foot + k], 0.0)
            ft += np.where(held, lam[:, 4 + 2 * foot + k], 0.0)
        if slipping:
            ft = np.where((act >> 2 * foot & 0b11) > 0, AUX.get(aux.T, "f_t")[foot], 0.0)
        loaded = np.asarray(fn >= FRICTION_MIN_LOAD * weight)
        if loaded.any():
            r = float(np.max(np.abs(ft[loaded]) / fn[loaded]))
            best = r if math.isnan(best) or r > best else best
    return best


def metrics_of(measured: dict[str, Any], *, status: Status, reason: str, actuation: str, t_end: float, impacts: int,
               inconsistent_modes: int, events: int, wall_time: float, inconsistent_time: float,
               dt: float = _NAN, terrain: str = "flat", max_impact_friction_ratio: float = _NAN,
               friction: float = math.inf, tangential_impacts: int = 0) -> Metrics:
    """The `Metrics` of a rollout from `measure`'s dict and its status.

    Only a walking or stalled rollout keeps its window metrics (a fall keeps
    speed over the run); a stalled one has no cost of transport (work over
    next to no distance).
    """
    keep = {k: v for k, v in measured.items() if k not in ("measured", "run_speed")}
    if status not in (Status.WALKING, Status.STALLED) or not measured["measured"]:
        keep = {"steps": keep["steps"], "speed": measured["run_speed"],
                **{k: measured[k] for k in ("max_friction_ratio", "slip_distance", "friction_work") if k in measured}}
    if status == Status.STALLED:
        keep.update(cot_positive=_NAN, cot_absolute=_NAN, cot_elements=_NAN, cot_total=_NAN)
    return Metrics(status=status, reason=reason, actuation=str(actuation), t_end=float(t_end), impacts=impacts,
                   inconsistent_modes=inconsistent_modes, events=events, wall_time=wall_time,
                   inconsistent_time=inconsistent_time, dt=dt, terrain=terrain,
                   max_impact_friction_ratio=max_impact_friction_ratio, friction=float(friction),
                   tangential_impacts=tangential_impacts, **keep)
