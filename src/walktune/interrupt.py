"""Ctrl-C and SIGTERM as a flag, checked at safe points.

Python's default SIGINT handler raises KeyboardInterrupt wherever the main
thread happens to be. Inside CasADi's C++ code (e.g. ``DM.__array__``) that
surfaces as ``SystemError: ... returned a result with an exception set``,
which a broad ``except Exception`` then mistakes for a failed rollout. Here
SIGINT and SIGTERM only SET A FLAG; the code checks it between kernel calls
(`walktune.sim.simulator.simulate`, once per step), between scenarios
(`walktune.tuning.evaluate.evaluate`) and between trials
(`walktune.tuning.study`), where `check` raises `Interrupted`.

`Interrupted` derives from KeyboardInterrupt, so Optuna marks the trial it
interrupts FAIL and every ``except Exception`` lets it through.

Where nothing checks the flag (waiting on a pool, reading a storage), the
signal is acted on anyway after `GRACE` seconds: a one-shot SIGALRM raises
`Interrupted` in the main thread, as Python's default handler would have.
A second SIGINT/SIGTERM raises at once. Exit status: 128 + the signal number
(130 SIGINT, 143 SIGTERM).

Some native calls never come back to Python for tens of seconds (CasADi
building an IPOPT problem over a whole stride: 15-30 s in one C++ call),
so neither the flag nor SIGALRM can act. `native_section` covers such a
call: the signal's C-level wakeup byte (`signal.set_wakeup_fd`) reaches a
watchdog thread (CasADi releases the GIL), which ends the process with the
same line and status after HARD_GRACE seconds if the call has not returned
by then. Only for sections with nothing to clean up (nothing being
written, no child process).
"""
from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator

__all__ = ["GRACE", "HARD_GRACE", "Interrupted", "check", "disarm", "install", "native_section", "requested",
           "reset", "exit_status"]

#: Seconds a pending signal waits for a `check` before SIGALRM raises it.
GRACE = 0.5
#: Seconds a signal waits in a `native_section` before the process ends.
HARD_GRACE = 2.0

_pending: int | None = None  # the signal number, once one arrived
_installed = False
_native = False  # inside a `native_section`


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM asked the process to stop; `signum` says which."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"interrupted by {signal.Signals(signum).name}")
        self.signum = int(signum)

    @property
    def exit_status(self) -> int:
        return 128 + self.signum


def _on_signal(signum: int, frame: object) -> None:
    global _pending
    if _pending is not None and not _native:  # the second one: stop now
        raise Interrupted(signum)
    if _pending is None:
        _pending = signum
    signal.setitimer(signal.ITIMER_REAL, GRACE)


def _on_alarm(signum: int, frame: object) -> None:
    # inside a native section the watchdog ends the process: an exception raised
    # here would surface inside the native code (CasADi turns it into a warning)
    if _pending is not None and not _native:
        raise Interrupted(_pending)


def install() -> None:
    """Route SIGINT and SIGTERM to the flag (main thread only; idempotent)."""
    global _installed
    if threading.current_thread() is not threading.main_thread():
        return
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    signal.signal(signal.SIGALRM, _on_alarm)
    _installed = True


def requested() -> int | None:
    """The signal number that asked to stop, or None."""
    return _pending


def check() -> None:
    """Raise `Interrupted` if a signal asked to stop (cheap: one global read)."""
    if _pending is not None:
        _raise()


def _raise() -> None:
    if threading.current_thread() is threading.main_thread():
        signal.setitimer(signal.ITIMER_REAL, 0.0)
    raise Interrupted(_pending)  # type: ignore[arg-type]


def disarm() -> None:
    """Cancel the pending SIGALRM (before the process exits: at interpreter
    shutdown the default SIGALRM action would kill it)."""
    if threading.current_thread() is threading.main_thread():
        signal.setitimer(signal.ITIMER_REAL, 0.0)


def reset() -> None:
    """Forget a pending signal (tests; a caller that handled it)."""
    global _pending
    _pending = None
    if threading.current_thread() is threading.main_thread():
        signal.setitimer(signal.ITIMER_REAL, 0.0)


def exit_status(default: int = 130) -> int:
    """128 + the pending signal number (default when none is pending)."""
    return default if _pending is None else 128 + _pending


@contextlib.contextmanager
def native_section(grace: float = HARD_GRACE) -> Iterator[None]:
    """Run a native call that may not return to Python for long: a SIGINT or
    SIGTERM that arrives in it ends the process after `grace` s (if the call
    is still running then) with "walktune: interrupted" on stderr and 128 +
    the signal number, as the CLI would. Outside the main thread, or where
    the handlers are not installed, it does nothing."""
    if not _installed or threading.current_thread() is not threading.main_thread():
        yield
        return
    read_end, write_end = os.pipe()
    os.set_blocking(write_end, False)
    done = threading.Event()
    wanted = {int(signal.SIGINT), int(signal.SIGTERM)}

    def watch() -> None:
        while not done.is_set():
            try:
                data = os.read(read_end, 64)
            except OSError:
                return
            if not data:
                return
            hits = [b for b in data if b in wanted]
            if hits and not done.wait(grace):
                os.write(2, b"walktune: interrupted\n")
                os._exit(128 + hits[0])

    try:
        previous = signal.set_wakeup_fd(write_end, warn_on_full_buffer=False)
    except ValueError:  # not the main thread of the main interpreter
        os.close(read_end)
        os.close(write_end)
        yield
        return
    global _native
    watchdog = threading.Thread(target=watch, name="walktune-native-section", daemon=True)
    watchdog.start()
    try:
        if _pending is not None:  # a signal before the section: act on it now
            _raise()
        _native = True
        yield
    finally:
        _native = False
        done.set()
        signal.set_wakeup_fd(previous)
        os.close(write_end)   # the watchdog's read returns b"" and it ends
        watchdog.join(timeout=1.0)
        os.close(read_end)
        sys.stderr.flush()
