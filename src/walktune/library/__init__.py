"""The speed library: gains per target speed, verified and exported.

- `walktune.library.spec`: the library file (studies/speed_library.yaml).
- `walktune.library.verify`: the measured figures and the expensive checks
  (Fig. 11 pushes, Fig. 12 model error with early stop); `walktune.library.mfpt`:
  the MFPT check on randomised episodes (`verify.mfpt`). A file's `robot:`
  profile reaches every one of them.
- `walktune.library.build`: warm-started studies per speed, candidates,
  verification, export to configs/gains/speeds/vX.XX.yaml.
- `walktune.library.entry`: an exported entry read back (`load_entry`).
- `walktune.library.refine`: the refine stage, an entry refined by
  `walktune optimize` in a trust region, kept only if cheaper and passing
  every check; `walktune.library.refine_settings`: its `refine:` block.
- `walktune.library.report`: the table of `walktune library --report`.
"""
from walktune.library.build import SpeedOutcome, build_library, export_entry
from walktune.library.entry import load_entry
from walktune.library.mfpt import check_mfpt
from walktune.library.report import format_report, library_rows
from walktune.library.spec import LibrarySpec, load_library_spec, speed_label
from walktune.library.verify import (
    CheckResult,
    SimulatorChecks,
    check_model_error,
    check_push_margin,
    check_pushes,
    measure,
)

__all__ = [
    "CheckResult",
    "LibrarySpec",
    "SimulatorChecks",
    "SpeedOutcome",
    "build_library",
    "check_mfpt",
    "check_model_error",
    "check_push_margin",
    "check_pushes",
    "export_entry",
    "format_report",
    "library_rows",
    "load_entry",
    "load_library_spec",
    "measure",
    "speed_label",
]
