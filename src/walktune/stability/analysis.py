"""The whole stability analysis of one gait (`analyze`), and floquet_max alone.

A gait is gains + initial state + actuation (+ slope). Its reference
crossing is the last right heel strike of a `WARMUP` s rollout from the
initial state; from there: the fixed point (`fixed_point`), the Floquet
multipliers with the FD-step check (`floquet`), the gait sensitivity norms
(`gsn`), the push margins (`margins`), the basin sample (`basin`), and the
measured decay and drift of a perturbation (`decay`). A gait that does not
walk through the warm-up, or whose fixed point is not found, gives a report
with status 'not_walking' / 'no_fixed_point' and the reason.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import walktune
from walktune.stability.basin import basin_sample
from walktune.stability.decay import measure_decay
from walktune.stability.fixed_point import find_fixed_point
from walktune.stability.floquet import floquet, modes, stride_ranges
from walktune.stability.gsn import DISTURBANCES, gait_sensitivity
from walktune.stability.margins import mid_stance, push_margin
from walktune.stability.return_map import BipedReturnMap, Section, strikes_of

__all__ = ["WARMUP", "StabilityReport", "prepare", "prepare_with_events", "analyze", "PARTS"]

WARMUP = 12.0   # s
#: The parts of the analysis that can be asked for (all by default).
PARTS = ("floquet", "gsn", "push_margin", "basin", "decay")


@dataclass
class StabilityReport:
    """Plain results (see `to_dict` for the JSON layout). status: 'ok',
    'not_walking' (the warm-up rollout did not walk) or 'no_fixed_point'. route: the exact method's
    fixed-point route, 'step map' or 'stride' (`walktune.stability.sensitivity.symmetric.ROUTES`); '' for fd."""

    status: str
    section: Section
    reason: str = ""
    names: tuple = ()
    z_star: Any = None
    fixed_point_residual: float = math.nan
    iterations: int = 0
    period: float = math.nan
    step_length: float = math.nan
    multipliers: Any = None
    modes: list = field(default_factory=list)
    coordinate_scale: Any = None
    floquet_max: float = math.nan
    fd_step: float = math.nan
    step_change: float | None = None
    gsn: dict = field(default_factory=dict)
    push_margin: dict = field(default_factory=dict)
    basin: dict = field(default_factory=dict)
    decay: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    route: str = ""

    def to_dict(self) -> dict:
        def f(x):
            return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x

        mult = [] if self.multipliers is None else [[float(m.real), float(m.imag)] for m in self.multipliers]
        return {
            "status": self.status, "section": self.section, "reason": self.reason,
            "coordinates": list(self.names),
            "fixed_point": None if self.z_star is None else [float(v) for v in self.z_star],
            "fixed_point_residual": f(self.fixed_point_residual), "iterations": self.iterations,
            "period": f(self.period), "step_length": f(self.step_length),
            "multipliers": mult, "moduli": [math.hypot(a, b) for a, b in mult],
            "eigenvectors": list(self.modes),
            "coordinate_scale": None if self.coordinate_scale is None else
            {n: float(v) for n, v in zip(self.names, self.coordinate_scale)},
            "floquet_max": f(self.floquet_max), "fd_step": f(self.fd_step), "fd_step_change": f(self.step_change),
            "gsn": {k: f(v) for k, v in self.gsn.items()},
            "push_margin": {k: f(v) for k, v in self.push_margin.items()},
            "basin": dict(self.basin), "decay": {k: f(v) if not isinstance(v, list) else v for k, v in self.decay.items()},
            "timings": dict(self.timings),
            "route": self.route,
        }


def prepare(biped, gains, q0, *, actuation: str, touching=None, slope: float = 0.0,
            section: Section | str = Section.STRIDE, warmup: float = WARMUP, qdot0=None, robot=None,
            friction: float = math.inf):
    """(BipedReturnMap, z0) from a warm-up rollout of `warmup` s from q0
    (9,) (and qdot0 (9,), default rest; touching: the contact points of q0),
    or (None, reason); robot: a `walktune.robot.RobotProfile` or None (the paper's world);
    friction: the feet's Coulomb coefficient (inf: no slip)."""
    P, z0, _ = prepare_with_events(biped, gains, q0, actuation=actuation, touching=touching, slope=slope,
                                   section=section, warmup=warmup, qdot0=qdot0, robot=robot, friction=friction)
    return P, z0


def prepare_with_events(biped, gains, q0, *, actuation: str, touching=None, slope: float = 0.0,
                        section: Section | str = Section.STRIDE, warmup: float = WARMUP, qdot0=None, robot=None,
                        friction: float = math.inf):
    """`prepare`'s (P, z0) or (None, reason), and the warm-up rollout's events (the exact method's symmetry
    gate reads them: `walktune.stability.sensitivity.symmetric.exact_fixed_point`)."""
    fric = {"friction": friction} if math.isfinite(friction) else {}
    res = walktune.simulate(biped, gains, q0, qdot0=qdot0, duration=warmup, slope=slope, actuation=actuation,
                            robot=robot, **fric, **({"touching": touching} if touching else {}))
    hits = strikes_of(res.events, "r")
    if res.status != "walking" or len(hits) < 3:
        why = f"{res.status}: {res.reason}" if res.status != "walking" else f"only {len(hits)} right heel strikes"
        return None, f"the gait does not walk ({why})", res.events
    P = BipedReturnMap(biped=biped, gains=gains, actuation=actuation, q_ref=hits[-1].q, qdot_ref=hits[-1].qdot,
                       period_guess=hits[-1].t - hits[-2].t, section=section, slope=slope, robot=robot,
                       friction=friction)
    return P, P.coords.reduce(hits[-1].q, hits[-1].qdot), res.events


def analyze(biped, gains, q0, *, actuation: str, touching=None, slope: float = 0.0,
            section: Section | str = Section.STRIDE, parts=PARTS, basin_n: int = 12, basin_r: float = 0.05, seed: int = 0, qdot0=None,
            method: str = "fd", robot=None, friction: float = math.inf, route: str = "auto") -> StabilityReport:
    """Run the analysis (module docstring); `parts` selects what follows the
    fixed point (floquet is always computed when anything is asked).
    method: 'fd' (central differences of the return map, the step checked
    by halving it) or 'exact' (the variational equations and saltation
    matrices, `walktune.stability.sensitivity`; the 'stride' section only: fd_step
    is then 0 and step_change None; with infinite friction only: the
    saltation matrices do not cover the stick/slip events of a finite
    friction coefficient, a ValueError). friction: the feet's Coulomb coefficient. The exact method's
    fixed point of a gait whose warm-up is left-right symmetric comes from Newton on its step map and one
    step on the stride, DP = DG^2 (`walktune.stability.sensitivity.symmetric`; report.route 'step map'; the
    residual, period and step length the stride map's, measured), else from the stride's (route 'stride').
    route: 'auto' (that choice) or 'stride' (the stride's Newton and its exact Jacobian DP whatever the gait:
    DG^2 is the exact derivative of two steps, whose held contacts are re-solved at the step's section, and
    differs from DP by that drift, up to 5e-6 of the largest entry on the gaits measured)."""
    section = Section.of(section)
    if route not in ("auto", "stride"):
        raise ValueError(f"route = {route!r}: expected 'auto' or 'stride'")
    if method not in ("fd", "exact"):
        raise ValueError(f"method = {method!r}: expected 'fd' or 'exact'")
    if method == "exact" and section is not Section.STRIDE:
        raise ValueError("method 'exact': only the 'stride' section (use method 'fd' for 'step')")
    if method == "exact" and robot is not None:
        raise ValueError("method 'exact': the exact tangents model the paper's actuators only (use method 'fd' with"
                         " a robot profile)")
    if method == "exact" and math.isfinite(friction):
        raise ValueError(f"method 'exact' with friction = {friction:g}: the saltation matrices do not cover the"
                         " stick/slip events (use method 'fd')")
    timings = {}
    t0 = time.perf_counter()
    P, z0, events = prepare_with_events(biped, gains, q0, actuation=actuation, touching=touching, slope=slope,
                                        section=section, qdot0=qdot0, robot=robot, friction=friction)
    if P is None:
        return StabilityReport("not_walking", section, z0)
    first = None
    if method == "exact":
        fp, route, first = _exact_fixed_point(P, z0, events, stride_only=route == "stride")
    else:
        route = ""
        fp = find_fixed_point(P, z0)
    timings["fixed_point"] = time.perf_counter() - t0
    rep = StabilityReport("ok", section, names=P.names, z_star=fp.z, fixed_point_residual=fp.residual,
                          iterations=fp.iterations, period=fp.period,
                          step_length=fp.indicators.get("step_length", math.nan), route=route)
    if not fp.converged:
        rep.status, rep.reason = "no_fixed_point", fp.reason
        return rep
    t1 = time.perf_counter()
    if method == "exact":
        fl = floquet(P, fp.z, h=0.0, linearization=fp.linearization, check_step=False)
    else:
        fl = floquet(P, fp.z, linearization=fp.linearization, check_step=True)
    rep.multipliers, rep.floquet_max, rep.fd_step, rep.step_change = fl.multipliers, fl.floquet_max, fl.h, fl.step_change
    period_stride = fp.period if section is Section.STRIDE else 2 * fp.period
    if first is None:
        first = P.rollout(fp.z, period_stride * 1.05)
    # the eigenvectors in units of each coordinate's range over the stride (floquet.modes)
    one = first.t <= period_stride
    rep.coordinate_scale = stride_ranges(np.c_[first.q[one][:, list(P.coords.q_ind)],
                                               first.qdot[one][:, list(P.coords.qd_ind)]])
    rep.modes = modes(fl, rep.coordinate_scale)
    timings["floquet"] = time.perf_counter() - t1
    t_push = None
    if "gsn" in parts or "push_margin" in parts or "decay" in parts:
        t_push = mid_stance(first.events, period_stride)
    if "gsn" in parts:
        t1 = time.perf_counter()
        rep.gsn = {name: gait_sensitivity(P, fl.linearization, name, push_time=t_push).gsn for name in DISTURBANCES}
        timings["gsn"] = time.perf_counter() - t1
    if "push_margin" in parts:
        t1 = time.perf_counter()
        pm = push_margin(P, fp.z, period_stride)
        rep.push_margin = {"forward": pm.forward, "backward": pm.backward, "t_push": pm.t_push,
                           "duration": 0.2, "unit": "N"}
        timings["push_margin"] = time.perf_counter() - t1
    if "basin" in parts:
        t1 = time.perf_counter()
        b = basin_sample(P, fp.z, period_stride, n=basin_n, r=basin_r, seed=seed)
        rep.basin = {"fraction": b.fraction, "n": b.n, "r": b.r, "seed": b.seed}
        timings["basin"] = time.perf_counter() - t1
    if "decay" in parts and section is Section.STRIDE:
        t1 = time.perf_counter()
        d = measure_decay(P, fp.z, fp.period, t_push)
        rep.decay = {"distances": [float(v) for v in d.distances], "drift": [float(v) for v in d.drift],
                     "measured_ratio": d.measured_ratio, "strides_fitted": [d.first, d.last], "max_drift": float(np.max(d.drift)) if len(d.drift) else None}
        timings["decay"] = time.perf_counter() - t1
    timings["total"] = time.perf_counter() - t0
    rep.timings = timings
    return rep


def _exact_fixed_point(P, z0, events, *, stride_only: bool = False):
    """The exact method's (fixed point, route, the plain stride rollout from it or None): a symmetric gait's from
    its step map, polished on the stride (`walktune.stability.sensitivity.symmetric.exact_fixed_point`), its
    residual, period and indicators measured on the rollout the coordinate scales come from (`confirmed`); when
    that residual is above the tolerance, the stride's Newton from z0 after all (route 'stride'). stride_only:
    the stride's Newton from z0 whatever the gait."""
    # deferred: only the exact method needs this; it loads the sensitivity stack (~0.1 s)
    from walktune.stability.sensitivity.newton import REUSE_STEP, find_fixed_point_exact
    from walktune.stability.sensitivity.symmetric import confirmed, exact_fixed_point

    if stride_only:
        return find_fixed_point_exact(P, z0, reuse_step=REUSE_STEP), "stride", None
    fp, route = exact_fixed_point(P, z0, events, confirm=False)
    if route != "step map":
        return fp, route, None
    first = P.rollout(fp.z, fp.period * 1.05)
    measured = confirmed(P, fp, first)
    if measured is None:
        return find_fixed_point_exact(P, z0, reuse_step=REUSE_STEP), "stride", None
    return measured, route, first
