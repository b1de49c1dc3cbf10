"""Testing helpers (not used by walktune itself).

- `walktune.testing.postgres.PostgresServer` runs a throw-away PostgreSQL
  server for the tests of database storages (tests/conftest.py);
- `walktune.testing.fake` is the fast stand-in rollout, and
  `python -m walktune.testing.cli ARGS...` runs `walktune ARGS...` on it;
- `walktune.testing.processes` starts real `walktune` processes for the
  tests of signals and shared storages, and waits on them;
- `walktune.testing.journal_faults` damages a journal the ways a crash, a
  full disk or a foreign tool does (the tests of `walktune storage check`
  and the readers, and bench/soak.py);
- `walktune.testing.trial_world` is a synthetic world of trial-mode
  evaluations for brute-force checks of the mode selection's screen."""
from walktune.testing.postgres import PostgresServer

__all__ = ["PostgresServer"]
