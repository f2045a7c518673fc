"""Files: atomic writes, the online table's schema, saved rules, and checkpoints.

Every file is written to a temporary name in its final directory and renamed into place, so a killed
run never leaves a half-written table, checkpoint or rule behind, and a write the disk refuses (full,
read-only) leaves the earlier file as it was and raises :class:`~plasticrl.errors.WriteError`. Nothing
read back can run code: rules are JSON, checkpoints an ``.npz`` of plain numeric arrays (never
``allow_pickle``) whose JSON part names the arrays; a file that cannot be read back is a one-line
:class:`~plasticrl.errors.ConfigError` naming it (:func:`read_table`, :func:`load_rule`,
:func:`load_checkpoint`).
"""

import datetime as _dt
import json
import os
import re
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from plasticrl.errors import ConfigError, WriteError
from plasticrl.kernels.rule import FORM_RULE_NAMES, rule_input_names
from plasticrl.kernels.rule_form import form_key


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write(path: Path, write) -> Path:
    """Call ``write(tmp_path)`` then rename the temporary file onto ``path``, which gets the mode an ``open`` would
    give it (0666 less the umask).

    A refused write (``OSError``: no space, read-only, ...) removes the temporary file, leaves ``path``
    as it was and raises :class:`WriteError` naming ``path``.
    """
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.close(fd)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would hide the tables from the rest of a shared group
        write(tmp)
        os.replace(tmp, path)
    except WriteError:
        raise
    except OSError as err:
        raise WriteError(path, _reason(err)) from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            try:
                os.unlink(tmp)
            except OSError:  # a read-only disk keeps the temporary name it refused to fill
                pass
    return path


def _reason(err: OSError) -> str:
    """The system's words for a refused write; pyarrow's errors carry the errno only in their text."""
    code = err.errno or next((int(m) for m in re.findall(r"\[errno (\d+)\]", str(err), flags=re.I)), None)
    return os.strerror(code) if code else str(err).splitlines()[0]


def write_parquet(df: pd.DataFrame, path: Path) -> Path:
    return atomic_write(path, lambda tmp: df.to_parquet(tmp, index=False))


def write_text(path: Path, text: str) -> Path:
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


#: A reproduction's log of its parts' wall times (``<task dir>/parts.csv``), one row per part and run of the command.
PARTS_LOG = "parts.csv"
PARTS_LOG_COLUMNS = ("task", "part", "status", "wall_s", "ended")


def log_part(out: Path, task: str, part: str, ran: bool, wall_s: float) -> None:
    """Append one row to ``out/parts.csv``: status ``ran`` or ``done earlier`` (atomically: rewritten whole)."""
    path = Path(out) / PARTS_LOG
    old = path.read_text(encoding="utf-8") if path.exists() else ",".join(PARTS_LOG_COLUMNS) + "\n"
    ended = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    write_text(path, old + f"{task},{part},{'ran' if ran else 'done earlier'},{wall_s:.1f},{ended}\n")


def read_parts_log(path: Path) -> pd.DataFrame:
    """A ``parts.csv`` written by :func:`log_part`; anything else is a :class:`ConfigError` naming the file."""
    try:
        df = pd.read_csv(path, dtype={"task": str, "part": str, "status": str, "ended": str})
    except (ValueError, UnicodeDecodeError, pd.errors.ParserError) as e:
        raise ConfigError("redraw", f"{path}: not a parts log ({type(e).__name__})") from None
    if tuple(df.columns) != PARTS_LOG_COLUMNS or not pd.api.types.is_numeric_dtype(df["wall_s"]):
        raise ConfigError("redraw", f"{path}: not a parts log (columns {list(df.columns)}; expected "
                                    f"{list(PARTS_LOG_COLUMNS)} with numeric wall_s)")
    return df


def read_table(path: Path) -> pd.DataFrame:
    """A parquet table of a run directory; a damaged one is a :class:`ConfigError` naming the file.

    Damage is reported rather than recomputed: our writes are atomic renames, so a damaged table was
    damaged from outside (a disk, a copy, an edit), and replacing it silently would hide that.
    """
    try:
        return pd.read_parquet(path)
    except Exception as err:  # pyarrow's ArrowInvalid, OSError, ...: all alike
        raise ConfigError(str(path), f"is not a readable parquet table ({type(err).__name__}); "
                                     f"delete it and rerun the same command to recompute it") from None


def online_frame(agent: str, task: str, returns: np.ndarray, steps: np.ndarray, first_trial: int = 0,
                 seed: int = 0, run: str = "") -> pd.DataFrame:
    """One row per (trial, episode) of ``returns[T, E]`` / ``steps[T, E]``.

    ``seed`` and ``run`` (the run's id, :func:`plasticrl.jobs.identity.run_id`) tell runs apart when
    tables of several runs are read together (:mod:`plasticrl.analysis.stats` groups by them).
    """
    T, E = returns.shape
    return pd.DataFrame(
        {
            "agent": pd.Categorical([agent] * (T * E)),
            "task": pd.Categorical([task] * (T * E)),
            "trial": np.repeat(np.arange(first_trial, first_trial + T, dtype=np.int64), E),
            "episode": np.tile(np.arange(E, dtype=np.int64), T),
            "return": returns.reshape(-1).astype(np.float64),
            "steps": steps.reshape(-1).astype(np.int64),
            "seed": np.full(T * E, seed, dtype=np.int64),
            "run": pd.Categorical([run] * (T * E)),
        }
    )


def with_run(df: pd.DataFrame, seed: int, run: str) -> pd.DataFrame:
    """``df`` with the ``seed`` and ``run`` columns of its run (evolution and Table 1 tables)."""
    return df.assign(seed=np.full(len(df), seed, dtype=np.int64), run=pd.Categorical([run] * len(df)))


def save_rule(path: Path, weights: np.ndarray, form: int, window: int, n_synapses: int | None = None, **meta) -> Path:
    """A rule as JSON: its form, window, named weights and free metadata (task, fitness, ...). ``n_synapses``: the
    policy's synapse count, which form 5's (abcd_synapse) names and length need."""
    names = rule_input_names(form, window, n_synapses)
    body = {
        "form": form_key(form),
        "window": int(window),
        "weights": [float(v) for v in np.asarray(weights, dtype=np.float64)],
        "names": names,
        **meta,
    }
    return write_text(path, json.dumps(body, indent=2) + "\n")


def load_rule(path: str, form: int, window: int, key: str = "agent.weights", n_synapses: int | None = None,
              n_weights: int | None = None) -> np.ndarray:
    """Load a rule file saved by :func:`save_rule`, checking it fits the configured rule form (and, for forms 0 and 5,
    the task's ``n_synapses``; ``n_weights``: the genome's length where the policy's shape sets it, a deep one's)."""
    p = Path(path)
    if form in (0, 5) and n_synapses is None:
        raise ConfigError(key, "an abcd_synapse rule has 5 weights per synapse of the task it was evolved on; it is "
                               "tested on that task only (agent=rule, agent=evolve)")
    if not p.is_file():
        raise ConfigError(key, f"no rule file at {str(p)!r}; give 'paper' or the path of a saved rule (.json)")
    try:
        body = json.loads(p.read_text())
        weights = np.asarray(body["weights"], dtype=np.float64)
        form_saved = body["form"] if "form" in body else form_key(form)
        form_saved = form_saved if isinstance(form_saved, str) else int(form_saved)
    except (ValueError, KeyError, TypeError, OSError) as err:
        raise ConfigError(key, f"{str(p)!r} is not a rule file (JSON with a 'weights' list): {type(err).__name__}") from None
    if form_saved != form_key(form):
        raise ConfigError(key, f"{str(p)!r} is a rule of form {form_saved}; the run is configured for form {form_key(form)} "
                               + (f"(set rule.form={form_saved}, or a rule config naming it)" if isinstance(form_saved, str)
                                  else f"(set rule={FORM_RULE_NAMES.get(form_saved, form_saved)})"))
    n = int(n_weights) if n_weights is not None else len(rule_input_names(form, window, n_synapses))
    if weights.ndim != 1 or weights.shape[0] != n:
        on = f" on a policy of {n_synapses} synapses" if form in (0, 5) or n_weights is not None else ""
        raise ConfigError(key, f"{str(p)!r} holds {weights.size} weights; rule form {form} (window {window}) needs {n}{on}")
    if not np.all(np.isfinite(weights)):
        raise ConfigError(key, f"{str(p)!r} holds non-finite weights")
    return weights


CHECKPOINT_SCHEMA = 1
_JSON_KEY = "__json__"


def _split_arrays(obj, arrays: dict):
    """``obj`` with every numpy array replaced by ``{"__ndarray__": name}`` (the array goes into ``arrays``)."""
    if isinstance(obj, np.ndarray):
        if obj.dtype == object:
            raise TypeError("object arrays are not saved in checkpoints")
        name = f"a{len(arrays)}"
        arrays[name] = obj
        return {"__ndarray__": name}
    if isinstance(obj, dict):
        return {str(k): _split_arrays(v, arrays) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_split_arrays(v, arrays) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _join_arrays(obj, arrays):
    if isinstance(obj, dict):
        if set(obj) == {"__ndarray__"}:
            return np.array(arrays[obj["__ndarray__"]])
        return {k: _join_arrays(v, arrays) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_join_arrays(v, arrays) for v in obj]
    return obj


def save_checkpoint(path: Path, state: dict, kind: str) -> Path:
    """Write ``state`` (nested dicts, lists, numbers, strings, numeric arrays) as one ``.npz``, atomically."""
    arrays: dict = {}
    body = json.dumps({"schema": CHECKPOINT_SCHEMA, "kind": kind, "state": _split_arrays(state, arrays)})
    arrays[_JSON_KEY] = np.frombuffer(body.encode(), dtype=np.uint8)

    def write(tmp):
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)

    return atomic_write(path, write)


def load_checkpoint(path: Path, kind: str, key: str = "checkpoint") -> dict:
    """Read a checkpoint written by :func:`save_checkpoint`; anything else is a :class:`ConfigError`.

    Only numeric arrays and JSON are read (``allow_pickle=False``): a crafted file cannot run code.
    """
    path = Path(path)
    try:
        with open(path, "rb") as f, np.load(f, allow_pickle=False) as z:  # our handle: closed even when np.load fails
            arrays = {name: z[name] for name in z.files}
        head = json.loads(arrays.pop(_JSON_KEY).tobytes().decode())
        ok = isinstance(head, dict) and head.get("schema") == CHECKPOINT_SCHEMA and head.get("kind") == kind
    except Exception as err:  # not an npz, object arrays, no JSON part, bad JSON: all refused alike
        raise ConfigError(key, f"{path} is not a plasticrl checkpoint ({type(err).__name__}); delete it to start over") from None
    if not ok:
        raise ConfigError(key, f"{path} is not a {kind} checkpoint of schema {CHECKPOINT_SCHEMA}; delete it to start over")
    return _join_arrays(head["state"], arrays)
