"""Published evolved rules: ``zoo:<task>/<reading>/s<seed>`` (the files beside this module, shipped in the wheel).

Each rule is a JSON file written by :func:`plasticrl.runtime.io.save_rule` plus its provenance: ``task``, ``reading`` (the
uniform ``default`` or a labelled per-task profile), ``protocol`` (the final rule's selection and the CoSyNe scheme),
``seed``, ``evolutionary_trial``, ``generation``, ``fitness`` (training), ``test_mean`` (its Table 2 value: the
mean over the test's trials of the last episodes), ``test_median`` (their median), ``source`` (the run folder, relative
to the folder published from) and ``command`` (the command that made the run).

::

    python -m plasticrl.zoo list                       what is published, one line a rule
    python -m plasticrl.zoo publish RUNS [--into DIR]  every evolved run under RUNS as a rule file (make rules DIR=...)
    plasticrl agent=rule agent.weights=zoo:mountain_car/default/s0 task=mountain_car

Files are read as JSON data, never executed; a name that is not published is a one-line error listing what is.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd

from plasticrl.errors import ConfigError

ZOO_DIR = Path(__file__).resolve().parent
PREFIX = "zoo:"
_NAME = re.compile(r"^[a-z0-9_]+/[a-z0-9_.]+/s[0-9]+$")
#: the protocol of the paper's reading: the hall of fame's best rule, JMLR CoSyNe (docs/semantics.md)
DEFAULT_PROTOCOL = "best_ever, jmlr"


def names(root: Path | None = None) -> list[str]:
    """Every published rule's name, sorted."""
    root = Path(root or ZOO_DIR)
    return sorted(p.relative_to(root).with_suffix("").as_posix() for p in root.glob("*/*/s*.json"))


def path_of(name: str, root: Path | None = None, key: str = "agent.weights") -> Path:
    """The file of ``zoo:<task>/<reading>/s<seed>`` (the prefix optional); a :class:`ConfigError` of ``key`` if none."""
    bare = name[len(PREFIX):] if name.startswith(PREFIX) else name
    root = Path(root or ZOO_DIR)
    path = root / f"{bare}.json"
    if not _NAME.match(bare) or not path.is_file():
        known = names(root)
        raise ConfigError(key, f"no published rule {PREFIX}{bare}; published: {', '.join(known) or 'none'} "
                               f"(python -m plasticrl.zoo list)")
    return path


def resolve(name_or_path: str, key: str = "agent.weights") -> Path:
    """A rule file's path: ``zoo:<name>`` looked up here, anything else a path as given."""
    return path_of(name_or_path, key=key) if str(name_or_path).startswith(PREFIX) else Path(name_or_path)


def metadata(name_or_path: str) -> dict:
    """A rule file's contents but its weights (form, names, task, reading, protocol, seed, command ...)."""
    path = resolve(str(name_or_path), key="rule")
    try:
        body = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise ConfigError("rule", f"{str(path)!r} is not a rule file (JSON): {type(err).__name__}") from None
    if not isinstance(body, dict):
        raise ConfigError("rule", f"{str(path)!r} is not a rule file (a JSON object with 'weights')")
    return {k: v for k, v in body.items() if k != "weights"}


def load_rule(name_or_path: str) -> np.ndarray:
    """A rule's weights from ``zoo:<task>/<reading>/s<seed>`` or a rule file's path, its form read from the file
    (:func:`metadata` gives the rest): ``plasticrl.load_rule("zoo:mountain_car/default/s0")``."""
    from plasticrl.runtime.io import load_rule as load_file

    meta = metadata(name_or_path)
    form = int(meta.get("form", 3))
    n_syn = len(meta.get("names", [])) // 5 if form == 5 else None
    return load_file(str(resolve(str(name_or_path), key="rule")), form, int(meta.get("window", 1)), key="rule",
                     n_synapses=n_syn)


def listing(root: Path | None = None) -> pd.DataFrame:
    """One row per published rule: name, task, reading, protocol, seed, form, fitness, test_mean."""
    rows = []
    for name in names(root):
        meta = json.loads(path_of(name, root).read_text(encoding="utf-8"))
        rows.append({"name": PREFIX + name, **{k: meta.get(k) for k in ("task", "reading", "protocol", "seed", "form",
                                                                          "fitness", "test_mean")}})
    return pd.DataFrame(rows, columns=["name", "task", "reading", "protocol", "seed", "form", "fitness", "test_mean"])


def _command(run: Path, stop: Path) -> str:
    """The command of the run at or above ``run`` (its ``.hydra/overrides.yaml``, read as YAML data)."""
    import yaml

    for folder in [run, *run.parents]:
        f = folder / ".hydra" / "overrides.yaml"
        if f.is_file():
            overrides = yaml.safe_load(f.read_text(encoding="utf-8")) or []
            return "plasticrl " + " ".join(str(o) for o in overrides)
        if folder == stop:
            break
    return ""


def _config_value(run: Path, stop: Path, keys: tuple[str, ...]):
    """A value of the composed config of the run at or above ``run`` (``.hydra/config.yaml``, YAML data), or None."""
    import yaml

    for folder in [run, *run.parents]:
        f = folder / ".hydra" / "config.yaml"
        if f.is_file():
            node = yaml.safe_load(f.read_text(encoding="utf-8")) or {}
            for k in keys:
                node = node.get(k) if isinstance(node, dict) else None
            return node
        if folder == stop:
            break
    return None


def _reading(run: Path) -> str:
    """``default``, or the per-task profile's reading for a reproduction's ``.profile/s<seed>`` run (read from the
    profile's table, whose ``reading`` column names it)."""
    if run.parent.name != ".profile":
        return "default"
    table = run.parent.parent / "profile" / "online.parquet"
    if table.is_file():
        col = pd.read_parquet(table, columns=["reading"])["reading"].dropna().astype(str)
        if len(col):
            return str(col.iloc[0])
    return "profile"


def publish(runs: Path, into: Path | None = None) -> list[Path]:
    """Every evolved run under ``runs`` (a folder with ``rule_final.json`` beside ``online.parquet``) as a rule file
    ``into/<task>/<reading>[.<select>.<scheme>]/s<seed>.json`` (default: the package's zoo). The run's own test
    gives ``test_mean`` / ``test_median``; rerunning on the same runs writes the same files."""
    from plasticrl.runtime.io import save_rule

    runs, into = Path(runs).resolve(), Path(into or ZOO_DIR)
    written = []
    for final in sorted(runs.rglob("rule_final.json")):
        run = final.parent
        if not (run / "online.parquet").is_file():
            continue
        body = json.loads(final.read_text(encoding="utf-8"))
        online = pd.read_parquet(run / "online.parquet")
        rows = online[online["agent"].astype(str) == "rule_final"]
        if rows.empty:
            continue
        from plasticrl.analysis.stats import per_trial_means, run_values

        # Table 2's window over the whole table, as table2_seeds.csv computes it (a mean over fewer rows groups
        # otherwise and can differ in the last bit)
        means = per_trial_means(online)
        per_trial = means[means["agent"].astype(str) == "rule_final"]["mean_return"]
        values = run_values(online)
        test_mean = float(values[values["agent"].astype(str) == "rule_final"]["value"].iloc[0])
        select = str(body.get("selection", "best_ever"))
        scheme = str(body.get("scheme") or _config_value(run, runs, ("optimizer", "scheme")) or "jmlr")
        protocol = f"{select}, {scheme}"
        reading = _reading(run)
        label = reading if protocol == DEFAULT_PROTOCOL else f"{reading}.{select}.{scheme}"
        meta = {k: v for k, v in body.items() if k not in ("form", "window", "weights", "names")}
        meta.update(reading=reading, protocol=protocol, test_mean=test_mean,
                    test_median=float(per_trial.median()), test_trials=int(per_trial.size),
                    source=run.relative_to(runs).as_posix() or ".", command=_command(run, runs))
        n_syn = len(body["weights"]) // 5 if int(body["form"]) == 5 else None
        out = into / str(body["task"]) / label / f"s{int(body['seed'])}.json"
        out.parent.mkdir(parents=True, exist_ok=True)
        written.append(save_rule(out, np.asarray(body["weights"], dtype=np.float64), int(body["form"]),
                                 int(body.get("window", 1)), n_synapses=n_syn, **meta))
    return written
