"""One error type for every bad setting or file the user can hand us.

The command line catches :class:`ConfigError`, prints its one-line message and exits with status 2.
Messages name the offending key and what is allowed, e.g.
``evaluation.trials: must be an integer >= 1, got -3``.
"""


class ConfigError(ValueError):
    """A user-supplied setting or file is invalid. ``str(err)`` is a single line."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(f"{key}: {message}")


def require(cond: bool, key: str, message: str) -> None:
    """Raise :class:`ConfigError` for ``key`` unless ``cond`` holds."""
    if not cond:
        raise ConfigError(key, message)
