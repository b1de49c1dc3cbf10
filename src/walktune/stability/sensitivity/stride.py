"""The exact Jacobian of the biped's stride map (`stride_jacobian`).

Internal differentiation of the numerical map that `BipedReturnMap` (and so
the finite-difference oracle, `walktune.stability.fixed_point.jacobian`)
evaluates: one RK4 rollout of the stride is traced (`walktune.sim.simulator.
tracing`: the steps, modes, parameters and events as the simulator took
them; read through the one adapter `_phases`), then its steps are replayed
by compiled tangent kernels (`walktune.stability.sensitivity.compiled.
LaneKernels`, specialized to each phase's contact mode, one C call per
phase: the exact derivative of each RK4 step of the flow of eq. (7) with
the torques of eq. (15) or Q_d of eq. (16), w.r.t. the state and the
no-slip anchors), and at
every event the tangent is mapped through the event's Jacobian at the
perturbed event time (`walktune.stability.sensitivity.saltation`):

- the time shift dt = -(g_x dx + g_p dp) / (g_x f-) of the guard that fired
  (a gap reaching zero: touch-down, knee-stop arrival; a held force
  reaching zero; a sliding multiplier or release force; a leg's forward
  flag), applied as dx- + f- dt;
- the reset's Jacobian: the plastic impact of eq. (5) with its active rows
  held fixed (qd+ = qd - M^-1 A^T (A M^-1 A^T)^-1 A qd on the rows the
  impact's solution holds), the identity for the other events; the anchors
  of newly held points move with the state (ds/dq dq).

The phases restart their clock at each event (the flow is autonomous), so
the post-event tangent needs no f+ term (`saltation.event_jacobian`). The
reduced coordinates enter through the chart's Jacobian (the implicit
function theorem on the section's gaps and velocity rows,
`chart_jacobian`). Grazing (g_x f- ~ 0) raises `saltation.GrazingEvent`;
an impact whose active set is degenerate (a multiplier at zero with its
row at rest) is counted in `StrideJacobian.degenerate_impacts`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from walktune.contact.constraints import active_rows
from walktune.contact.impact import impact
from walktune.controller.leg_state import knee_locked
from walktune.errors import SimulationError
from walktune.model.symbolic import CONSTRAINTS
from walktune.stability.sensitivity import plant
from walktune.stability.sensitivity.compiled import ensure
from walktune.stability.sensitivity.saltation import time_shift
from walktune.sim import simulator
from walktune.sim.landings import landings
from walktune.sim.surface import held_rows
from walktune.stability.coordinates import mirror
from walktune.stability.return_map import Crossing, strikes_of

__all__ = ["OWN_LANES", "EventsChanged", "StrideJacobian", "chart_jacobian", "crossing", "step_start",
           "stride_jacobian", "traced_crossing"]

#: `stride_jacobian(kernels=OWN_LANES)`: the lane kernels with every contact mode on its own library (mirror
#: False), whatever the caller below passes on. A study's exact floquet_max scores take these: a mode's mirror
#: image through the shared library agrees with its own to round-off (1e-15 of floquet_max), not to the bit, and
#: the scores a journal holds must come out the same when the study resumes.
OWN_LANES = "lanes_own"

_ANCHORS = plant.anchors_slice()


@dataclass(frozen=True)
class StrideJacobian:
    """A (dim, dim): d z+ / d z of the stride map at z; crossing: P(z);
    dperiod (dim,): d period / d z, s per unit of z; dstate (18, dim): d x+ /
    d z of the post-impact state; events: the event kinds passed (in
    order); min_cosine: the smallest |g_x f-| / (|g_x| |f-|) of a located
    event (grazing near 0); degenerate_impacts: impacts with a multiplier at
    zero and its row at rest; steps: RK4 steps replayed; extra (18 + 1, k):
    the tangents of the extra columns (d x+ and d period; `stride_jacobian`'s
    `extra`); C (3, dim): d indicators / d z (`INDICATORS`); per_event:
    per event (in `events`' order) d x / d z (18, dim) of the state right
    after it (at its perturbed time); work (with `work=True`): the stride's
    positive joint work, distance and cot_positive, each with its tangent
    ("dwork", "ddistance", "dcot_positive", (dim + k,)); per_event_time: per
    event d t / d z (dim,) of its time (s per unit of z, from the section);
    per_event_rate: per event d x / d t (18,) of the state right after it in
    its own time with the path before it held (the located step's rate through
    the reset: the direction in which a shift of that time moves the state;
    NaN for an event at a fixed step's start); times: per event its time in the traced rollout (s from the
    section's strike)."""

    z: np.ndarray
    A: np.ndarray
    crossing: Crossing
    dperiod: np.ndarray
    dstate: np.ndarray
    events: tuple[str, ...]
    min_cosine: float
    degenerate_impacts: int
    steps: int
    extra: np.ndarray | None = None
    C: np.ndarray | None = None
    per_event: tuple[np.ndarray, ...] = ()
    work: dict | None = None
    per_event_time: tuple[np.ndarray, ...] = ()
    per_event_rate: tuple[np.ndarray, ...] = ()
    times: tuple[float, ...] = ()


def chart_jacobian(coords, z, pf) -> np.ndarray:
    """d x / d z (18, dim) of `ReducedCoordinates.full` at z (implicit
    function theorem on the active gaps and the velocity rows A_S qd = 0)."""
    q, qd = coords.full(z)
    nq, dim = len(coords.q_ind), coords.dim
    _, J = coords._gaps(q)
    Jh = J[coords._hol]
    dq = np.zeros((9, dim))
    dq[list(coords.q_ind), np.arange(nq)] = 1.0
    dep = list(coords.q_dep)
    dq[dep] = -np.linalg.lstsq(Jh[:, dep], Jh[:, list(coords.q_ind)] @ dq[list(coords.q_ind)], rcond=None)[0]
    dqd = np.zeros((9, dim))
    dqd[list(coords.qd_ind), nq + np.arange(dim - nq)] = 1.0
    A = coords._A(q)
    rows = coords._vrows
    rate = np.array(pf.rows_rate(q, qd, coords.slope))[rows] @ dq
    dd, ind = list(coords.qd_dep), list(coords.qd_ind)
    dqd[dd] = -np.linalg.lstsq(A[:, dd], rate + A[:, ind] @ dqd[ind], rcond=None)[0]
    return np.vstack([dq, dqd])


def _held_rows(biped, old, x, arrivals, slope, M, A_all) -> tuple[np.ndarray, bool]:
    """0/1 flags (10,) of independent rows that the impact of eq. (5) holds at
    x (as `walktune.sim.reset.apply_impacts` calls it), and whether its
    active set is degenerate (a unilateral multiplier at zero, its row at rest).
    M, A_all: the mass matrix and the constraint rows at x (eqs. (3), (5))."""
    names = [CONSTRAINTS[i] for i in range(6) if old.act >> i & 1 or i in arrivals]
    locked = [CONSTRAINTS[4 + leg] for leg in (0, 1) if knee_locked(old.act, leg, old.fwd)]
    q, qd = x[:9], x[9:]
    v, lam = impact(biped, q, qd, names, slope, locked=locked, return_impulse=True, model=(M, A_all))
    uni, slip = active_rows([a for a in names if a not in locked])
    eq = [8 + ("knee_r", "knee_l").index(k) for k in locked]
    big = max(1e-300, float(np.abs(lam).max()) if lam.size else 0.0)
    held, degenerate = [], False
    for r, lr in zip(uni, lam[:len(uni)]):
        if lr > 1e-10 * big:
            held.append(r)
        elif abs(A_all[r] @ v) < 1e-9 * max(1.0, float(np.abs(qd).max())):
            degenerate = True
    held += slip + eq
    rows = sorted(set(held))
    # independent rows (a flat foot's two no-slip rows are one): in order, each row that raises the rank; when
    # all of them are independent (every singular value above 1e-9) so is every subset (a row-submatrix's
    # smallest singular value is at least the whole's), and the one rank below gives the same choice
    if np.linalg.matrix_rank(A_all[rows], tol=1e-9) == len(rows):
        chosen = rows
    else:
        chosen = []
        for r in rows:
            if np.linalg.matrix_rank(A_all[chosen + [r]], tol=1e-9) > len(chosen):
                chosen.append(r)
    flags = np.zeros(10)
    flags[chosen] = 1.0
    return flags, degenerate


def _side(P) -> str:
    """The heel whose strike ends the map's crossing: 'r' for the stride section, 'l' for the step section (its
    left strike, mirrored: `walktune.stability.return_map`)."""
    if P.section not in ("stride", "step"):
        raise ValueError(f"exact Jacobian: the section {P.section!r} (expected 'stride' or 'step')")
    return "r" if P.section == "stride" else "l"


def _mirror_order() -> list[int]:
    """The 18-state's rows in the order of its mirror (`coordinates.mirror`, a permutation of the legs' angles
    on q and qd)."""
    perm = [int(i) for i in mirror(np.arange(9.0), np.arange(9.0))[0]]
    return perm + [9 + i for i in perm]


def _crossing_rows(P) -> list[int]:
    """The rows of the 18-state whose values are the crossing's reduced coordinates: for the step section those
    of the mirrored state."""
    rows = list(P.coords.q_ind) + [9 + i for i in P.coords.qd_ind]
    if _side(P) == "r":
        return rows
    order = _mirror_order()
    return [order[r] for r in rows]


def _durations(P, period: float | None) -> tuple[float, ...]:
    """The rollout lengths (s) tried in turn for one crossing from the section: first 1.02 x the expected
    crossing time + 0.02 s (period: the crossing time of a nearby z, e.g. Newton's last iterate's; None: the
    map's guess, for the step section half the stride's), then the return map's own (1.12 x its guess + 0.05
    s, for a step 1.12 x half of it + 0.05 s, then its horizon). The fixed RK4 steps up to the
    strike do not depend on the rollout's length (the driver stops only at push edges and at the end), so the
    short rollout's stride is the long one's to the last bit; it leaves out the 12 % + 0.05 s that the return
    map's first rollout runs past the strike."""
    guess = P.period_guess if _side(P) == "r" else 0.5 * P.period_guess
    hint = guess if period is None or not math.isfinite(period) else float(period)
    return (1.02 * hint + 0.02, 1.12 * guess + 0.05, P.horizon())


def _rollout(P, z, period: float | None = None):
    """The traced rollout of P from z up to the crossing's heel strike (the first right one; for the step section
    the first left one): (result, trace, index of the strike); period: the expected crossing time (`_durations`)."""
    first, *rest = _durations(P, period)
    for k, duration in enumerate((first, *rest)):
        with simulator.tracing() as traces:
            res = P.rollout(z, duration)
        hits = strikes_of(res.events, _side(P), start="r")
        if hits or (k > 0 and res.status != "walking"):  # the short first try: no verdict from its status
            break
    if not hits:
        raise SimulationError(f"exact stride Jacobian: no heel_{_side(P)} strike ({res.status}: {res.reason})")
    e = hits[0]
    return res, traces[-1], res.events.index(e)


def _phases(res, trace, i_hit) -> list[dict]:
    """The recorded rollout as the replay reads it (the one place that knows the trace's format,
    `walktune.sim.simulator.tracing`): per event up to the strike i_hit, the trace's entry (t, located,
    p_old, variant_old, old, new, arrivals, x_in, x_out, projection) with "steps": (X (n, 18), H (n,)), the RK4 steps
    from the previous event (their start states and lengths; the last one is the located step, its end
    x_in) for a located event, None for one that is not (no steps may precede it)."""
    T, X = res.t, np.c_[res.q, res.qdot]
    out, s = [], 0
    for ev in trace["events"][:i_hit + 1]:
        n = ev["n"]
        ev = dict(ev, steps=None)
        if ev["located"] is not None:
            E = n - 1
            if not (abs(T[E] - ev["t"]) < 1e-12 and np.allclose(X[E], ev["x_in"], rtol=0, atol=1e-12)):
                raise SimulationError(f"exact stride Jacobian: the event sample at t = {ev['t']:.6f} s is missing")
            ev["steps"] = (X[s:E], np.diff(T[s:E + 1]))
        elif s != n:
            raise SimulationError(f"exact stride Jacobian: steps before the event at t = {ev['t']:.6f} s untraced")
        out.append(ev)
        s = n
    return out


def crossing(P, z, *, period: float | None = None) -> Crossing:
    """P(z) of the stride or step section without a disturbance (`BipedReturnMap.__call__`'s crossing, to the
    last bit), from a first rollout of about the expected crossing time (`_durations`); the map's own P(z) when
    that rollout does not reach the strike."""
    z = np.asarray(z, float)
    side = _side(P)
    try:
        res = P.rollout(z, _durations(P, period)[0])
    except SimulationError:
        return P(z)
    hits = strikes_of(res.events, side, start="r")
    if not hits:
        return P(z)
    return _crossing_at(P, res, res.events.index(hits[0]))


def traced_crossing(P, z, *, period: float | None = None):
    """P(z) as `crossing` gives it (to the last bit) from a traced rollout, and that rollout (None when it did
    not reach the strike: the crossing is then the map's own P(z)), which `stride_jacobian(traced=...)` replays
    without rolling out again: a caller that may need DP at z after seeing P(z) pays the replay only then."""
    z = np.asarray(z, float)
    try:
        traced = _rollout(P, z, period)
    except SimulationError:
        return P(z), None
    return _crossing_at(P, traced[0], traced[2]), traced


def _crossing_at(P, res, i_hit: int) -> Crossing:
    """The crossing of the strike res.events[i_hit] (`BipedReturnMap._crossing`; the step time from the landing
    that began its step, `step_start`)."""
    e = res.events[i_hit]
    i_step = step_start(res.events[:i_hit + 1])
    return P._crossing(e.q, e.qdot, e.t, e.t - (res.events[i_step].t if i_step is not None else 0.0), _side(P))


class EventsChanged(SimulationError):
    """`stride_jacobian(expect=...)`: the traced stride's event kinds (`kinds`) are not the expected ones; raised
    before the replay (no tangent kernel of that mode sequence is compiled)."""

    def __init__(self, kinds: tuple[str, ...]):
        super().__init__(f"exact stride Jacobian: the stride's events changed ({len(kinds)} events)")
        self.kinds = kinds


def stride_jacobian(P, z, *, extra_W: np.ndarray | None = None, work: bool = False,
                    kernels: str = "lanes", period: float | None = None,
                    expect: tuple[str, ...] | None = None, traced=None, mirror: bool = True) -> StrideJacobian:
    """The exact Jacobian of the stride map P (a `BipedReturnMap`, section
    'stride') at z (module docstring): one traced rollout plus its replay.
    With the section 'step' the step map's (the first left strike, mirrored: A, dstate and C of the
    crossing's mirrored state; per_event of the events as rolled out).

    extra_W (NP, k): k more tangent columns with a constant tangent of the
    kernels' parameter vector p (e.g. unit vectors on gain-table entries),
    the state's tangent starting at zero; their results are
    `StrideJacobian.extra`. kernels: the compiled tangent kernels, 'lanes' (the default) or 'chunk'
    (the first ones, `plant.KERNELS`). period: the expected stride time, s (None: the map's guess), which
    sets the traced rollout's length (`_durations`; the result does not depend on it). expect: the event kinds
    (`StrideJacobian.events`) the stride must pass, else EventsChanged before the replay. traced: the traced
    rollout of `traced_crossing(P, z)` to replay (then no rollout here; period is not used). mirror: a contact
    mode and its left-right mirror image share one lane library (`walktune.stability.sensitivity.mirror`, the
    default); False: every mode on its own library (the mirror's check; also kernels=`OWN_LANES`)."""
    if kernels == OWN_LANES:
        kernels, mirror = "lanes", False
    side = _side(P)
    z = np.asarray(z, float)
    res, trace, i_hit = traced if traced is not None else _rollout(P, z, period)
    biped, slope = P.biped, P.slope
    if expect is not None and tuple(_kind(e) for e in res.events[:i_hit + 1]) != tuple(expect):
        raise EventsChanged(tuple(_kind(e) for e in res.events[:i_hit + 1]))
    events = _phases(res, trace, i_hit)
    pfs: dict = {}

    def functions(variant) -> plant.PlantFunctions:
        """`plant.functions_for` of the biped (looked up once per variant and stride)."""
        if variant not in pfs:
            pfs[variant] = plant.functions_for(biped, variant)
        return pfs[variant]

    pf0 = functions(trace["variant0"])
    dim = P.dim
    k = 0 if extra_W is None else extra_W.shape[1]
    ncol = dim + k
    V = np.zeros((18, ncol))
    V[:, :dim] = chart_jacobian(P.coords, z, pf0)
    V0_cols = V.copy()
    Wconst = np.zeros((plant.NP, ncol))
    if k:
        Wconst[:, dim:] = extra_W
        Wconst[_ANCHORS] = 0.0
    Wa = np.zeros((4, ncol))
    x0 = np.r_[res.q[0], res.qdot[0]]

    def anchor_tangents(x, act_new, act_old, Vx):
        new = [i for i in range(4) if act_new >> i & 1 and not act_old >> i & 1]
        if new:
            Wa[new] = (np.array(pf0.tangential(x[:9], slope)) @ Vx[:9])[new]

    anchor_tangents(x0, trace["mode0"].act, 0, V)
    if kernels == "lanes":  # the missing libraries of the stride's modes, compiled in parallel

        ensure((pf.library_for if mirror else pf.lane_library)(ev["p_old"])
               for pf, ev in ((functions(ev["variant_old"]), ev) for ev in events)
               if ev["located"] is not None and not pf.has_kernels(ev["p_old"], mirror=mirror))
    dT, steps, kinds, cos_min, degenerate = np.zeros(ncol), 0, [], math.inf, 0
    dT_at, per_event, seg_power, rates, times = [], [], [], [], []
    for j, ev in enumerate(events):
        pf = functions(ev["variant_old"])
        p = ev["p_old"]
        kn = pf.kernels(kernels, p, mirror=mirror)
        W = Wconst.copy()
        W[_ANCHORS] = Wa
        if ev["located"] is not None:
            Xs, H = ev["steps"]
            V_start = V
            V, Vpath = kn.replay(p, Xs, H, V, W, path=work)
            steps += len(H)
            xe = ev["x_in"]
            _, g, dF, dG = kn.event_tangent(xe, p, V, W)
            i_g = ev["located"][2]
            # the located state is RK4(x0, tau): its rate in tau (not f(xe): they differ by O(tau^4))
            f = kn.rk4_rate(Xs[-1], p, H[-1])
            _, _, _, dGf = kn.event_tangent(xe, p, np.c_[f, np.eye(18)], np.zeros((plant.NP, 19)))
            gd, gx = dGf[:, :1], dGf[:, 1:]  # g_x f and g_x
            g_norm, f_norm = float(np.linalg.norm(gx[i_g])), float(np.linalg.norm(f))
            gdot = float(gd[i_g, 0])
            cos_min = min(cos_min, abs(gdot) / (g_norm * f_norm))
            dtau = time_shift(dG[i_g], gdot, g_norm=g_norm, f_norm=f_norm)
            V = V + np.outer(f, dtau)
            dT += dtau
            rate = f
            if work:
                assert Vpath is not None
                Vsamp = np.concatenate([V_start[:, :, None], Vpath[:, :, :-1], V[:, :, None]], axis=2)
                pw, dpw = kn.powers(p, np.vstack([Xs, xe]), Vsamp, W)
                seg_power.append((H, pw, dpw, dtau, xe))
        x_in, x_out = ev["x_in"], ev["x_out"]
        if ev["located"] is None:
            rate = np.full(18, np.nan)  # at a fixed step's start: no located time
        if ev["arrivals"]:
            if ev.get("projection") is not None:  # the arriving points moved onto the ground (walktune.sim.surface)
                q_on = ev["projection"][0]
                dq_on = _projection_jacobian(pf0, x_in[:9], q_on, ev["arrivals"], ev["old"].act, slope, ev["t"])
                x_in = np.r_[q_on, x_in[9:]]
                V = np.vstack([dq_on @ V[:9], V[9:]])
                rate = np.r_[dq_on @ rate[:9], rate[9:]]
            Mm, A_all = (np.array(a) for a in pf0.model(x_in[:9], slope))
            flags, deg = _held_rows(biped, ev["old"], x_in, ev["arrivals"], slope, Mm, A_all)
            degenerate += deg
            qd_plus, Jimp = pf0.impact(x_in[:9], x_in[9:], flags, slope)
            qd_plus = np.array(qd_plus).ravel()
            if not np.allclose(qd_plus, x_out[9:], rtol=1e-8, atol=1e-9):
                raise SimulationError(f"exact stride Jacobian: the impact at t = {ev['t']:.6f} s does not hold the "
                                      "rows its solution holds (an active set the reset cannot differentiate)")
            V = np.vstack([V[:9], np.array(Jimp) @ V])
            rate = np.r_[rate[:9], np.array(Jimp) @ rate]
        anchor_tangents(x_out, ev["new"].act, ev["old"].act, V)
        kinds.append(_kind(res.events[j]))
        times.append(float(res.events[j].t))
        dT_at.append(dT[:dim].copy())
        per_event.append(V[:, :dim].copy())
        rates.append(rate.copy())
    e = res.events[i_hit]
    i_step = step_start(res.events[:i_hit + 1])
    crossing = _crossing_at(P, res, i_hit)
    rows = _crossing_rows(P)
    extra = np.vstack([V[:, dim:], dT[dim:]]) if k else None
    C = _indicator_rows(P, i_step, dT_at, V[:, :dim], e.q, side)
    wk = _work(P, seg_power, x0, V0_cols, V) if work else None
    dstate = V[:, :dim] if side == "r" else V[_mirror_order(), :dim]
    return StrideJacobian(z, V[rows, :dim], crossing, dT[:dim], dstate, tuple(kinds), cos_min, degenerate,
                          steps, extra, C, tuple(per_event), wk, tuple(dT_at), tuple(rates), tuple(times))


def _projection_jacobian(pf, q, q_on, arrivals, held: int, slope: float, t: float) -> np.ndarray:
    """d q+ / dq (9, 9) of the traced move of the arriving points onto the ground (`walktune.sim.surface`) from
    q to q_on (9,), with every term's change in q (`plant`'s projection; onto_surface's own derivative keeps M
    and the rows at the event's q: 3e-8 off, which a slow re-strike's time shift divides by its gap rate). The
    points moved are the arrivals below the ground at q that are on it at q_on (one deeper was left alone)."""
    g_in, g_on = (np.array(pf.gaps(x, slope)).ravel() for x in (q, q_on))
    below = np.zeros(4)
    below[[i for i in arrivals if i < 4 and g_in[i] < 0.0 and abs(g_on[i]) < 1e-12]] = 1.0
    rows = np.zeros(10)
    rows[held_rows(held)] = 1.0
    rows[:4] = np.maximum(rows[:4], below)
    moved, J = pf.projection(q, below, rows, slope)
    if not np.allclose(np.array(moved).ravel(), q_on, rtol=0, atol=1e-14):
        raise SimulationError(f"exact stride Jacobian: the move onto the ground at t = {t:.6f} s is not the traced one")
    return np.array(J)


def _work(P, seg_power, x0, V0, Ve) -> dict:
    """The stride's positive joint work (J) by the trapezoid over its samples up to the strike, the distance of
    the torso CoM along the ground (m), and their tangents (ncol,) each; cot = work / (M g distance)."""
    work, dwork = 0.0, np.zeros(V0.shape[1])
    # each segment's samples run from its start to its event sample; from there to the next segment's start
    # (the same instant, after the reset) the trapezoid has zero width
    for h, pw, dpw, dtau, _ in seg_power:
        work += float(np.sum(0.5 * (pw[1:] + pw[:-1]) * h))
        dwork += np.sum(0.5 * (dpw[1:] + dpw[:-1]) * h[:, None], axis=0)
        dwork += 0.5 * (pw[-1] + pw[-2]) * dtau  # the located step's length moves with the event
    tdir = np.array([math.cos(P.slope), math.sin(P.slope)])
    xe = seg_power[-1][4]
    dist = float(tdir @ (xe[:2] - x0[:2]))
    ddist = tdir @ (Ve[:2] - V0[:2])
    Mg = P.biped.params.M * P.biped.params.g
    cot = work / (Mg * dist)
    return {"work": work, "dwork": dwork, "distance": dist, "ddistance": ddist, "cot_positive": cot,
            "dcot_positive": (dwork * dist - work * ddist) / (Mg * dist ** 2)}


_HEELS: dict = {}


def step_start(events) -> int | None:
    """The index in `events` (a rollout's from the section, up to and with the section's strike, its last) of
    the landing that begins the step ending at that strike: the last heel landing of either foot before it
    (`walktune.sim.landings`, start 'r': a bouncing heel's re-strike is not one), as the return map's
    step_time takes it (`walktune.stability.return_map`); None: none (the step began at the section's own
    strike, t = 0)."""
    heels = {id(e) for e in landings(events[:-1], start="r")}
    prev = [i for i, ev in enumerate(events[:-1]) if id(ev) in heels and ev.t < events[-1].t - 1e-9]
    return prev[-1] if prev else None


def _indicator_rows(P, i_step, dT_at, dx, q, side: str = "r") -> np.ndarray:
    """d (step_length, step_time, torso_angle) / dz (3, dim) of the crossing
    (`walktune.stability.return_map.INDICATORS`); i_step: the event that began the step (`step_start`); side:
    the landing heel (its heel minus the other's, as `BipedReturnMap._crossing`)."""
    key = repr(P.biped.params)
    if key not in _HEELS:
        ex = P.biped.expr
        _HEELS[key] = ca.Function("heels", [ex.q], [ca.jacobian(ex.points["heel_r"] - ex.points["heel_l"], ex.q)])
    tdir = np.array([math.cos(P.slope), math.sin(P.slope)])
    d_len = (1.0 if side == "r" else -1.0) * (tdir @ np.array(_HEELS[key](q)) @ dx[:9])
    d_time = dT_at[-1] - (dT_at[i_step] if i_step is not None else 0.0)
    return np.vstack([d_len, d_time, dx[2]])


def _kind(event) -> str:
    return f"{event.kind}:{event.detail}"
