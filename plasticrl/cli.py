"""The ``plasticrl`` command: Hydra composes ``conf/``, :mod:`plasticrl.jobs.experiment` runs the job.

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

import os
import re
import shlex
import signal
import sys
from pathlib import Path


def _starting(signum, frame):  # SIGTERM / SIGINT while the modules below load (seconds): nothing is written yet
    os.write(2, (f"plasticrl: interrupted by {signal.Signals(signum).name} while starting; nothing was written; "
                 f"run again: {shlex.join(['plasticrl', *sys.argv[1:]])}\n").encode())
    os._exit(128 + signum)


#: The console script (``plasticrl ...``): its signals say one line while the modules load; any other importer
#: (pytest, a notebook) keeps its own handlers.
_EARLY = {s: signal.signal(s, _starting) for s in (signal.SIGTERM, signal.SIGINT)} if Path(sys.argv[0]).name == "plasticrl" else {}

#: The groups a user picks, in the order ``--help`` lists them (``+`` where the group is not in the defaults list).
#: Schemas (``*_schema``) and the groups chosen by the task's name (optimizer_task, evaluation_task, ...) stay out.
HELP_GROUPS = (("task", ""), ("agent", ""), ("optimizer", ""), ("rule", ""), ("experiment", "+"), ("reading", "+"))


def _choice_line(path: Path) -> str:
    """A config file's first comment line that says something (not a ``@package`` directive), shortened."""
    for line in path.read_text().splitlines():
        text = line.lstrip("# ").strip() if line.startswith("#") else ""
        if text and not text.startswith("@package"):
            return text if len(text) <= 96 else text[:93].rsplit(" ", 1)[0] + " ..."
    return ""


def quick_help(conf: Path) -> str:
    """``plasticrl --help`` without Hydra or numba: config.yaml's help header and footer, and every group and
    choice a user picks with its file's first comment line."""
    import yaml

    helpcfg = yaml.safe_load((conf / "config.yaml").read_text())["hydra"]["help"]
    out = [helpcfg["header"].rstrip(), "", "Groups and choices (group=choice; '+group=choice' for a group not chosen by default):"]
    for group, plus in HELP_GROUPS:
        out.append(f"  {plus}{group}=")
        for path in sorted((conf / group).glob("*.yaml")):
            if not path.stem.endswith("_schema"):
                out.append(f"    {path.stem:<17} {_choice_line(path)}")
    out += ["", "Any key is one override away (foo.bar=value): seed, observability, evolution.*, evaluation.*, policy.*, ...",
            "plasticrl --help <overrides> shows the composed config with Hydra's help.",
            helpcfg["footer"].rstrip()]
    return "\n".join(out) + "\n"


if _EARLY and sys.argv[1:] in (["--help"], ["-h"]):  # the console script's bare --help: seconds sooner without Hydra
    sys.stdout.write(quick_help(Path(__file__).resolve().parent / "conf"))
    sys.exit(0)

import hydra  # noqa: E402
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from plasticrl.config import CONF_DIR, GROUPS, SPECIALISING, options
from plasticrl.errors import EXIT_UNAVAILABLE, EXIT_WRITE, ClusterLost, ConfigError, WriteError
from plasticrl.runtime.faults import Interrupted, interruptible
from plasticrl.runtime.lock import check_free


def say(message: str) -> None:
    """Print ``plasticrl: error: <message>`` on a line of its own (after any unfinished progress line)."""
    from plasticrl.runtime.progress import end_line

    end_line()
    print(f"plasticrl: error: {message}", file=sys.stderr, flush=True)


def exit_now(status: int) -> "NoReturn":  # noqa: F821
    """Exit with ``status`` at once, once output and logs are flushed: everything the run keeps is on disk
    already (atomic renames), and the interpreter's own teardown (collecting numba's and Hydra's objects) can
    take minutes on a loaded machine; a lost Ray head would make Ray's exit handlers wait on it, too."""
    import logging

    sys.stdout.flush()
    sys.stderr.flush()
    logging.shutdown()
    os._exit(status)


def fail(message: str) -> "NoReturn":  # noqa: F821
    say(message)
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


#: The job :func:`precheck` prepared for a single run, keyed by :func:`config_key` of its config: Hydra's task
#: function composes the config again and takes this job when the two are equal, so the config is validated once.
PREPARED: dict = {}


def config_key(cfg: DictConfig) -> str | None:
    """The resolved config as YAML (None where it does not resolve: no job is reused then)."""
    from omegaconf import OmegaConf

    try:
        return OmegaConf.to_yaml(cfg, resolve=True)
    except Exception:
        return None


def precheck(argv: list[str]) -> None:
    """Check the command line before Hydra creates any directory.

    Group choices must name a config of that group; then the whole config of every job is composed
    and validated (prepared, not run): the one job, or every job of a ``-m`` sweep before any is
    launched. So every bad setting fails here, on one line, and nothing is written.
    """
    overrides, config_dir, multirun, info = split_argv(argv)
    if config_dir:
        from plasticrl.kernels.envs.family import add_search_dir

        add_search_dir(config_dir)  # task family modules beside the user's configs (plasticrl.kernels.envs.family)
    for o in overrides:
        key, _, value = o.partition("=")
        key = key.lstrip("+~")
        if key in GROUPS + SPECIALISING:
            allowed = options(key, config_dir)
            for v in value.split(","):
                if v and v not in allowed:
                    fail(f"{key}: unknown choice {v!r}; allowed: {', '.join(allowed)}")
    if info:
        return
    from plasticrl.jobs.experiment import prepare

    hydra_overrides = [o for o in overrides if o.startswith(("hydra.", "hydra/"))]
    plain = [o for o in overrides if not o.startswith(("hydra.", "hydra/"))]
    composed = {}
    if not multirun:  # one composition serves the one job, unless the config itself sweeps (+experiment=study)
        try:
            composed[0] = compose_with_dir(plain, hydra_overrides, config_dir, False)
            multirun = composed[0][2]
        except Exception as err:
            first = err
            multirun = None  # a sweep's values ("a,b") compose only job by job: the config may sweep
    if multirun or multirun is None:
        try:
            jobs, config_multirun = sweep_jobs(overrides, config_dir)
        except Exception as err:  # Hydra's override and composition errors are multi-line
            fail(hydra_error(first if multirun is None else err, overrides))
        if multirun is None and not config_multirun:
            fail(hydra_error(first, overrides))
        multirun, composed = True, {}
    else:
        jobs = [plain]
    dirs: dict[Path, list[str]] = {}
    for i, job in enumerate(jobs):
        where = f"sweep job {' '.join(job)}: " if multirun else ""
        try:
            cfg, run_dir, _ = composed.get(i) or compose_with_dir(job, hydra_overrides, config_dir, multirun)
        except Exception as err:
            fail(where + hydra_error(err, job + hydra_overrides))
        if run_dir in dirs:
            fail(f"hydra.sweep.subdir: sweep jobs {' '.join(dirs[run_dir])} and {' '.join(job)} would both write {run_dir}; "
                 f"give every job its own directory (a subdir naming each swept key)")
        dirs[run_dir] = job
        node_not_value(job, cfg, hydra_overrides, config_dir, where)
        try:
            key = None if multirun else config_key(cfg)  # before prepare resolves the config in place
            prepared = prepare(cfg)
            if key is not None:  # the one job runs in this process: Hydra's task function takes it (_app)
                PREPARED[key] = prepared
            check_free(run_dir)
            check_writable(run_dir)
        except ConfigError as err:
            fail(where + str(err))


def _choices_only(job: list[str]) -> tuple[str, ...]:
    """The overrides of ``job`` that may change the config's shape: group choices, additions, deletions."""
    def shaping(o: str) -> bool:
        key = o.partition("=")[0]
        group = "/" in key or "@" in key or key.lstrip("+~") in GROUPS + SPECIALISING
        return group or o.startswith("~") or (o.startswith("+") and not o.startswith("++"))  # ++k=v sets k as k=v does
    return tuple(o for o in job if shaping(o))


def node_not_value(job: list[str], cfg, hydra_overrides: list[str], config_dir: str | None, where: str) -> None:
    """Fail when a plain ``key=value`` of ``job`` replaced a node of keys (``policy=-1``,
    ``task.physics=5``) by a value: the job's config would lack every key of that node."""
    from omegaconf import OmegaConf

    choices = _choices_only(job)
    plain = [o for o in job if o not in choices and "=" in o]
    if not plain:
        return
    shape = _shape(choices, tuple(hydra_overrides), config_dir)
    if shape is None:
        return
    for o in plain:
        key = o.partition("=")[0].lstrip("+")
        node = OmegaConf.select(shape, key, default=None, throw_on_missing=False)
        if isinstance(node, DictConfig) and not isinstance(OmegaConf.select(cfg, key, default=None), DictConfig):
            fail(f"{where}{key}: a node of keys ({', '.join(map(str, node.keys()))}), not a value; "
                 f"set one of them: {key}.<key>=<value>")


_SHAPES: dict = {}


def _shape(choices: tuple[str, ...], hydra_overrides: tuple[str, ...], config_dir: str | None):
    """The config composed from the group choices alone (its nodes are what plain overrides may set); None
    where that does not compose."""
    key = (choices, hydra_overrides, config_dir)
    if key not in _SHAPES:
        _SHAPES[key] = None
        for job in (list(choices), [c for c in choices if not c.startswith("~")]):  # a deletion may need a key the job adds
            try:
                _SHAPES[key] = compose_with_dir(job, list(hydra_overrides), config_dir, False)[0]
                break
            except Exception:  # the job itself composed; only the nodes it sets are looked up here
                continue
    return _SHAPES[key]


def hydra_error(err: Exception, overrides: list[str]) -> str:
    """One line ``<key>: <Hydra's words>`` for a Hydra or OmegaConf error about ``overrides``; the key is
    the error's own, else the override its message quotes, else the first override that does not parse."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    lines = [" ".join(line.split()) for line in str(err).strip().splitlines()]
    lines = [line for line in lines if line and not line.startswith(("See https://hydra.cc", "^", "full_key:", "object_type=",
                                                                     "reference_type="))]
    text = " ".join(line if line[-1] in ".:" or i == len(lines) - 1 else line + ";" for i, line in enumerate(lines))
    text = text or type(err).__name__
    names = [(o, o.partition("=")[0].lstrip("+~")) for o in overrides]
    key = next((k for o, k in names if k and (f"'{k}'" in text or o in text or re.search(rf"(^|\s){re.escape(k)}\b", text))), None)
    key = key or next((k for o, k in names if k and "=" in o and f"'{o.partition('=')[2]}'" in text), None)  # a value it quotes
    key = key or getattr(err, "full_key", None) or getattr(err.__cause__, "full_key", None)
    if key and key.startswith("hydra.") and not any(k.startswith("hydra") for _, k in names):
        key = next((k for o, k in names if "${" in o), key)  # a bad interpolation in a value lands in Hydra's own keys
    if text.startswith(f"Could not override '{key}'."):
        text = f"no such key{_keys_beside(key, overrides)}; to add it, write +{key}=..."
    if not key:
        parser = OverridesParser.create()
        for o, k in names:
            try:
                parser.parse_overrides([o])
            except Exception:
                key = k or o
                text += " (the override grammar: https://hydra.cc/docs/advanced/override_grammar/basic)"
                break
    return f"{key or 'command line'}: {text}"


def _keys_beside(key: str, overrides: list[str]) -> str:
    """``; the keys of <parent>: a, b, c`` in the config the group choices of ``overrides`` compose."""
    from omegaconf import DictConfig, OmegaConf

    from plasticrl.config import compose

    parent = key.rpartition(".")[0]
    try:
        node = OmegaConf.select(compose([o for o in overrides if "=" in o and "." not in o.partition("=")[0]]), parent) \
            if parent else None
    except Exception:
        return ""
    return f"; the keys of {parent}: {', '.join(map(str, node))}" if isinstance(node, DictConfig) else ""


def check_writable(run_dir: Path) -> None:
    """Refuse a run directory on a read-only or full disk before Hydra writes its first file there."""
    import os

    d = run_dir
    while not d.exists() and d != d.parent:
        d = d.parent
    if not os.access(d, os.W_OK):
        raise ConfigError("hydra.run.dir", f"{run_dir} is not writable ({d} refuses writes); choose another run directory")
    st = os.statvfs(d)
    if st.f_bavail == 0:
        raise ConfigError("hydra.run.dir", f"{run_dir}: the disk holding {d} is full; free space or choose another run directory")


def compose_with_dir(job: list[str], hydra_overrides: list[str], config_dir: str | None, multirun: bool):
    """A job's composed config (as :func:`plasticrl.config.compose` gives it), the directory Hydra will
    run it in (``hydra.run.dir``, or ``hydra.sweep.dir``/``hydra.sweep.subdir`` under ``-m``) and whether
    the config asks for ``hydra.mode=MULTIRUN``."""
    from hydra import compose as hydra_compose, initialize_config_dir
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import open_dict

    search = [f"hydra.searchpath=[file://{Path(config_dir).resolve()}]"] if config_dir else []
    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        cfg = hydra_compose("config", overrides=job + hydra_overrides + search, return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)
    h = cfg.hydra
    run_dir = Path(str(h.sweep.dir), str(h.sweep.subdir)) if multirun else Path(str(h.run.dir))
    sweeps = str(h.mode) in ("MULTIRUN", "RunMode.MULTIRUN")
    if multirun:  # where this command's sweep writes, for a signal that arrives while workers run its jobs
        RUNNING["sweep"] = Path(str(h.sweep.dir)).resolve()
    with open_dict(cfg):
        del cfg["hydra"]
    return cfg, run_dir.resolve(), sweeps


FAILED = "FAILED.txt"  # a sweep job that failed while running leaves its one-line error here
INTERRUPTED = "INTERRUPTED.txt"  # a sweep job stopped by SIGTERM / SIGINT leaves the signal's name here

#: The last job started in this process (``last``: its directory) and the sweep's root under ``-m`` (``root``);
#: ``sweep``: the sweep's root as the command line composed it (its jobs may run in other processes).
RUNNING: dict = {}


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

    from plasticrl.api import run_config

    hc = HydraConfig.get()
    from plasticrl.kernels.envs.family import add_search_dir

    for entry in hc.searchpath:  # --config-dir: also where a launcher's fresh process finds the task families
        if str(entry).startswith("file://"):
            add_search_dir(str(entry)[len("file://"):])
    out = Path(hc.runtime.output_dir)
    multirun = hc.mode == RunMode.MULTIRUN
    RUNNING.update(last=out, root=Path(hc.sweep.dir) if multirun else None)
    for marker in (FAILED, INTERRUPTED):
        (out / marker).unlink(missing_ok=True)
    try:
        # validates everything before writing anything, unless precheck prepared this very config
        result = run_config(cfg, out, PREPARED.pop(config_key(cfg), None) if PREPARED else None)
    except Interrupted as sig:
        if multirun:
            try:
                (out / INTERRUPTED).write_text(sig.name + "\n")
            except OSError:  # a full disk loses the mark (and main's list then counts the job as finished)
                pass
        raise
    except ClusterLost as err:  # the sweep cannot go on either; Ray's exit handlers would wait on the lost head
        say(str(err))
        exit_now(EXIT_UNAVAILABLE)
    except (ConfigError, OSError) as err:  # a bad setting or file found while running; a refused write
        status = EXIT_WRITE if isinstance(err, OSError) else 2
        message = str(err) if isinstance(err, ConfigError | WriteError) else \
            f"{err.filename or out}: {err.strerror or type(err).__name__}"
        if not multirun:
            say(message)
            sys.exit(status)
        try:
            (out / FAILED).write_text(message + "\n")  # the sweep goes on; SweepSummary lists it
        except OSError:
            pass
        say(message)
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


def interrupted_lines(sig: Interrupted, argv: list[str]) -> list[str]:
    """What an interrupted command says: where its work is kept and the command that resumes it; under
    ``-m`` also the sweep's jobs that finished (those with neither a FAILED nor an INTERRUPTED mark)."""
    command = shlex.join(["plasticrl", *argv])
    out, root = RUNNING.get("last"), RUNNING.get("root")
    if out is None:
        sweep = RUNNING.get("sweep")
        started = sorted(p.parent.parent for p in Path(sweep).rglob(".hydra/overrides.yaml")) if sweep else []
        if not started:
            return [f"plasticrl: interrupted by {sig.name} before any job ran; nothing was written; run again: {command}"]
        # a launcher's worker processes ran the jobs (hydra/launcher=local): this process cannot tell which finished
        return [f"plasticrl: interrupted by {sig.name}; the sweep's jobs ran in the launcher's worker processes: "
                f"{len(started)} job folder(s) in {sweep} (this run's and any earlier run's), each keeping its checkpoint and the tables it finished; "
                f"the rerun skips what finished and resumes the rest: {command}"]
    head = f"plasticrl: interrupted by {sig.name}; the generation or test chunk in progress was dropped, "
    kept = f"everything finished is kept in {out}" + (" (checkpoint.npz: the last finished generation)"
                                                     if (Path(out) / "checkpoint.npz").exists() else "")
    if root is None:
        return [head + f"{kept}; resume with: {command}"]
    jobs = sorted(p.parent.parent for p in Path(root).rglob(".hydra/overrides.yaml"))
    done, busy = [], []
    for j in jobs:
        if (j / FAILED).exists() or (j / INTERRUPTED).exists():
            continue
        try:
            check_free(j)
            done.append(j)
        except ConfigError:  # another process (another command on the same sweep folder) runs it now
            busy.append(j)
    lines = [head + f"the sweep launched no further job; {len(done)} job(s) of {root} finished; resume with: {command}"]
    return lines + [f"  finished: {j.relative_to(root)}" for j in done] + \
        [f"  running in another process: {j.relative_to(root)}" for j in busy]


def main() -> None:
    argv = sys.argv[1:]
    SweepSummary.failed = 0  # this command's sweep only (main may be called again in one process)
    RUNNING.clear()
    PREPARED.clear()
    with interruptible():
        try:
            precheck(argv)
            _app()
        except Interrupted as sig:
            from plasticrl.runtime.progress import end_line

            end_line()
            print("\n".join(interrupted_lines(sig, argv)), file=sys.stderr)
            exit_now(sig.status)
        finally:
            RUNNING.clear()
            PREPARED.clear()
    if SweepSummary.failed:
        sys.exit(1)


for _sig, _old in _EARLY.items():  # main() installs its own (faults.interruptible)
    signal.signal(_sig, _old)

if __name__ == "__main__":
    main()
