"""Library checks for a test build under a robot profile: a TESTING DOUBLE only.

`MfptOnlyChecks` stands in for `walktune.library.verify.SimulatorChecks` in
a small real build (tests/test_library_robot.py): it runs the real MFPT
check (`walktune.library.mfpt.check_mfpt`, on the simulator, under the
library's robot profile) and leaves out the Fig. 11 pushes and the Fig. 12
model error, which no packaged gain set passes under `human_scale` (Table
II walks there from fig5 only; the pushes start from fig4 and fig6 too,
docs/robot.md), so that the build can export an entry whose figures show
the profile. The two left-out checks are tested on the profile by
themselves. It counts its runs.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from walktune.library.mfpt import check_mfpt

__all__ = ["MfptOnlyChecks"]


@dataclass
class MfptOnlyChecks:
    """mfpt: the `walktune.library.spec.MfptCheck`; robot: the profile's name or file (the library's
    robot_ref); actuation; calls: runs so far."""

    mfpt: Any
    robot: str | None
    actuation: str = "joints"
    calls: int = field(default=0)

    def run(self, gains: Any) -> list[Any]:
        """The MFPT check only (module docstring)."""
        self.calls += 1
        return [check_mfpt(gains, self.mfpt, actuation=self.actuation, robot=self.robot)]
