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
