"""How much of a robot profile's actuator limits a rollout's torques use, joint by joint.

The limits are the profile's (`walktune.robot.actuation`): the peak torque
u_max and, in the motoring quadrants (u and the joint rate omega of the
same sign), the torque-speed line falling from u_max at omega = 0 to 0 at
the no-load speed w0; braking, u_max at any speed. A torque u at rate omega
is within the limits when |u| <= L(u, omega) = u_max * clip(1 - sign(u)
omega / w0, 0, 1).

`headroom(t, qdot, u, robot)` reads a rollout (e.g. one in the paper's
world, where nothing limits the torques of eq. (15)) against a profile and
gives per joint its peak |u|, the rate and the limit there, the time at the
limit, and two closed-form scales:

- peak_scale: the least factor s on u_max (the whole line scaled with it,
  w0 kept) under which every sample is within the limits,
  max_t |u| / L(u, omega) (inf where L = 0 and u != 0);
- speed_scale: the least factor k on w0 (u_max kept) under which every
  sample is within them: a motoring sample needs 1 - |omega| / (k w0) >=
  |u| / u_max, i.e. k >= |omega| / (w0 (1 - |u| / u_max)); inf when some
  |u| >= u_max at a motoring rate (no w0 helps) or |u| > u_max at all.

Joint order: u's (right hip, knee, ankle, left hip, knee, ankle); the joint
rates are E^T qdot of eq. (1) (`walktune.model.symbolic.joint_matrix`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from walktune.model.symbolic import joint_matrix
from walktune.robot.profile import RobotProfile

__all__ = ["Headroom", "headroom", "joint_rates", "torque_limit"]

#: N m: a torque this close to its limit counts as at the limit (the metrics' SATURATED_TOL is on u_cut)
AT_LIMIT_TOL = 1e-6


def joint_rates(qdot: npt.ArrayLike) -> np.ndarray:
    """(N, 6) rad/s: the relative joint rates E^T qdot of eq. (1) of (N, 9) generalised rates."""
    return np.asarray(qdot, dtype=float) @ joint_matrix()


def torque_limit(u: npt.ArrayLike, omega: npt.ArrayLike, *, robot: RobotProfile) -> np.ndarray:
    """(N, 6) N m: the limit L(u, omega) >= 0 on |u| in u's direction at rate omega (module docstring)."""
    acts = robot.actuators.per_joint()
    u_max = np.array([a.peak_torque for a in acts])
    w0 = np.array([a.no_load_speed for a in acts])
    u, omega = np.asarray(u, dtype=float), np.asarray(omega, dtype=float)
    with np.errstate(invalid="ignore"):  # inf * 0 where the peak is unlimited and the line reaches 0: no limit
        line = np.clip(1.0 - np.sign(u) * omega / w0, 0.0, 1.0)
        limit = u_max * line
    return np.where(np.isinf(u_max), np.inf, limit)


@dataclass(frozen=True)
class Headroom:
    """Per joint (6,), in u's order, over the samples read.

    peak: N m, the largest |u|; rate_at_peak: rad/s, the joint rate there;
    limit_at_peak: N m, the profile's limit in u's direction at that rate;
    at_limit: s, the time with |u| within AT_LIMIT_TOL of its limit (the
    torque saturated); peak_scale, speed_scale: 1, the least factors on the
    peak torques and on the no-load speeds under which every sample's
    torque is within the limits (module docstring; 1.0 or less: within
    them as shipped); t_from, t_to: s, the window read.
    """

    peak: tuple[float, ...]
    rate_at_peak: tuple[float, ...]
    limit_at_peak: tuple[float, ...]
    at_limit: tuple[float, ...]
    peak_scale: tuple[float, ...]
    speed_scale: tuple[float, ...]
    t_from: float
    t_to: float


def _speed_scale(u: np.ndarray, omega: np.ndarray, robot: RobotProfile) -> np.ndarray:
    acts = robot.actuators.per_joint()
    u_max = np.array([a.peak_torque for a in acts])
    w0 = np.array([a.no_load_speed for a in acts])
    frac = np.abs(u) / u_max                            # 0 where unlimited
    motoring = (np.sign(u) * omega > 0) & np.isfinite(w0)
    with np.errstate(divide="ignore", invalid="ignore"):
        need = np.where(motoring, np.abs(omega) / (w0 * (1.0 - frac)), 0.0)
    need = np.where(motoring & (frac >= 1.0), np.inf, need)
    need = np.where(frac > 1.0 + 1e-12, np.inf, need)      # beyond the peak torque: no w0 helps
    return need.max(axis=0)


def headroom(t: npt.ArrayLike, qdot: npt.ArrayLike, u: npt.ArrayLike, *, robot: RobotProfile,
             t_from: float | None = None, t_to: float | None = None) -> Headroom:
    """The `Headroom` of a rollout's samples t (N,) s, qdot (N, 9), u (N, 6) N m against `robot`'s limits,
    over [t_from, t_to] s (default: all samples; at least two samples must fall inside)."""
    t = np.asarray(t, dtype=float)
    sel = np.ones(t.shape, dtype=bool)
    if t_from is not None:
        sel &= t >= t_from
    if t_to is not None:
        sel &= t <= t_to
    if sel.sum() < 2:
        raise ValueError(f"headroom: fewer than two samples in [{t_from}, {t_to}] s")
    ts, u = t[sel], np.asarray(u, dtype=float)[sel]
    omega = joint_rates(np.asarray(qdot, dtype=float)[sel])
    limit = torque_limit(u, omega, robot=robot)
    mag = np.abs(u)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(mag > 0, mag / limit, 0.0)
    i = mag.argmax(axis=0)
    cols = np.arange(6)
    at = mag >= limit - AT_LIMIT_TOL
    dts = np.diff(ts)
    return Headroom(
        peak=tuple(float(v) for v in mag[i, cols]),
        rate_at_peak=tuple(float(v) for v in omega[i, cols]),
        limit_at_peak=tuple(float(v) for v in limit[i, cols]),
        at_limit=tuple(float(v) for v in (dts[:, None] * at[:-1]).sum(axis=0)),
        peak_scale=tuple(float(v) for v in ratio.max(axis=0)),
        speed_scale=tuple(float(v) for v in _speed_scale(u, omega, robot)),
        t_from=float(ts[0]), t_to=float(ts[-1]),
    )
