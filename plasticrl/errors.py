"""One error type for every bad setting or file the user can hand us, and one for a failed write.

The command line catches :class:`ConfigError`, prints its one-line message and exits with status 2.
Messages name the offending key and what is allowed, e.g.
``evaluation.trials: must be an integer >= 1, got -3``. A file in a run directory that cannot be read
back (a damaged table, rule or checkpoint) is a :class:`ConfigError` whose key is the file's path.

:class:`WriteError` is a write the disk refused (full, read-only, gone): the command prints its one
line and exits with status 74 (``EX_IOERR``); every file written before it is intact, since every
file is written to a temporary name and renamed into place (:func:`plasticrl.runtime.io.atomic_write`).
"""

#: The exit status of a write the disk refused (sysexits.h's EX_IOERR).
EXIT_WRITE = 74
#: The exit status of a lost Ray cluster (sysexits.h's EX_UNAVAILABLE).
EXIT_UNAVAILABLE = 69


class ConfigError(ValueError):
    """A user-supplied setting or file is invalid. ``str(err)`` is a single line."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(f"{key}: {message}")


class ClusterLost(ConfigError):
    """The Ray cluster's head stopped answering mid-generation: the command prints one line and exits with
    status 69 (``EX_UNAVAILABLE``) at once, before Ray's client would end the process itself; the checkpoint
    keeps the last finished generation."""


class WriteError(OSError):
    """Writing ``path`` failed (``reason``: the system's words, e.g. 'No space left on device')."""

    def __init__(self, path, reason: str):
        self.path, self.reason = str(path), reason
        super().__init__(f"{path}: cannot write: {reason}; the files written before are intact, free space "
                         f"(or make the disk writable) and rerun the same command to resume")

    def __str__(self) -> str:
        return self.args[0]


def require(cond: bool, key: str, message: str) -> None:
    """Raise :class:`ConfigError` for ``key`` unless ``cond`` holds."""
    if not cond:
        raise ConfigError(key, message)


def as_number(value, key: str, low: float | None = None, integer: bool = False, above: bool = False):
    """``value`` as a finite float (or an int, with ``integer``) ``>= low`` (``> low`` with ``above``);
    anything else (a string, a list, a bool, NaN, infinity, a fraction where an integer is due) is a
    :class:`ConfigError` naming ``key``."""
    what = ("an integer" if integer else "a finite number") + ("" if low is None else f" {'>' if above else '>='} {low:g}")
    try:
        ok = not isinstance(value, (bool, str, bytes)) and float(value) == float(value) and abs(float(value)) != float("inf")
    except (TypeError, ValueError, OverflowError):
        ok = False
    if ok and integer:
        ok = float(value).is_integer()
    if ok:
        x = int(value) if integer else float(value)
        ok = low is None or (x > low if above else x >= low)
    if not ok:
        raise ConfigError(key, f"must be {what}, got {value!r}")
    return x
