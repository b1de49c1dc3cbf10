"""The event-driven hybrid simulator, `simulate`.

Three parts, as in a hybrid system, each in its own module:
- flow (`walktune.sim.flow`): the current mode's compiled flow (eq. (7)
  with the mode's rows; Q_d of eq. (16) in `ideal`, E u with u of eq. (15)
  in `joints`), stepped in compiled C between events by one driver
  (`walktune.sim.adaptive`): Dormand-Prince 5(4) with error control (the
  default), or fixed classical RK4 steps (`SimOptions(integrator=Integrator.RK4)`,
  `simulate(dt=...)`);
- guards (`walktune.sim.guards`): per constraint, its gap while free and its
  force while held; the sliding blends; the fall guards. The driver locates
  an event in time (Illinois' regula falsi on the time into the step, on
  the dense output of a Dormand-Prince step or on RK4 steps of that
  length), not only at the next step;
- reset (`walktune.sim.events`, `walktune.sim.reset`): plastic impacts of
  eq. (5) at touch-downs and knee-stop arrivals, then a consistent mode
  (`walktune.sim.modes`).

The loop over the driver's calls is `walktune.sim.rollout`; the result is
assembled in `walktune.sim.assemble`. Falls, divergence, chattering and the
step/time budget end the rollout with a status and reason
(`walktune.sim.status`); nothing a parameter set does can hang it.
"""
from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Iterable
from typing import Any

import numpy as np
import numpy.typing as npt

from walktune.controller.model_error import ControllerModel
from walktune.ground.terrain import Terrain
from walktune.plant.variant import Actuation
from walktune.robot import RobotProfile, load_robot
from walktune.sim.initial import settle_on_ground
from walktune.sim.options import Integrator, SimOptions
from walktune.sim.result import Push, RolloutResult
from walktune.sim.rollout import Rollout, tracing
from walktune.sim.run_length import run_length_problem
from walktune.sim.status import Status

__all__ = ["Integrator", "SimOptions", "simulate", "tracing"]

log = logging.getLogger(__name__)


def _state_arg(name: str, value: Any, *, default_zero: bool = False) -> np.ndarray:
    """A (9,) finite float array from argument `name`, or a ValueError naming it."""
    if value is None and default_zero:
        return np.zeros(9)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected an array of shape (9,) of floats, got {type(value).__name__}") from None
    if arr.shape != (9,):
        raise ValueError(f"{name}: expected shape (9,), got {arr.shape}")
    if not np.isfinite(arr).all():
        bad = [int(i) for i in np.flatnonzero(~np.isfinite(arr))]
        raise ValueError(f"{name}: expected finite values, got {arr[bad[0]]} at index {bad[0]}")
    return arr


def simulate(biped: Any, gains: Any, q0: npt.ArrayLike, *, qdot0: npt.ArrayLike | None = None,
             duration: float = 10.0, slope: float = 0.0, actuation: Actuation | str = Actuation.JOINTS,
             pushes: Iterable[Push] = (), controller_model: ControllerModel | None = None,
             dt: float | None = None, options: SimOptions | None = None,
             touching: Iterable[str] | None = None, terrain: Terrain | None = None, friction: float | None = None,
             robot: RobotProfile | str | None = None, seed: int | None = None) -> RolloutResult:
    """Roll out the biped under the paper's controller.

    biped: `walktune.Biped`; gains: `walktune.Gains` (anything with
    `vector(state_r, state_l) -> (19,)`); q0: (9,) initial configuration
    (model.md's order; it is shifted along the ground normal so that its
    lowest contact point touches the ground: `walktune.sim.initial`);
    qdot0: (9,) or None (rest); duration: s; slope: ground slope, rad,
    positive uphill; actuation: `Actuation.JOINTS` (Q_u = E u, u of eq. (15), ground
    cannot pull, Filippov equivalent control where the contact set has no
    consistent solution) or `Actuation.IDEAL` (Q_d drives the model
    directly; the value 'joints' or 'ideal' is accepted, another one is a
    ValueError naming the choices); pushes:
    `Push` windows of external force on the torso CoM; controller_model:
    the model eq. (15) uses (default: the plant's own; in `ideal` the plant
    then receives Q_d + E (u_model - u_exact), the torque error of the wrong
    model, with the ideal mode's contact handling); dt: RK4 step (s;
    default `SimOptions.dt`, 2 ms; halved down to `min_dt` if the rollout
    diverges).
    touching: names of the contact points that touch the ground at the
    start (default: the four foot points). terrain: the ground
    (`walktune.ground.Terrain`, e.g. `parse_terrain("rough:sigma=0.01,corr=0.3,seed=1")`;
    default: the line of `slope`); steps with a nonzero slope are measured
    from the sloped line (heights along its normal, positions along it);
    another terrain beside a nonzero slope is a ValueError (a slope is the
    terrain `slope:DEG`). friction: the Coulomb coefficient mu of the feet
    (None, the default: the robot profile's `friction_mu`, math.inf without
    a profile; a value given here overrides the profile's; math.inf: a held
    point never slips, today's kernels; a
    finite mu: a foot whose force would leave the cone |F_t| <= mu F_n
    slips, with the friction force -mu s F_n, `walktune.plant.friction`; the
    impacts of eq. (5) stay plastic and without slip, their cone ratio is
    `Metrics.max_impact_friction_ratio`); mu <= 0 or NaN is a ValueError.
    robot: a `walktune.robot.RobotProfile` (or a packaged name / YAML path;
    default: 'paper', today's world): the actuators' torque limits,
    torque-speed limits, rotor inertia, joint friction and motor losses act
    in `joints` (a profile with any of them in `ideal` is a ConfigError);
    seed: the seed of the sensor noise (a profile with noisy sensors needs
    one; unused otherwise). Arguments after q0 are
    keyword-only. q0 and qdot0 must have shape (9,) and finite values (a
    ValueError names the argument, the expected and the received shape).
    Returns a `RolloutResult` (status, trajectory, events, typed `Metrics`).
    """
    try:
        actuation = Actuation(actuation)
    except ValueError:
        raise ValueError(f"actuation = {actuation!r}: expected one of {', '.join(a.value for a in Actuation)}") from None
    opt = options or SimOptions()
    if dt is not None:
        opt = dataclasses.replace(opt, dt=float(dt), integrator=Integrator.RK4)
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration = {duration!r}: expected a positive number of seconds")
    if not (opt.dt > 0 and math.isfinite(opt.dt)):
        raise ValueError(f"dt = {opt.dt!r}: expected a positive number of seconds")
    problem = run_length_problem(float(duration), opt.dt if opt.integrator is Integrator.RK4 else None)
    if problem is not None:  # the buffers are sized from duration / dt: refused before allocating them
        raise ValueError(problem)
    profile = None if robot is None else load_robot(robot)
    if friction is None:  # the profile's ground, unless the caller names one
        friction = profile.friction_mu if profile is not None else math.inf
    if profile is not None:
        profile.check_actuation(actuation.value)
        if profile.is_paper:
            profile = None  # the paper's world: today's kernels' inputs exactly
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise ValueError(f"seed = {seed!r}: expected a whole number >= 0")
    q0 = _state_arg("q0", q0)
    qd0 = _state_arg("qdot0", qdot0, default_zero=True)
    if isinstance(friction, bool) or not (isinstance(friction, (int, float, np.floating)) and friction > 0):
        raise ValueError(f"friction = {friction!r}: expected a friction coefficient > 0 (math.inf: no slip)")
    if terrain is not None:
        if not isinstance(terrain, Terrain):
            raise ValueError(f"terrain = {terrain!r}: expected a walktune.ground.Terrain (parse_terrain(spec))")
        if slope and terrain.kind not in ("flat", "steps"):
            raise ValueError(f"slope = {slope!r} with terrain {terrain.spec!r}: give the slope as the terrain slope:DEG")
        if terrain.kind == "slope":
            slope = terrain.line_angle
    q0 = settle_on_ground(biped, q0, touching or ("toe_r", "heel_r", "toe_l", "heel_l"), slope, terrain=terrain)
    while True:
        sim = Rollout(biped, gains, actuation=actuation, slope=float(slope), pushes=tuple(pushes),
                      controller_model=controller_model, options=opt, duration=float(duration), x0=np.r_[q0, qd0],
                      terrain=terrain, robot=profile, seed=0 if seed is None else int(seed),
                      friction=float(friction))
        res = sim.run()
        if res.status != Status.DIVERGED or opt.integrator is not Integrator.RK4 or opt.dt / 2 < opt.min_dt * (1 - 1e-9):
            return res
        log.debug("diverged at dt = %g s (%s); again at dt = %g s", opt.dt, res.reason, opt.dt / 2)
        opt = dataclasses.replace(opt, dt=opt.dt / 2)
