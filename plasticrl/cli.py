"""The ``plasticrl`` command: Hydra composes ``conf/``, :mod:`plasticrl.experiment` runs the job.

Examples::

    plasticrl agent=rule agent.weights=paper task=acrobot      # test Table 4's acrobot rule
    plasticrl task=acrobot optimizer=cosyne rule=eq2 seed=3    # evolve, then test (the paper's protocol)
    plasticrl agent=sarsa task=mountain_car observability=full # the SARSA(lambda) baseline
    plasticrl -m task=mountain_car,acrobot seed=0,1            # a sweep (hydra/launcher=joblib for parallel)

Bad settings are reported on one line (``plasticrl: error: <key>: <what is allowed>``) with exit
status 2, before anything is written; under ``-m`` every job of the sweep is validated before the first
is launched, and the sweep ends with a summary that lists the jobs that failed while running.

Own configs: ``plasticrl --config-dir my_conf task=my_task`` adds the config groups in ``my_conf/``
(``my_conf/task/my_task.yaml``, ``my_conf/optimizer/...``) to the package's own.
"""

import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from .config import CONF_DIR, GROUPS, compose, options
from .errors import ConfigError


def fail(message: str) -> "NoReturn":  # noqa: F821
    print(f"plasticrl: error: {message}", file=sys.stderr)
    sys.exit(2)


_VALUE_FLAGS = ("--config-dir", "-cd", "--config-path", "-cp", "--config-name", "-cn", "--experimental-rerun")
_INFO_FLAGS = ("--help", "-h", "--hydra-help", "--cfg", "-c", "--info", "-i", "--shell-completion", "-sc")


def split_argv(argv: list[str]) -> tuple[list[str], str | None, bool, bool]:
    """``(overrides, config_dir, multirun, info_only)`` of a command line."""
    overrides, config_dir, multirun, info = [], None, False, False
    i = 0
    while i < len(argv):
        a = argv[i]
        flag, eq, val = a.partition("=")
        if flag in _VALUE_FLAGS:
            if not eq:
                i += 1
                val = argv[i] if i < len(argv) else ""
            if flag in ("--config-dir", "-cd"):
                config_dir = val
        elif a in ("-m", "--multirun"):
            multirun = True
        elif a in _INFO_FLAGS:
            info = True
            if a in ("--cfg", "-c", "--info", "-i", "--shell-completion", "-sc") and i + 1 < len(argv) and "=" not in argv[i + 1]:
                i += 1  # their optional value (job | hydra | all ...)
        elif not a.startswith("-"):
            overrides.append(a)
        i += 1
    return overrides, config_dir, multirun, info


def sweep_jobs(overrides: list[str], config_dir: str | None, limit: int = 10_000) -> tuple[list[list[str]], bool]:
    """Every job's overrides of a sweep: the command line's sweeps and the config's
    ``hydra.sweeper.params`` (an experiment's), expanded as Hydra's basic sweeper does (the config's
    axes first, the first axis slowest), and whether the config itself asks for ``hydra.mode=MULTIRUN``
    (``+experiment=reproduce`` and ``study`` do, so they sweep without ``-m``)."""
    import itertools

    from hydra import compose as hydra_compose, initialize_config_dir
    from hydra.core.override_parser.overrides_parser import OverridesParser

    plain = [o for o in overrides if not o.startswith(("hydra.", "hydra/"))]
    parsed = OverridesParser.create().parse_overrides(plain)
    axes = {}
    for o in parsed:
        key = o.get_key_element()
        axes[key] = [f"{key}={v}" for v in o.sweep_string_iterator()] if o.is_sweep_override() else [o.input_line]
    base = [values[0] for values in axes.values()]  # one job's config: it holds the sweeper's params
    search = [f"hydra.searchpath=[file://{Path(config_dir).resolve()}]"] if config_dir else []
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        cfg = hydra_compose("config", overrides=base + search, return_hydra_config=True)
    ordered = {}
    for key, values in (cfg.hydra.sweeper.get("params") or {}).items():
        parsed_cfg = OverridesParser.create().parse_overrides([f"{key}={values}"])[0]
        ordered[key] = [f"{key}={v}" for v in parsed_cfg.sweep_string_iterator()] if parsed_cfg.is_sweep_override() else [parsed_cfg.input_line]
    for key, values in axes.items():  # the command line wins over the config's sweep, in the config's place
        ordered[key] = values
    jobs = [list(c) for c in itertools.islice(itertools.product(*ordered.values()), limit)]
    return jobs, str(cfg.hydra.mode) in ("MULTIRUN", "RunMode.MULTIRUN")


def precheck(argv: list[str]) -> None:
    """Check the command line before Hydra creates any directory.

    Group choices must name a config of that group; then the whole config of every job is composed
    and validated (prepared, not run): the one job, or every job of a ``-m`` sweep before any is
    launched. So every bad setting fails here, on one line, and nothing is written.
    """
    overrides, config_dir, multirun, info = split_argv(argv)
    for o in overrides:
        key, _, value = o.partition("=")
        key = key.lstrip("+~")
        if key in GROUPS:
            allowed = options(key, config_dir)
            for v in value.split(","):
                if v and v not in allowed:
                    fail(f"{key}: unknown choice {v!r}; allowed: {', '.join(allowed)}")
    if info:
        return
    from .experiment import prepare

    try:
        jobs, config_multirun = sweep_jobs(overrides, config_dir)
    except Exception as err:  # Hydra's override and composition errors are multi-line
        fail(str(err).strip().splitlines()[0])
    multirun = multirun or config_multirun
    if not multirun:
        jobs = [[o for o in overrides if not o.startswith(("hydra.", "hydra/"))]]
    for job in jobs:
        try:
            cfg = compose(job, config_dir)
        except Exception as err:
            fail((f"sweep job {' '.join(job)}: " if multirun else "") + str(err).strip().splitlines()[0])
        try:
            prepare(cfg)
        except ConfigError as err:
            fail((f"sweep job {' '.join(job)}: " if multirun else "") + str(err))


FAILED = "FAILED.txt"  # a sweep job that failed while running leaves its one-line error here


def _log(lines: list[str]) -> None:
    """Print ``lines`` and append them to the run directory's log file (Hydra's file handler)."""
    import logging

    for line in lines:
        print(line)
    handlers = [h for h in logging.getLogger().handlers if isinstance(h, logging.FileHandler)]
    for line in lines:
        record = logging.LogRecord("plasticrl", logging.INFO, __file__, 0, line, None, None)
        for h in handlers:
            h.handle(record)


@hydra.main(config_path=CONF_DIR, config_name="config", version_base=None)
def _app(cfg: DictConfig) -> None:
    from hydra.types import RunMode

    from .api import run_config

    hc = HydraConfig.get()
    out = Path(hc.runtime.output_dir)
    (out / FAILED).unlink(missing_ok=True)
    try:
        result = run_config(cfg, out)  # validates everything before writing anything
    except ConfigError as err:  # a bad setting, or one found while running (a checkpoint of other settings)
        if hc.mode != RunMode.MULTIRUN:
            fail(str(err))
        (out / FAILED).write_text(str(err) + "\n")  # the sweep goes on; SweepSummary lists it
        print(f"plasticrl: error: {err}", file=sys.stderr)
        return
    _log(result.lines)


class SweepSummary(Callback):
    """``on_multirun_end``: how many jobs the sweep ran and which failed (their one-line errors)."""

    failed = 0

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        root = Path(config.hydra.sweep.dir)
        bad = sorted(root.rglob(FAILED))
        n = sum(1 for _ in root.rglob(".hydra/overrides.yaml"))
        print(f"sweep: {n} job(s) in {root}, {len(bad)} failed")
        for path in bad:
            print(f"  failed: {path.parent.relative_to(root)}: {path.read_text().strip()}")
        SweepSummary.failed = len(bad)


def main() -> None:
    precheck(sys.argv[1:])
    _app()
    if SweepSummary.failed:
        sys.exit(1)


if __name__ == "__main__":
    main()
