"""plasticrl: evolved nonlinear local reinforcement-learning rules, reproduced in numba."""

import hashlib
import os
from pathlib import Path

__version__ = "0.1.0"


def kernel_cache_dir(package_dir: Path | None = None) -> Path:
    """Where numba caches the compiled kernels: one folder per version of the package's source.

    numba invalidates a cached kernel only when *its own* file changes, but our kernels inline functions
    from other modules (the population kernel compiles in every task's ``step``). After an edit or a
    ``git pull`` that touches only ``envs/acrobot.py``, the in-tree cache would silently serve the old
    dynamics. Keying the folder on a hash of every source file of the package rules that out.
    """
    root = Path(__file__).resolve().parent if package_dir is None else Path(package_dir)
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "plasticrl" / "numba"
    return base / digest.hexdigest()[:16]


def _configure_numba_cache() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):  # the user's own choice wins
        return
    import numba

    try:
        path = kernel_cache_dir()
        path.mkdir(parents=True, exist_ok=True)
    except OSError:  # no writable cache home: numba falls back to its in-tree cache
        return
    numba.config.CACHE_DIR = str(path)


_configure_numba_cache()
