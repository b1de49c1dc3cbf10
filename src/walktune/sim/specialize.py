"""The background compiler of mode-specialized kernels (`python -m walktune.sim.specialize JOB`).

A rollout asks for the kernels of each contact mode it visits, specialized
to that mode (the flags act, slide, mon, fwd as constants: the masked rows
of eq. (3) drop out; about half the arithmetic per flow evaluation). This
detached, niced process generates and compiles them one after another
(`walktune.sim.kernels.compile_special`); a process picks them up at its
next start or `Kernels.refresh_all` (between tuning trials), never within a
rollout. JOB: a pickle of the biped's parameters and (variant, flags, path)
items, removed at the end with the items' `.building` markers.
"""
from __future__ import annotations

import pickle
import sys
from pathlib import Path

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    job = Path((argv if argv is not None else sys.argv[1:])[0])
    try:
        with open(job, "rb") as fh:
            spec = pickle.load(fh)
        from walktune.model.biped import Biped
        from walktune.sim.kernels import compile_special

        biped = Biped(spec["params"])
        for variant, flags, so in spec["items"]:
            try:
                compile_special(biped, variant, flags, Path(so))
            except Exception as exc:  # noqa: BLE001 - a failed one is simply not there; the generic kernels serve
                print(f"walktune: specialized kernels {so}: {exc}", file=sys.stderr)
            finally:
                Path(so + ".building").unlink(missing_ok=True)
    finally:
        job.unlink(missing_ok=True)
        for _, _, so in spec.get("items", []) if "spec" in locals() else []:
            Path(so + ".building").unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
