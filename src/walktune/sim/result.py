"""The typed result of one rollout (what `walktune.simulate` returns)."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from walktune.plant.variant import Actuation
from walktune.sim.status import Status

#: Status words: `walktune.sim.status.Status` (re-exported here).
__all__ = ["WALKED", "Actuation", "Event", "Push", "RolloutResult", "Status"]

#: the statuses of a rollout that did not fall: it walked, or stopped walking on its feet
WALKED = (Status.WALKING, Status.STALLED)


@dataclass(frozen=True)
class Push:
    """An external force on the torso's centre of mass over a time window.

    t_start: s; duration: s; fx, fy: N in the world frame (x forward, y up).
    """

    t_start: float
    duration: float
    fx: float
    fy: float = 0.0


@dataclass(frozen=True)
class Event:
    """One discrete event of the hybrid rollout.

    t: s. kind: 'strike' (a foot lands after flight), 'touchdown' (another
    point of a foot already on the ground lands), 'knee_stop' (a knee
    reaches full extension), 'liftoff' (a point or knee leaves its
    constraint), 'forward' (a free leg's ankle crosses the hip: its state
    switches between 3 and 4), 'mode' (another change of the contact set).
    Pushes are not events: they start and end at step boundaries.
    detail: the constraint names involved (e.g. 'heel_r').
    q, qdot: (9,) state right after the event (post-impact for impacts).
    """

    t: float
    kind: str
    detail: str
    q: np.ndarray
    qdot: np.ndarray


@dataclass(frozen=True)
class RolloutResult:
    """Trajectory, events, status and metrics of one rollout.

    t: (N,) s; q, qdot: (N, 9) in model.md's order (m, rad; m/s, rad/s);
    u: (N, 6) joint torques of eq. (15) at each sample, N m (in `ideal` mode
    the torques eq. (15) would have to apply; the plant is driven by Q_d);
    active: (N,) int bit mask of the active constraints (bit 0 toe_r,
    1 heel_r, 2 toe_l, 3 heel_l, 4 knee_r, 5 knee_l); leg_states: (N, 2)
    leg state 1-4 of the right and left leg; events: tuple of Event;
    metrics: `walktune.sim.metrics.Metrics` (a read-only mapping; any
    mapping of the same keys for test doubles); forces: (N, 10) the
    constraint forces of eq. (7) at each sample, in `ROWS` order
    (walktune.model.symbolic): the ground's normal force on toe_r, heel_r,
    toe_l, heel_l (N, pushing away from the ground), their no-slip forces
    along the ground (N, positive forward), the knee stops' torques (N m);
    zero where a constraint is not held (None from a test double);
    with Coulomb friction a slipping foot's no-slip rows are 0 and its
    force along the ground is in friction_force. slip: (N, 2) the feet's
    (right, left) slip signs (0 sticking, +1 / -1 slipping forward /
    backward; all 0 with infinite friction); friction_force: (N, 2) N, the
    ground's force on each foot along the tangent (with Coulomb friction;
    zeros with infinite friction); slip_velocity: (N, 2) m/s, the foot's
    held point's velocity along the tangent (with Coulomb friction; zeros
    otherwise).
    status: `Status`; actuation: `Actuation` (both compare equal to their words).
    """

    status: Status
    reason: str
    t_end: float
    actuation: Actuation
    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    u: np.ndarray
    active: np.ndarray
    leg_states: np.ndarray
    events: tuple[Event, ...]
    metrics: Mapping[str, Any] = field(default_factory=dict)
    forces: np.ndarray | None = None
    slip: np.ndarray | None = None
    friction_force: np.ndarray | None = None
    slip_velocity: np.ndarray | None = None

    @property
    def fell(self) -> bool:
        return self.status not in WALKED

    def heel_strikes(self) -> list[Event]:
        """Strike events (a foot lands after flight) in which a heel lands."""
        return [e for e in self.events if e.kind == "strike" and "heel" in e.detail]
