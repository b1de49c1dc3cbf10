"""`walktune` on the fake rollout: a TESTING HOOK only.

    python -m walktune.testing.cli [--fake-delay S] [--fake-walker P:S] ARGS...

runs `walktune ARGS...` with `walktune.testing.fake.fake_rollout` injected
(`walktune.cli.main(argv, rollout=...)`; with --fake-delay, the same rollout
taking S seconds of wall time each, so that a signal lands mid-trial). With
--fake-walker P:S, `walktune robustness` walks its episodes with
`walktune.testing.bernoulli.BernoulliWalker` (fall chance P per step, S
seconds of wall time per episode) instead of the simulator
(`main(argv, walker=...)`). The tests of signals, crashes and shared
storages start it as a real process (`walktune.testing.processes`); a study
hands the rollout to its worker processes itself, so no environment
variable or module global is involved.
"""
from __future__ import annotations

import sys
from collections.abc import Sequence

from walktune.cli import main as walktune_main
from walktune.testing.fake import fake_rollout, slowed_fake_rollout
from walktune.testing.bernoulli import BernoulliWalker

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run walktune's CLI on the arguments with the fake rollout injected; its exit status."""
    rest = list(sys.argv[1:] if argv is None else argv)
    delay = 0.0
    if rest[:1] == ["--fake-delay"]:  # only as the first two arguments: the rest are walktune's own
        delay, rest = float(rest[1]), rest[2:]
    walker = None
    if rest[:1] == ["--fake-walker"]:
        chance, _, seconds = rest[1].partition(":")
        walker = BernoulliWalker(float(chance), delay=float(seconds or 0.0))
        rest = rest[2:]
    return walktune_main(rest, rollout=slowed_fake_rollout(delay) if delay > 0 else fake_rollout, walker=walker)


if __name__ == "__main__":
    sys.exit(main())
