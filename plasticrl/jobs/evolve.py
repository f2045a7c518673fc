"""``agent=evolve``, the paper's protocol (Sections 3.3-3.5): evolve rules, then test the best of
generation 0 and the best found.

Training: ``evolution.trials`` independent evolutionary trials of ``evolution.generations`` generations
each. **Fitness is maximised**: it is the mean return over the last ``task.fitness.last`` episodes of
``task.fitness.trials`` RL trials of ``task.fitness.episodes`` episodes (Section 3.5), or with
``task.fitness.mode=expected`` its exact expectation over the tie-break branches (then
``task.fitness.trials`` is only the sample size for the probability mass past
``task.fitness.max_branches`` enumerated branches). ``evolution.parquet``'s ``branches_mean`` is the
mean number of distinct branches per evaluated rule in the generation (among its fitness trials, or
enumerated), ``branches_capped`` the evaluations whose branch tree was cut. A whole
population is evaluated in one call of the population kernel (all cores), or split over a Ray cluster
(``evaluation.backend=ray``) with identical results.

Early stop: ``evolution.target`` (default the task's best possible return, ``task.max_return``: cart pole's cap;
null elsewhere) ends an evolutionary trial in the generation whose evaluations first reach it, since nothing can
beat it. The rest of that generation simulates nothing (its remaining candidates get ``-inf``, so the hall of fame
keeps the best of the batch that first reached the target: with the target at the maximum, the first rule there),
and the trial's remaining generations are rows with ``at_target`` true, ``evaluations`` 0, ``mean``/``worst``
NaN (no population was evaluated) and ``best``/``best_ever`` flat at the fitness reached.

Selection for testing: the best rule of generation 0 over all trials (``rule_gen0``) and the best rule
found by any trial (``rule_final``: each trial's hall of fame, i.e. its best-ever rule; with CoSyNe's
permutation the best row of the last generation need not be the best found).

Validated selection (``evolution.select=validated``, docs/semantics.md "The final rule's selection"): each
evolutionary trial keeps its ``evolution.validation.candidates`` best distinct rules by training fitness (a rule
evaluated again keeps its best fitness and that generation). When the trial ends they are re-run on
``validation.trials`` fresh trials of ``validation.episodes`` episodes, scored on the last ``validation.last``
(by default the test's horizon), from a seed stream disjoint from training's and the test's, every candidate on
the same streams; or, with ``validation.mode=expected``, by the exact expectation over the tie-break branches.
The best validated mean over all trials is ``rule_final`` (its ``evolutionary_trial`` and ``generation`` in
``rule_final.json``); ``validation.parquet`` has one row per candidate, ``chosen`` true for exactly one.

Resume: after every generation the optimiser state, the table rows so far and the counters are written
atomically to ``checkpoint.npz`` (JSON and plain arrays, :func:`plasticrl.runtime.io.save_checkpoint`);
rerunning the same command in the same run directory continues from there and ends with the same
tables (``wall_s`` aside) as an uninterrupted run. A checkpoint of other training settings, or a file
that is not our checkpoint, is refused with a one-line error and never executed.
"""

import os
import shutil
import socket
import time
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from plasticrl.config import config_int, setting
from plasticrl.kernels.envs import Task
from plasticrl.errors import ClusterLost, ConfigError, require
from plasticrl.runtime.io import load_checkpoint, read_table, save_checkpoint, save_rule, with_run, write_parquet
from plasticrl.optim import CMAES, CMACoSyNe, CoSyNe, OpenAIES
from plasticrl.optim.settings import CoSyNeSettings
from plasticrl.runtime.progress import Progress
from plasticrl.kernels.rng import stream_seed
from plasticrl.engine.branches import expected_returns
from plasticrl.engine.simulate import Simulator
from plasticrl.jobs.common import (Job, Result, genome_size, make_simulator, rule_settings, run_test_phase, summary_line,
                                   test_spec)
from plasticrl.jobs.identity import config_hash, task_fingerprint
from plasticrl.kernels.envs.family import outside_module

OPTIMIZERS = {"cosyne": CoSyNe, "cma_cosyne": CMACoSyNe, "cmaes": CMAES, "openai_es": OpenAIES}
CHECKPOINT = "checkpoint.npz"


#: What the evolution loop reads of an optimiser (``plasticrl/optim/__init__.py``; examples/optimizers/ is one).
PROTOCOL = ("run_generation", "state_dict", "load_state_dict", "generation", "best_f", "best_x")


def make_optimizer(ocfg: DictConfig, n_weights: int, rng: np.random.Generator):
    """The optimiser ``cfg.optimizer`` names: a built-in one (:data:`OPTIMIZERS`), or the class ``Optimizer`` of
    the module ``optimizer.module`` (a user's, found as a task family is), given every other key as a keyword.
    Bad values raise ConfigError naming the key."""
    settings = {k: v for k, v in OmegaConf.to_container(ocfg, resolve=True).items() if k not in ("name", "module")}
    module = ocfg.get("module")
    if module is None:
        name = ocfg.name
        require(name in OPTIMIZERS, "optimizer.name", f"must be one of {list(OPTIMIZERS)} or name a module in "
                                                      f"optimizer.module, got {name!r}")
        return OPTIMIZERS[name](n_weights, rng, **settings)
    cls = getattr(outside_module(module, "optimizer.module", "optimizer", tuple(OPTIMIZERS)), "Optimizer", None)
    require(isinstance(cls, type), "optimizer.module", f"module {module!r} has no class Optimizer")
    try:
        opt = cls(n_weights, rng, **settings)
    except TypeError as err:  # a key the class does not take
        raise ConfigError("optimizer", f"{module}.Optimizer: {err}") from None
    missing = [a for a in PROTOCOL if not hasattr(opt, a)]
    require(not missing, "optimizer.module", f"{module}.Optimizer lacks {', '.join(missing)} (the optimiser protocol: "
                                             f"{', '.join(PROTOCOL)})")
    return opt


class LocalBackend:
    """Evaluate a population in one call of the population kernel (numba ``prange`` over all cores).

    ``__call__`` returns the returns ``[P, T, E]`` and each rule's number of distinct tie-break
    branches; ``expected`` the exact expectation over the branches (:mod:`plasticrl.engine.branches`).
    """

    def __init__(self, sim: Simulator):
        self.sim = sim

    def __call__(self, X, n_trials, n_episodes, seed):
        ro = self.sim.run(X, n_trials, n_episodes, seed)
        return ro.returns, ro.branches

    def expected(self, X, n_episodes, seed, max_branches, fallback_trials):
        return _expected_chunk(self.sim, X, n_episodes, seed, 0, max_branches, fallback_trials)


def _expected_chunk(sim, X, n_episodes, seed, first_rule, max_branches, fallback_trials):
    ex = expected_returns(sim.run_jobs, sim.max_ties, X, n_episodes, seed, first_rule=first_rule, max_branches=max_branches,
                          fallback_trials=fallback_trials)
    return ex.returns, ex.branches, ex.capped


class RayBackend:
    """Evaluate a population on Ray: chunks of rules as tasks, numbered so results equal the local ones.

    A chunk whose worker process dies is run again (``max_retries``): a chunk's numbers depend only on
    its rules and stream numbers, so the retried generation equals the local backend's. Chunks that still
    fail after the retries, and a ``ray.init`` that raises, are a one-line error (:class:`ConfigError` of
    ``ray.address``). A lost head: while a generation runs, the head's GCS port is probed every second;
    after ``HEAD_GRACE`` seconds of refused connections the generation is dropped with
    :class:`ClusterLost` (one line, exit 69), well before Ray's client would end the process itself
    (after 60 s, exit 1, with its own log lines). The checkpoint keeps the last finished generation.
    """

    RETRIES = 3
    HEAD_GRACE = 5.0  # seconds of a refused head port before the cluster counts as lost

    def __init__(self, sim: Simulator, address, chunks):
        try:
            import ray
        except ImportError:
            raise ConfigError("evaluation.backend", "'ray' needs the ray package: pip install 'plasticrl[ray]'") from None
        self.ray, self.address = ray, address
        if not ray.is_initialized():
            # the driver's own C++ log lines (e.g. 'Failed to push error to driver' once the head is gone) would
            # break the one-line errors; errors reach us as exceptions. RAY_BACKEND_LOG_LEVEL=error shows them again.
            os.environ.setdefault("RAY_BACKEND_LOG_LEVEL", "fatal")
            check_address(address)
            try:
                ray.init(address=address, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
            except Exception as err:  # no cluster there, or not a Ray address
                raise ConfigError("ray.address", f"cannot join a Ray cluster at {address!r} ({type(err).__name__}); start one "
                                                 f"(ray start --head) or set ray.address=null for a local one") from None
        host, _, port = str(ray.get_runtime_context().gcs_address).rpartition(":")
        self.head = (host, int(port))
        self.chunks = int(chunks or max(1, int(ray.cluster_resources().get("CPU", 1))))
        self.sim_ref = ray.put(sim)
        self.remote = ray.remote(max_retries=self.RETRIES)(_ray_chunk)
        self.remote_expected = ray.remote(max_retries=self.RETRIES)(_expected_chunk)

    def _bounds(self, n):
        b = np.linspace(0, n, min(self.chunks, n) + 1).astype(int)
        return [(int(x), int(y)) for x, y in zip(b[:-1], b[1:]) if y > x]


    def _get(self, refs):
        lost_since, pending = None, list(refs)
        try:
            while pending:
                _, pending = self.ray.wait(pending, num_returns=len(pending), timeout=1.0)
                if not pending:
                    break
                if _answers(self.head):
                    lost_since = None
                    continue
                lost_since = lost_since or time.monotonic()
                if time.monotonic() - lost_since >= self.HEAD_GRACE:
                    raise ClusterLost("ray.address", f"lost the Ray cluster's head at {self.head[0]}:{self.head[1]} mid-generation; "
                                                     f"the checkpoint keeps the last finished generation: start the cluster "
                                                     f"again and rerun the same command to resume")
            return self.ray.get(refs)
        except self.ray.exceptions.RayError as err:  # workers lost past the retries, a lost node
            raise ConfigError("ray.address", f"the Ray cluster at {self.address!r} failed mid-generation ({type(err).__name__}); "
                                             f"the checkpoint keeps the last finished generation: rerun to resume") from None

    def __call__(self, X, n_trials, n_episodes, seed):
        parts = self._get([self.remote.remote(self.sim_ref, X[a:b], n_trials, n_episodes, seed, a) for a, b in self._bounds(X.shape[0])])
        return np.concatenate([p[0] for p in parts], axis=0), np.concatenate([p[1] for p in parts])

    def expected(self, X, n_episodes, seed, max_branches, fallback_trials):
        parts = self._get([self.remote_expected.remote(self.sim_ref, X[a:b], n_episodes, seed, a, max_branches, fallback_trials)
                           for a, b in self._bounds(X.shape[0])])
        return tuple(np.concatenate([p[f] for p in parts], axis=0) for f in range(3))


def check_address(address) -> None:
    """Refuse a ``host:port`` where nothing listens (checked at the precheck, before anything is written): Ray's
    client would retry it for ever, deaf to SIGTERM. ``null`` and ``auto`` are Ray's to resolve."""
    host, _, port = str(address or "").removeprefix("ray://").rpartition(":")
    if host and port.isdigit() and not _answers((host, int(port))):
        raise ConfigError("ray.address", f"nothing answers at {address!r}; start a cluster there (ray start --head "
                                         f"--port={port}) or set ray.address=null for a local one")


def _answers(where: tuple[str, int]) -> bool:
    """Whether a TCP connection to ``(host, port)`` opens within a second (a Ray head's GCS port)."""
    try:
        with socket.create_connection(where, timeout=1.0):
            return True
    except OSError:
        return False


def _ray_chunk(sim, X, n_trials, n_episodes, seed, first_rule):
    ro = sim.run(X, n_trials, n_episodes, seed, first_rule=first_rule)
    return ro.returns, ro.branches


def make_backend(cfg: DictConfig, sim: Simulator):
    backend = cfg.evaluation.backend
    require(backend in ("local", "ray"), "evaluation.backend", f"must be 'local' or 'ray', got {backend!r}")
    if backend == "local":
        return LocalBackend(sim)
    return RayBackend(sim, cfg.ray.address, cfg.ray.chunks)


FITNESS_MODES = ("sampled", "expected")  # the first is the paper's (Section 3.5), taken where a task config omits the key
SELECT = ("best_ever", "validated")
#: the validation's seed stream under ``seed``: apart from training's (``1_000_003 + trial``) and the test's (``seed``)
VALIDATION_STREAM = 3_000_017


class Candidates:
    """The ``k`` best distinct rules by training fitness seen so far in one evolutionary trial: ``(f, x, generation)``,
    best first; a rule seen again keeps its best fitness (and the generation of it)."""

    def __init__(self, k: int, held: list | None = None):
        self.k = k
        self.held = [(float(f), np.asarray(x, dtype=np.float64), int(g)) for f, x, g in (held or [])]

    def offer(self, X: np.ndarray, f: np.ndarray, generation: int) -> None:
        best = {x.tobytes(): (fx, x, g) for fx, x, g in self.held}
        for i in np.argsort(-f, kind="stable")[: self.k]:
            if not np.isfinite(f[i]):
                continue
            x = np.array(X[i], dtype=np.float64)
            key = x.tobytes()
            if key not in best or f[i] > best[key][0]:
                best[key] = (float(f[i]), x, int(generation))
        order = sorted(best.values(), key=lambda t: -t[0])  # stable: equal fitness keeps the first seen
        self.held = order[: self.k]


def validate_candidates(sim, cands: list, vspec: dict, seed: int, max_branches: int) -> list[dict]:
    """Re-run each candidate ``(f, x, generation)``: the mean, median and min over ``vspec['trials']`` trials of
    the mean return over the last ``vspec['last']`` of ``vspec['episodes']`` episodes (``mode=expected``: the exact
    expectation, one value). Every candidate draws the same streams (rule number 0, trials 0 ..)."""
    vseed = int(stream_seed(np.uint64(seed), VALIDATION_STREAM, 0))
    out = []
    for f, x, g in cands:
        X = np.ascontiguousarray(np.asarray(x, dtype=np.float64)[None, :])
        if vspec["mode"] == "expected":
            R, _, _ = _expected_chunk(sim, X, vspec["episodes"], vseed, 0, max_branches, vspec["trials"])
            scores = R[0, -vspec["last"]:].mean(keepdims=True)
        else:
            scores = sim.run(X, vspec["trials"], vspec["episodes"], vseed).returns[0, :, -vspec["last"]:].mean(axis=1)
        out.append(dict(generation=int(g), fitness=float(f), val_mean=float(np.mean(scores)),
                        val_median=float(np.median(scores)), val_min=float(np.min(scores))))
    return out


class Fitness:
    """Section 3.5's fitness of a batch of rules; every call draws fresh, numbered random streams.

    ``mode="sampled"`` (the paper's): the mean return over the last ``last`` episodes of ``trials``
    independent RL trials. ``mode="expected"``: its exact expectation over the tie-break branches
    (enumerated up to ``max_branches`` leaves; past that the rest of the probability mass is estimated
    from ``trials`` sampled trials, counted in :attr:`capped`). :attr:`branches` / :attr:`rules` sum the
    distinct branches per evaluated rule since the last :meth:`take_counts`.
    """

    def __init__(self, evaluate, trials: int, episodes: int, last: int, seed: int, trial: int, mode: str = "sampled",
                 max_branches: int = 64, target: float | None = None):
        self.evaluate, self.trials, self.episodes, self.last = evaluate, trials, episodes, last
        self.seed, self.trial, self.mode, self.max_branches = seed, trial, mode, max_branches
        self.target = target
        self.candidates: Candidates | None = None  # evolution.select=validated: each call's best rules offered to it
        self.generation = 0
        self.calls = 0
        self.kernel_s = 0.0
        self.branches = self.rules = self.capped = 0
        self.evaluated = 0  # rules actually simulated (the calls after the target was reached simulate none)
        self.at_target = False  # a rule evaluated so far reached ``target``: nothing can beat it

    def __call__(self, X: np.ndarray) -> np.ndarray:
        if self.at_target:  # the rest of the generation in progress: nothing can beat the target, simulate nothing
            return np.full(len(X), -np.inf)
        seed = int(stream_seed(np.uint64(self.seed), 1_000_003 + self.trial, self.calls))
        self.calls += 1
        t0 = time.perf_counter()
        X = np.ascontiguousarray(X, dtype=np.float64)
        if self.mode == "expected":
            R, branches, capped = self.evaluate.expected(X, self.episodes, seed, self.max_branches, self.trials)
            self.capped += int(np.sum(capped))
            f = R[:, -self.last:].mean(axis=1)
        else:
            R, branches = self.evaluate(X, self.trials, self.episodes, seed)
            f = R[:, :, -self.last:].mean(axis=(1, 2))
        self.kernel_s += time.perf_counter() - t0
        self.evaluated += len(X)
        if self.candidates is not None:
            self.candidates.offer(X, f, self.generation)
        if self.target is not None and np.max(f) >= self.target:
            self.at_target = True
        if branches is not None:
            self.branches += int(np.sum(branches))
            self.rules += int(len(branches))
        return f

    def take_counts(self) -> tuple[float, int]:
        """``(mean distinct branches per evaluated rule, capped evaluations)`` since the last call."""
        out = (self.branches / self.rules if self.rules else float("nan"), self.capped)
        self.branches = self.rules = self.capped = 0
        return out


def _flat_rows(trial: int, generations, best: float) -> list[dict]:
    """The rows of a trial's generations after it reached the target: no population, no evaluations, the
    best fitness flat at what was reached (``at_target`` true)."""
    nan = float("nan")
    return [dict(trial=trial, generation=g, best=best, mean=nan, worst=nan, best_ever=best, evaluations=0, wall_s=0.0,
                 branches_mean=nan, branches_capped=0, at_target=True) for g in generations]


def target_line(evo: pd.DataFrame, target: float) -> str:
    """``training: 3/10 trials reached the target 100000 (at generations 0, 4, 85)`` from evolution.parquet."""
    hit = evo[evo["at_target"]].groupby("trial")["generation"].min()
    n = evo["trial"].nunique()
    at = f" (at generation{'s' if len(hit) > 1 else ''} {', '.join(str(int(g)) for g in hit.sort_values())})" if len(hit) else ""
    return f"training: {len(hit)}/{n} trials reached the target {target:g}{at}"


_OTHER_TASK = "holds a checkpoint of training on another task (its physics, observation or actions differ from this run's)"


def resume_state(out: Path, chash: str, task_fp: str | None = None) -> dict:
    """The checkpoint state in ``out``, or a fresh one; refuses what is not ours or not this run's: other
    settings (``chash``) or, where the checkpoint records one, another task (``task_fp``,
    :func:`task_fingerprint`; checkpoints from before it resume as they did)."""
    fresh = {"hash": chash, "trial": 0, "opt": None, "calls": 0, "rows": [], "gen0": [], "best": []}
    if task_fp is not None:
        fresh["task"] = task_fp
    if (out / "checkpoint.pkl").exists():  # an old or foreign format: never read
        raise ConfigError("hydra.run.dir", f"{out} holds a checkpoint.pkl, which plasticrl never reads; choose another run directory")
    path = out / CHECKPOINT
    if not path.exists():
        return fresh
    state = load_checkpoint(path, "evolution")
    if not isinstance(state, dict) or state.get("hash") != chash:
        raise ConfigError("hydra.run.dir", f"{out} holds a checkpoint of a run with other settings; choose another run directory")
    if task_fp is not None:
        if state.setdefault("task", task_fp) != task_fp:
            raise ConfigError("hydra.run.dir", f"{out} {_OTHER_TASK}; choose another run directory")
    return state


def finished_run(out: Path, run: str, task_fp: str | None = None) -> Result | None:
    """The tables of a run that already finished in ``out`` with the same settings (its ``run`` id), or None.

    So rerunning a command, or a sweep such as ``make study``, skips what is done; a run whose test
    settings changed has another id and is tested again (training resumes from its finished checkpoint).
    Finished tables whose checkpoint records another task (``task_fp``) are refused, not taken.
    """
    paths = [out / "online.parquet", out / "evolution.parquet"]
    if not all(p.exists() for p in paths):
        return None
    if task_fp is not None and (out / CHECKPOINT).exists():
        try:
            recorded = load_checkpoint(out / CHECKPOINT, "evolution").get("task", task_fp)
        except ConfigError:  # a damaged checkpoint beside finished tables: the tables stand, as before
            recorded = task_fp
        if recorded != task_fp:
            raise ConfigError("hydra.run.dir", f"{out} {_OTHER_TASK}; choose another run directory")
    online, evo = (read_table(p) for p in paths)
    if "run" not in online or set(online["run"].astype(str)) != {run}:
        return None
    lines = [f"done earlier: {out} holds this run's tables (run {run}); delete online.parquet to test again"]
    return Result(out, lines, online=online, evolution=evo)


def prepare(cfg: DictConfig, task: Task) -> Job:
    """Validate the training settings and return the job that runs training and testing."""
    rule = rule_settings(cfg)
    spec = test_spec(cfg)
    n_evo = config_int(cfg, "evolution.trials")
    n_gen = config_int(cfg, "evolution.generations")
    f_trials = config_int(cfg, "task.fitness.trials")
    f_episodes = config_int(cfg, "task.fitness.episodes")
    f_last = config_int(cfg, "task.fitness.last")
    require(f_last <= f_episodes, "task.fitness.last", f"must be <= task.fitness.episodes ({f_episodes}), got {f_last}")
    # a task config of one's own without the key scores as the paper does (every packaged task YAML says so)
    f_mode = OmegaConf.select(cfg, "task.fitness.mode", default=None) or FITNESS_MODES[0]
    require(f_mode in FITNESS_MODES, "task.fitness.mode", f"must be one of {list(FITNESS_MODES)}, got {f_mode!r}")
    f_cap = config_int(cfg, "task.fitness.max_branches") if f_mode == "expected" else 64
    n_weights = genome_size(task, rule)  # the genome's length (abcd_synapse: 5 per synapse of this task)
    make_optimizer(cfg.optimizer, n_weights, np.random.default_rng(0))  # validates optimizer.*
    require(cfg.evaluation.backend in ("local", "ray"), "evaluation.backend", f"must be 'local' or 'ray', got {cfg.evaluation.backend!r}")
    if cfg.evaluation.backend == "ray":
        check_address(OmegaConf.select(cfg, "ray.address"))
    seed = int(cfg.seed)
    target = setting(cfg, "evolution.target")
    require(target is None or (isinstance(target, (int, float)) and not isinstance(target, bool) and np.isfinite(target)),
            "evolution.target", f"must be a finite number or null (never stop early), got {target!r}")
    select = setting(cfg, "evolution.select")
    require(select in SELECT, "evolution.select", f"must be one of {list(SELECT)}, got {select!r}")
    vspec = None
    if select == "validated":
        vspec = {k: config_int(cfg, f"evolution.validation.{k}") for k in ("candidates", "trials", "episodes", "last")}
        for k, v in vspec.items():
            require(v >= 1, f"evolution.validation.{k}", f"must be an integer >= 1, got {v}")
        vspec["last"] = min(vspec["last"], vspec["episodes"])  # as the test's evaluation.last
        vspec["mode"] = setting(cfg, "evolution.validation.mode")
        require(vspec["mode"] in FITNESS_MODES, "evolution.validation.mode", f"must be one of {list(FITNESS_MODES)}, got {vspec['mode']!r}")
        v_cap = config_int(cfg, "task.fitness.max_branches") if vspec["mode"] == "expected" else 64
    chash = config_hash(cfg)
    task_fp = task_fingerprint(task)

    def run(out: Path) -> Result:
        done = finished_run(out, spec.run, task_fp)
        if done is not None:
            return done
        sim = make_simulator(cfg, task, rule)
        backend = make_backend(cfg, sim)
        ckpt_path = out / CHECKPOINT
        state = resume_state(out, chash, task_fp)
        lines = []
        t_start, kernel_s = time.perf_counter(), 0.0
        total = n_evo * n_gen
        prog = Progress(f"evolving {cfg.optimizer.name} on {task.name}: generations", total, bool(cfg.evaluation.progress))
        while state["trial"] < n_evo:
            k = state["trial"]
            opt = make_optimizer(cfg.optimizer, n_weights, np.random.default_rng([seed, k]))
            if state["opt"] is not None:
                opt.load_state_dict(state["opt"])
            fit = Fitness(backend, f_trials, f_episodes, f_last, seed, k, f_mode, f_cap, target)
            fit.calls = state["calls"]
            if vspec is not None:
                fit.candidates = Candidates(vspec["candidates"], state.get("held"))
            while opt.generation < n_gen:
                t0 = time.perf_counter()
                e0 = fit.evaluated
                fit.generation = opt.generation
                f = opt.run_generation(fit)
                g = opt.generation - 1
                if g == 0:  # after one generation the hall of fame holds generation 0's best rule
                    state["gen0"].append((float(opt.best_f), opt.best_x.copy(), k))
                wall = time.perf_counter() - t0
                branches, capped = fit.take_counts()
                state["rows"].append(dict(trial=k, generation=g, best=float(np.max(f)), mean=float(np.mean(f)),
                                          worst=float(np.min(f)), best_ever=float(opt.best_f),
                                          evaluations=int(fit.evaluated - e0), wall_s=wall,
                                          branches_mean=branches, branches_capped=int(capped), at_target=fit.at_target))
                if fit.at_target:  # nothing can beat the target: the trial stops and its curve runs on flat
                    state["rows"].extend(_flat_rows(k, range(opt.generation, n_gen), float(opt.best_f)))
                    prog.update((k + 1) * n_gen, f"trial {k + 1}/{n_evo}  reached the target {target:g} at generation {g}")
                    break
                state["opt"], state["calls"] = opt.state_dict(), fit.calls
                if vspec is not None:
                    state["held"] = [list(c) for c in fit.candidates.held]
                save_checkpoint(ckpt_path, state, "evolution")
                done = k * n_gen + opt.generation
                prog.update(done, f"trial {k + 1}/{n_evo}  best {np.max(f):9.2f}  ever {opt.best_f:9.2f}  "
                                  f"{(fit.evaluated - e0) / max(wall, 1e-9):8.0f} evals/s")
            kernel_s += fit.kernel_s
            if vspec is not None:  # re-run this trial's candidates on fresh trials; kept with the trial
                t_v = time.perf_counter()
                rows = validate_candidates(sim, fit.candidates.held, vspec, seed, v_cap)
                wall_v = time.perf_counter() - t_v
                for r, (_, x, _) in zip(rows, fit.candidates.held):
                    state.setdefault("validated", []).append(dict(trial=k, **r, evaluations=vspec["trials"],
                                                                  wall_s=wall_v / max(len(rows), 1)))
                    state.setdefault("validated_x", []).append(x.copy())
                state["held"] = []
                prog.update((k + 1) * n_gen, f"trial {k + 1}/{n_evo}  validated {len(rows)} candidates in {wall_v:.1f} s")
            state["best"].append((float(opt.best_f), opt.best_x.copy(), k))
            state["trial"], state["opt"], state["calls"] = k + 1, None, 0
            save_checkpoint(ckpt_path, state, "evolution")

        evo = pd.DataFrame(state["rows"])
        if "at_target" not in evo:  # a checkpoint written before the column existed
            evo["at_target"] = False
        evo["at_target"] = evo["at_target"].fillna(False).astype(bool)
        if target is not None:
            lines.append(target_line(evo, target))
        evo.insert(0, "task", pd.Categorical([task.name] * len(evo)))
        evo = with_run(evo, seed, spec.run)
        write_parquet(evo, out / "evolution.parquet")
        f0, x0, k0 = max(state["gen0"], key=lambda t: t[0])
        fF, xF, kF = max(state["best"], key=lambda t: t[0])
        meta = dict(task=task.name, optimizer=str(cfg.optimizer.name), seed=seed)
        scheme = OmegaConf.select(cfg, "optimizer.scheme", default=CoSyNeSettings.scheme)  # CMA-ES, OpenAI-ES: none
        if scheme != CoSyNeSettings.scheme:  # rule files of the default scheme stay as they were
            meta["scheme"] = str(scheme)
        save_rule(out / "rule_gen0.json", x0, rule.form, rule.window, fitness=f0, evolutionary_trial=k0, generation=0,
                  n_synapses=task.n_synapses, **meta)
        final_meta = dict(generation=n_gen - 1)
        if vspec is not None:
            val = pd.DataFrame(state["validated"])
            pick = int(np.argmax(val["val_mean"].to_numpy()))  # the first of equal means: trial order, then fitness
            val["chosen"] = np.arange(len(val)) == pick
            c = val.iloc[pick]
            fF, xF, kF = float(c["fitness"]), np.asarray(state["validated_x"][pick]), int(c["trial"])
            final_meta = dict(generation=int(c["generation"]), selection="validated", validation_mean=float(c["val_mean"]),
                              validation=dict(vspec))
            val.insert(0, "task", pd.Categorical([task.name] * len(val)))
            write_parquet(with_run(val, seed, spec.run), out / "validation.parquet")
            lines.append(f"validation: {len(val)} candidates x {vspec['trials']} trials x {vspec['episodes']} episodes "
                         f"(last {vspec['last']}, {vspec['mode']}) in {val['wall_s'].sum():.1f} s; chosen: trial {kF} "
                         f"generation {final_meta['generation']}, training {fF:.2f}, validation mean {c['val_mean']:.2f}")
        save_rule(out / "rule_final.json", xF, rule.form, rule.window, fitness=fF, evolutionary_trial=kF,
                  n_synapses=task.n_synapses, **final_meta, **meta)
        final_is = "best found" if vspec is None else "final rule's (validated)"
        lines.append(f"training: best fitness generation 0 = {f0:.2f} (trial {k0}), {final_is} = {fF:.2f} (trial {kF})")
        train_s = time.perf_counter() - t_start
        if kernel_s > 0:
            lines.append(f"training wall time {train_s:.1f} s, {100 * (1 - kernel_s / train_s):.1f}% of it outside the population kernel")
        frames = []
        for label, w, col in (("rule_gen0", x0, "rule_gen0"), ("rule_final", xF, "rule_final")):
            frames.append(run_test_phase(sim, w, spec, label, scratch=out / ".partial"))
            lines.append(summary_line(frames[-1], task.name, label, spec.last, col))
        online = pd.concat(frames, ignore_index=True)
        for c in ("agent", "task", "run"):
            online[c] = online[c].astype("category")
        write_parquet(online, out / "online.parquet")
        shutil.rmtree(out / ".partial", ignore_errors=True)
        lines.append(f"wrote {out / 'evolution.parquet'}, {out / 'online.parquet'}, rule_gen0.json, rule_final.json")
        return Result(out, lines, online=online, evolution=evo, rules={"rule_gen0": np.asarray(x0), "rule_final": np.asarray(xF)},
                      timing={"train_s": train_s, "kernel_s": kernel_s})

    return Job("evolve", task, run)
