"""Exceptions of walktune: one base class, a few specific ones."""


class WalktuneError(Exception):
    """Base class of every error walktune raises on purpose."""


class ConfigError(WalktuneError, ValueError):
    """Bad input: a file, field or value that cannot be used.

    The message is one line naming the file, the field and the value, and how
    to fix it; the CLI prints it and exits with status 2.
    """


class SimulationError(WalktuneError, RuntimeError):
    """A simulation could not be carried out (not a fall: falls are results)."""


class RolloutError(WalktuneError):
    """A rollout raised an exception (a bug or a broken input, not a physics outcome)."""


class CompilerError(WalktuneError, RuntimeError):
    """The C compiler that builds the simulator's kernels is missing or failed.

    The message is one line (what failed and how to fix it); `stderr` holds
    the compiler's full output.
    """

    def __init__(self, message: str, stderr: str = ""):
        super().__init__(message)
        self.stderr = stderr


class NoCompilerError(CompilerError, ConfigError):
    """No C compiler on PATH: a setup problem the user fixes (CLI exit status 2)."""


class WriteError(WalktuneError, OSError):
    """A file could not be written for lack of room or permission (a full
    disk, a quota, a read-only filesystem). The message is one line: what
    could not be written, why, and that what was stored before is intact.
    The CLI prints it and exits with status 1."""
