"""One writer per run directory: ``plasticrl.runtime.lock``, held while a job runs in it.

The lock is an exclusive ``flock`` on ``<run dir>/plasticrl.runtime.lock``; the file names its holder (PID,
host, the process's start time, since when, the command) as JSON. A second process that finds the
lock held refuses at once with one line naming the holder (:class:`LockError`, a
:class:`~plasticrl.errors.ConfigError` of key ``hydra.run.dir``: exit status 2). The kernel drops a
``flock`` when its holder dies, even by ``kill -9``, so a lock file whose holder is gone (a dead PID
on this host) is free: the next run takes it over with a one-line warning. Two processes on other
hosts sharing the directory over a network filesystem exclude each other as far as its ``flock``
does (NFS: yes).
"""

import json
import os
import shlex
import socket
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from plasticrl.errors import ConfigError

LOCK = "plasticrl.runtime.lock"


class LockError(ConfigError):
    """The run directory is in use by another process."""


def _start_ticks(pid: int) -> str | None:
    """The process's start time in clock ticks since boot (``/proc/<pid>/stat``), or None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        return stat.rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _alive(pid: int, ticks: str | None) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        pass
    now = _start_ticks(pid)
    return ticks is None or now is None or now == ticks  # another start time: the PID was reused


def _holder(path: Path) -> dict | None:
    try:
        info = json.loads(path.read_text())
        return info if isinstance(info, dict) else None
    except (OSError, ValueError):
        return None


def _describe(info: dict | None) -> str:
    if not info:
        return "another process (its lock file names no holder yet)"
    return (f"PID {info.get('pid')} on host {info.get('host')} since {info.get('since')} "
            f"({info.get('command', 'plasticrl')})")


def _refuse(out: Path, info: dict | None) -> LockError:
    return LockError("hydra.run.dir", f"{out} is in use by {_describe(info)}; wait for it to end or choose another "
                                      f"run directory (if that process is gone, delete {out / LOCK})")


def check_free(out: Path) -> None:
    """Raise :class:`LockError` if a live process holds ``out``'s lock; writes nothing (the CLI's precheck)."""
    import fcntl

    path = Path(out) / LOCK
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise _refuse(Path(out), _holder(path)) from None
    finally:
        os.close(fd)


def acquire(out: Path) -> int:
    """Take ``out``'s lock (see the module's docstring); returns the descriptor to :func:`release`."""
    import fcntl

    out = Path(out)
    path = out / LOCK
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise _refuse(out, _holder(path)) from None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:  # the holder released (unlinked) it between our open and flock
            same = False
        if same:
            break
        os.close(fd)
    old = _holder(path)
    host = socket.gethostname()
    if old and old.get("pid") != os.getpid():
        pid = old.get("pid")
        here = old.get("host") == host
        why = ("no such process" if not _alive(int(pid), old.get("start")) else "its lock was released") \
            if here and isinstance(pid, int) else "its lock was released"
        print(f"plasticrl: warning: {out}: taking over the stale lock of {_describe(old)}: {why}", file=sys.stderr)
    info = {"pid": os.getpid(), "host": host, "start": _start_ticks(os.getpid()),
            "since": time.strftime("%Y-%m-%d %H:%M:%S"), "command": shlex.join(["plasticrl", *sys.argv[1:]])}
    os.ftruncate(fd, 0)
    os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
    return fd


def release(out: Path, fd: int) -> None:
    """Remove the lock file while still holding it, then drop the lock."""
    try:
        os.unlink(Path(out) / LOCK)
    except OSError:
        pass
    os.close(fd)


@contextmanager
def run_lock(out: Path):
    """Hold ``out``'s lock for the ``with`` block."""
    fd = acquire(out)
    try:
        yield
    finally:
        release(out, fd)
