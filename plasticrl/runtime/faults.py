"""SIGTERM and SIGINT: a cluster scheduler's notice before preemption, and Ctrl-C.

While :func:`interruptible` is active, either signal raises :class:`Interrupted` in the main thread.
Python runs a signal handler between bytecodes, never inside a numba kernel call, so the exception
comes as soon as the kernel call in progress returns: one population evaluation while training, one
chunk of test trials while testing. The exception unwinds through everything, so the generation (or
test chunk) in progress is dropped; what is on disk is what finished before it: the checkpoint after
the last finished generation, the finished test chunks (``.partial/``), every table and rule written
(each an atomic rename, so a signal during a write leaves the earlier file). The command prints one
line saying where the work is kept and the command that resumes it, and exits with ``128 + signal``
(143 for SIGTERM, 130 for SIGINT). Rerunning the command ends with the tables of an uninterrupted run.
"""

import signal
from contextlib import contextmanager

SIGNALS = (signal.SIGTERM, signal.SIGINT)


class Interrupted(BaseException):
    """Raised by the handler of :data:`SIGNALS`; a ``BaseException`` so that no ``except Exception`` keeps it."""

    def __init__(self, signum: int):
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def status(self) -> int:
        """The shell's status of a process ended by this signal: 143 (SIGTERM), 130 (SIGINT)."""
        return 128 + self.signum


def _raise(signum, frame):
    raise Interrupted(signum)


@contextmanager
def interruptible():
    """Within the block, SIGTERM and SIGINT raise :class:`Interrupted`; the old handlers come back after."""
    old = {s: signal.signal(s, _raise) for s in SIGNALS}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)

