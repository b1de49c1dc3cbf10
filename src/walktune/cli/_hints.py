"""What to try when a walk does not walk: one line for `simulate` and `animate`."""
from __future__ import annotations

import re
import sys

from walktune.plant.variant import Actuation

__all__ = ["fall_hint", "print_fall_hint"]

#: The packaged gain sets that walk in `joints` from fig4, fig5 and fig6 (the speed library's entries and the
#: CMA-ES tuned set); Table II's sets (table2, table3, ...) walk in `ideal` (docs/paper.md, Fig. 4).
_JOINTS_SETS = "--gains v0.81 (the speed library's 0.81 m/s entry; v0.60 ... v1.20) or --gains tuned_efficient"
#: the packaged sets tuned for `joints` in the paper's world (a hint does not offer a set its own gains are)
_JOINTS_NAMES = re.compile(r"v\d\.\d\d|tuned_efficient")


def fall_hint(*, status: str, actuation: str, gains_name: str, initial: str, robot: str | None = None) -> str | None:
    """One line saying what to try after a rollout ended `status` (None for a walk); the
    commands print it on stderr as "walktune: hint: ...".

    status: the rollout's Status value; actuation: 'joints' | 'ideal';
    gains_name: the gain file's stem (``table2``; ``robot_v0.81`` for the packaged robot gait);
    initial: the start's name; robot: the robot profile's name, None (or 'paper') for the paper's world.
    """
    if status == "walking":
        return None
    where = f" under robot {robot}" if robot not in (None, "paper") else ""
    what = f"{gains_name} from {initial} in {actuation}{where}: {status}"
    if where:  # the paper's and the library's gains ask more than a robot's actuators give (docs/robustness.md)
        other = ("another start (--initial fig4 or fig5: it falls from fig6)" if gains_name == "robot_v0.81"
                 else "--gains robot_v0.81 (0.81 m/s, tuned under robot human_scale)")
        return f"{what}: try {other}, or leave out --robot (the paper's actuators)"
    if actuation == Actuation.JOINTS:
        if _JOINTS_NAMES.fullmatch(gains_name):  # already a joints set: not itself again
            others = " or ".join(f"--initial {s}" for s in ("fig4", "fig5", "fig6") if s != initial)
            return f"{what}: try another start ({others}), or --actuation ideal"
        paper = gains_name.startswith(("table2", "table3"))
        ideal = "--actuation ideal (where the paper's gains walk)" if paper else "--actuation ideal"
        return f"{what}: try {ideal}, or a gain set tuned for joints: {_JOINTS_SETS}"
    return (f"{what}: try another start (--initial fig4, fig5 or fig6), or --gains table2, which walks"
            " from fig4 in ideal")


def print_fall_hint(result, inputs) -> None:
    """`fall_hint` of a RolloutResult and its RunInputs, on stderr (nothing for a walk)."""
    from walktune.config.paths import ROBOT_GAINS, ROBOT_PREFIX

    path = inputs.gains_path  # a robot gait by its packaged name (robot_v0.81 is speeds_robot/v0.81.yaml)
    name = ROBOT_PREFIX + path.stem if path.parent.name == ROBOT_GAINS else path.stem
    robot = getattr(inputs.robot, "name", None)
    hint = fall_hint(status=str(result.status), actuation=inputs.actuation, gains_name=name,
                     initial=inputs.initial.name, robot=robot)
    if hint is not None:
        print(f"walktune: hint: {hint}", file=sys.stderr)
