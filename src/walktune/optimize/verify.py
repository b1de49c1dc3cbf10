"""Verification of an optimised gain set by the hybrid simulator.

The NLP's numbers describe its discretised orbit; the gait is what the
simulator does with the exported gains. `verify` simulates the gains from
the start state (and any other initial states) for `duration` s (`refine`: 20 s), reads the
simulated gait's last stride, and compares it with the NLP's orbit: the mode
sequence, speed, cot_positive, period and the state after the right heel
strike. The figures it reports are the simulator's; the NLP's are given
beside them for comparison only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from walktune.optimize.sequence import StartGaitError, stride_of
from walktune.sim.simulator import simulate

__all__ = ["ORBIT_TOL", "Verification", "stride_cot", "verify"]

#: the simulated gait follows the NLP's orbit when its heel-strike state
#: (without x) is within this distance (inf-norm, m, rad, m/s, rad/s) and its
#: period within PERIOD_TOL s
ORBIT_TOL = 0.05
PERIOD_TOL = 0.02


def stride_cot(biped, res, t1: float, t2: float) -> float:
    """cot_positive of a rollout over [t1, t2] (one stride): positive joint
    work sum_j max(u_j omega_j, 0) (trapezoidal over the samples) / (M g
    distance). The simulator's own `cot_positive` metric averages over the
    fixed window 5-10 s, which does not hold a whole number of strides."""
    sel = (res.t >= t1 - 1e-9) & (res.t <= t2 + 1e-9)
    t, u, qd, x = res.t[sel], res.u[sel], res.qdot[sel], res.q[sel, 0]
    p = np.clip(u * (qd @ biped.E), 0, None).sum(axis=1)
    work = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)))
    return work / (biped.params.M * biped.params.g * float(x[-1] - x[0]))


@dataclass
class Verification:
    """ok: the gait walks from every initial state and follows the NLP's
    orbit from the start state; reasons: why not; runs: {initial: metrics of
    the simulator}; sim: the start state's simulated figures (speed,
    cot_positive, period, ground_pull, stride_spread, heel-strike state);
    nlp: the NLP orbit's figures; orbit_distance: inf-norm of the
    difference of the heel-strike states; same_sequence: the simulated last
    stride has the NLP's mode sequence."""

    ok: bool
    reasons: list = field(default_factory=list)
    runs: dict = field(default_factory=dict)
    sim: dict = field(default_factory=dict)
    nlp: dict = field(default_factory=dict)
    orbit_distance: float = math.nan
    same_sequence: bool = False

    def summary(self) -> str:
        s, n = self.sim, self.nlp
        lines = [f"{'':14s}{'simulator':>12s}{'NLP orbit':>12s}"]
        for key, fmt in (("speed", ".4f"), ("cot_positive", ".4f"), ("cot_stride", ".4f"), ("period", ".4f")):
            a, b = s.get(key, math.nan), n.get(key, math.nan)
            lines.append(f"{key:14s}{a:>12{fmt}}{b:>12{fmt}}")
        lines.append(f"heel-strike state distance (inf-norm, without x): {self.orbit_distance:.3g}")
        lines.append(f"mode sequence: {'the NLP' + chr(39) + 's' if self.same_sequence else 'OTHER than the NLP' + chr(39) + 's'}")
        for name, m in self.runs.items():
            lines.append(f"  from {name}: {m['status']}, speed {m['speed']:.4f} m/s, cot_positive {m['cot_positive']:.4f},"
                         f" ground_pull {m['ground_pull']:.3g}, stride_spread {m['stride_spread']:.3g}")
        if not self.ok:
            lines.append("NOT VERIFIED: " + "; ".join(self.reasons))
        return "\n".join(lines)


def _first_difference(sim: tuple, nlp: tuple) -> str:
    """Where two mode sequences (`sequence.signature_of`) part first, in words."""
    def show(p):
        act, slide, fwd, end = p
        return f"act={act:06b} slide={slide:06b} fwd={fwd:02b} to {end}"
    for k, (a, b) in enumerate(zip(sim, nlp)):
        if a != b:
            return f"phase {k}: simulated {show(a)}, the NLP's {show(b)}"
    k = min(len(sim), len(nlp))
    return f"the same first {k} phases"


def verify(*, biped, gains, actuation: str, initials: dict, start: str, nlp_orbit: dict,
           signature: tuple, duration: float = 10.0, speed_band: tuple | None = None,
           stop_at_failure: bool = False) -> Verification:
    """Simulate `gains` (a `Gains`) for `duration` s from each of `initials`
    ({name: q0 (9,)}); the one named `start` is compared with the NLP orbit.
    nlp_orbit: {'speed', 'cot_positive', 'period', 'x0' (18,)} of the NLP;
    signature: the NLP's mode sequence (`Stride.signature()`); speed_band:
    (low, high) m/s that every simulated gait's speed must lie in (None:
    any speed). stop_at_failure: no run after the first that fails (a screen: `runs` and `reasons` then stop
    there; a verified result is the same)."""

    v = Verification(ok=True, nlp={k: nlp_orbit[k] for k in ("speed", "cot_positive", "period")})
    v.nlp["cot_stride"] = nlp_orbit["cot_positive"]
    for name, q0 in initials.items():
        if stop_at_failure and not v.ok:
            break
        res = simulate(biped, gains, q0, duration=duration, actuation=actuation)
        m = {k: res.metrics.get(k, math.nan) for k in ("speed", "cot_positive", "ground_pull", "stride_spread",
                                                      "step_period")}
        m["status"] = res.status
        v.runs[name] = m
        if res.status != "walking":
            v.ok = False
            v.reasons.append(f"from {name} the gait does not walk {duration:g} s: {res.status} ({res.reason})")
            continue
        if speed_band is not None and not speed_band[0] <= m["speed"] <= speed_band[1]:
            v.ok = False
            v.reasons.append(f"from {name} the gait walks {m['speed']:.4f} m/s, outside the target band"
                             f" [{speed_band[0]:.3f}, {speed_band[1]:.3f}]")
        if name != start:
            continue
        try:
            st = stride_of(biped=biped, gains=gains, actuation=actuation, result=res)
        except StartGaitError as exc:
            v.ok = False
            v.reasons.append(f"from {name}: {exc}")
            continue
        sim_sig = st.signature()
        v.same_sequence = sim_sig == tuple(signature)
        if not v.same_sequence:
            v.ok = False
            v.reasons.append(f"from {name} the gait takes another mode sequence ({len(st.phases)} phases,"
                             f" the NLP's has {len(signature)}; {_first_difference(sim_sig, tuple(signature))})")
        d = float(np.max(np.abs(st.x0[1:] - np.asarray(nlp_orbit["x0"])[1:])))
        v.orbit_distance = d
        t1 = st.phases[0].t_start
        v.sim = {"speed": m["speed"], "cot_positive": m["cot_positive"], "period": st.period,
                 "cot_stride": stride_cot(biped, res, t1, t1 + st.period),
                 "ground_pull": m["ground_pull"], "stride_spread": m["stride_spread"], "x0": st.x0}
        if d > ORBIT_TOL:
            v.ok = False
            v.reasons.append(f"the heel-strike state is {d:.3g} from the NLP's orbit (tolerance {ORBIT_TOL})")
        if abs(st.period - nlp_orbit["period"]) > PERIOD_TOL:
            v.ok = False
            v.reasons.append(f"the stride period is {st.period:.4f} s, the NLP's {nlp_orbit['period']:.4f} s")
    return v
