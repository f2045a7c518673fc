"""Where and on what a run ran: one JSON line in its folder each time a job starts there.

A run folder is written by one or more invocations (a resumed run continues on whatever code and machine the
next invocation has). ``provenance.jsonl`` gets one line per invocation: when it started, the package version and
git commit, the libraries that compute (numpy, numba, llvmlite), the CPU and its vector features, numpy's vector
targets, the C library and a fingerprint of its math functions.

The fingerprint matters because the kernels call libm (``sin``, ``cos``, ``tanh``, through numba) and glibc
picks its implementation by CPU feature at load time: on this machine the FMA and the SSE2/AVX variants give
different last bits (``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA`` changes all four fingerprints; see
docs/semantics.md, "Determinism across machines"). Two runs of one seed are byte-identical when their
fingerprints, code and library versions agree; lines that disagree say where to look when they are not.

Read back with :func:`read_provenance`: JSON only, nothing that executes.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import importlib.metadata
import importlib.util
import json
import math
import os
import platform
import struct
import subprocess
from contextlib import contextmanager, suppress
from functools import lru_cache
from pathlib import Path

from plasticrl.errors import ConfigError

PROVENANCE_LOG = "provenance.jsonl"
#: the libraries listed by :func:`software_versions` (the first three compute a run's numbers)
SOFTWARE = ("numpy", "numba", "llvmlite", "pandas", "scipy", "matplotlib", "pyarrow")
#: the CPU features that choose glibc's math variants (x86-64) or change vector code
CPU_FEATURES = ("sse4_2", "avx", "avx2", "fma", "avx512f")
#: the fields of a line that decide a run's numbers (beside its config): equal fields, equal tables
NUMERIC_FIELDS = ("version", "commit", "numpy", "numba", "llvmlite", "libm", "numpy_simd")


def software_versions() -> dict[str, str]:
    """Python and library versions; "not installed" for libraries that are absent."""
    versions = {"python": platform.python_version()}
    for name in SOFTWARE:
        if importlib.util.find_spec(name) is None:
            versions[name] = "not installed"
            continue
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = getattr(__import__(name), "__version__", "unknown")
    return versions


def _git(pkg: Path, *args: str) -> str | None:
    try:
        res = subprocess.run(["git", *args], cwd=pkg, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return res.stdout.strip() if res.returncode == 0 else None


def git_commit(cwd: Path | None = None, dirty: bool = False) -> str | None:
    """``git rev-parse HEAD`` of the checkout this package is tracked in, or None where it is not one (a wheel,
    also one installed inside some other repository). ``dirty``: ``+dirty`` appended when the package's
    tracked files differ from that commit."""
    pkg = cwd or Path(__file__).resolve().parent.parent  # the package folder (plasticrl/)
    if _git(pkg, "ls-files", "--error-unmatch", "__init__.py") is None:
        return None
    commit = _git(pkg, "rev-parse", "HEAD")
    if not commit:
        return None
    if dirty and _git(pkg, "status", "--porcelain", "--", ".") not in ("", None):
        commit += "+dirty"
    return commit


def libm_fingerprint(n: int = 4096) -> str:
    """The first 12 hex digits of a SHA-1 over ``sin``, ``cos``, ``tanh`` and ``exp`` of the C library (Python's
    ``math`` calls the same functions the kernels' numba code does) at ``n`` fixed points in [-40, 40)."""
    h = hashlib.sha1()
    for f in (math.sin, math.cos, math.tanh, math.exp):
        for i in range(n):
            x = -40.0 + 80.0 * i / n + 1e-3 * math.sqrt(i)  # not on a grid a polynomial could hit exactly
            h.update(struct.pack("<d", f(x)))
    return h.hexdigest()[:12]


def cpu() -> dict[str, str]:
    """The CPU's model and which of :data:`CPU_FEATURES` it has (Linux's ``/proc/cpuinfo``; elsewhere the model
    only)."""
    model, flags = None, None
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                key, _, value = line.partition(":")
                key = key.strip()
                if key == "model name" and model is None:
                    model = value.strip()
                elif key in ("flags", "Features") and flags is None:
                    flags = set(value.split())
                if model is not None and flags is not None:
                    break
    except OSError:
        pass
    model = model or platform.processor() or platform.machine()
    features = "unknown" if flags is None else ",".join(f for f in CPU_FEATURES if f in flags) or "none"
    return {"cpu": model, "cpu_features": features}


def numpy_simd() -> str:
    """The vector targets numpy dispatches to on this CPU (``NPY_DISABLE_CPU_FEATURES`` removes some): on AVX-512
    its float64 exp/log are its own code, not libm's; "unknown" where numpy does not say."""
    try:
        from numpy._core import _multiarray_umath as umath
    except ImportError:  # numpy 1.x
        try:
            from numpy.core import _multiarray_umath as umath
        except ImportError:
            return "unknown"
    features = getattr(umath, "__cpu_features__", {})
    return ",".join(t for t in getattr(umath, "__cpu_dispatch__", []) if features.get(t)) or "none"


@lru_cache(maxsize=1)
def machine() -> dict[str, str]:
    """What this process computes with: package, commit, libraries, CPU, C library and its fingerprint."""
    from plasticrl import __version__

    libc, libc_version = platform.libc_ver()
    info = {"version": __version__, "commit": git_commit(dirty=True) or "none"}
    info.update(software_versions())
    info.update(cpu())
    info["numpy_simd"] = numpy_simd()
    info.update({"machine": platform.machine(), "host": platform.node(), "libc": f"{libc} {libc_version}".strip(),
                 "libm": libm_fingerprint(), "glibc_tunables": os.environ.get("GLIBC_TUNABLES", "")})
    return info


def _write_log(path: Path, lines: list[dict]) -> None:
    """Rewrite ``path`` with ``lines`` atomically, so a killed run never leaves half a line."""
    from plasticrl.runtime.io import atomic_write

    text = "".join(json.dumps(entry, sort_keys=True) + "\n" for entry in lines)
    atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


#: A line's ``status`` while its invocation runs, and what the next invocation writes over it when the first ended
#: without a word (kill -9, a power cut, the out-of-memory killer): the directory's lock says no other one runs.
RUNNING, KILLED = "running", "killed"


@contextmanager
def invocation(out: Path, **extra):
    """Around a job's run in ``out`` (holding its lock): its line (:func:`machine`, ``started``, ``extra``) joins
    ``out/provenance.jsonl`` at once with ``status`` ``running``, and afterwards says how the job ended: ``ran``,
    or the exception that ended it. A line still ``running`` when the next invocation starts was left by one
    killed without a word, and becomes ``killed``: the machine it computed on stays on record. A job refused for
    a bad setting or file (:class:`ConfigError`) leaves the log as it was: it computed nothing."""
    line = {"started": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"), **machine(), **extra}
    path = Path(out) / PROVENANCE_LOG
    before = path.read_bytes() if path.exists() else None
    earlier = [{**e, "status": KILLED} if e.get("status") == RUNNING else e
               for e in (read_provenance(path) if before is not None else [])]
    _write_log(path, [*earlier, {**line, "status": RUNNING}])
    try:
        yield line
    except ConfigError:
        from plasticrl.runtime.io import atomic_write

        with suppress(OSError):
            if before is None:
                path.unlink()
            else:
                atomic_write(path, lambda tmp: Path(tmp).write_bytes(before))
        raise
    except BaseException as err:  # interrupted, killed by a signal handler, a refused write: what ran is kept
        with suppress(OSError, ConfigError):
            _write_log(path, [*earlier, {**line, "status": type(err).__name__}])
        raise
    _write_log(path, [*earlier, {**line, "status": "ran"}])


def read_provenance(path: Path) -> list[dict]:
    """The lines of a ``provenance.jsonl``; a file that is not one is a :class:`ConfigError` naming it."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(str(path), f"cannot be read as a provenance log ({type(err).__name__})") from None
    out = []
    for n, raw in enumerate(text.splitlines(), 1):
        if not raw.strip():
            continue
        try:
            entry = json.loads(raw)
        except json.JSONDecodeError:
            entry = None
        if not isinstance(entry, dict) or not all(isinstance(v, (str, int, float, bool)) or v is None
                                                  for v in entry.values()):
            raise ConfigError(str(path), f"line {n} is not a JSON object of plain values (a provenance log)")
        out.append(entry)
    return out
