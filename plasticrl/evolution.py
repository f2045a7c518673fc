"""The paper's protocol (Sections 3.3-3.5): evolve rules, then test the best of generation 0 and the last.

Training: ``evolution.trials`` independent evolutionary trials of ``evolution.generations`` generations
each. **Fitness is maximised**: it is the mean return over the last ``task.fitness.last`` episodes of
``task.fitness.trials`` RL trials of ``task.fitness.episodes`` episodes (Section 3.5). A whole
population is evaluated in one call of the population kernel (all cores), or split over a Ray cluster
(``evaluation.backend=ray``) with identical results.

Selection for testing: the best rule of generation 0 over all trials (``rule_gen0``) and the best rule
found by any trial (``rule_final``: each trial's hall of fame, i.e. its best-ever rule; with CoSyNe's
permutation the best row of the last generation need not be the best found).

Resume: after every generation the optimiser state, the table rows so far and the counters are written
atomically to ``checkpoint.pkl``; rerunning the same command in the same run directory continues from
there and ends with the same tables (``wall_s`` aside) as an uninterrupted run.
"""

import hashlib
import json
import pickle
import shutil
import time
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from .envs import Task
from .errors import ConfigError, require
from .io import atomic_write, save_rule, write_parquet
from .optim import CMACoSyNe, CoSyNe
from .rng import stream_seed
from .simulate import RuleSettings, Simulator

OPTIMIZERS = ("cosyne", "cma_cosyne")


def make_optimizer(ocfg: DictConfig, n_weights: int, rng: np.random.Generator):
    """CoSyNe or CMA-CoSyNe from ``cfg.optimizer``; bad values raise ConfigError naming the key."""
    name = ocfg.name
    require(name in OPTIMIZERS, "optimizer.name", f"must be one of {list(OPTIMIZERS)}, got {name!r}")
    init = list(ocfg.init_range)
    require(len(init) == 2 and init[0] < init[1], "optimizer.init_range", f"must be [low, high] with low < high, got {init}")
    common = dict(
        population=ocfg.population, n_offspring=ocfg.n_offspring, mutation_prob=ocfg.mutation_prob,
        mutation_scale=ocfg.mutation_scale, permutation_prob=ocfg.permutation_prob,
        permute_offspring=ocfg.permute_offspring, elitism=ocfg.elitism, init_range=tuple(init),
    )
    if name == "cosyne":
        return CoSyNe(n_weights, rng, **common)
    return CMACoSyNe(n_weights, rng, cma_iterations=ocfg.cma_iterations, cma_sigma=ocfg.cma_sigma,
                     lamarckian=ocfg.lamarckian, cma_variant=str(ocfg.cma_variant), **common)


class LocalBackend:
    """Evaluate a population in one call of the population kernel (numba ``prange`` over all cores)."""

    def __init__(self, sim: Simulator):
        self.sim = sim

    def __call__(self, X, n_trials, n_episodes, seed):
        return self.sim.run(X, n_trials, n_episodes, seed).returns


class RayBackend:
    """Evaluate a population on Ray: chunks of rules as tasks, numbered so results equal the local ones."""

    def __init__(self, sim: Simulator, address, chunks):
        try:
            import ray
        except ImportError:
            raise ConfigError("evaluation.backend", "'ray' needs the ray package: pip install -e '.[ray]'") from None
        self.ray = ray
        if not ray.is_initialized():
            ray.init(address=address, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
        self.chunks = int(chunks or max(1, int(ray.cluster_resources().get("CPU", 1))))
        self.sim_ref = ray.put(sim)
        self.remote = ray.remote(_ray_chunk)

    def __call__(self, X, n_trials, n_episodes, seed):
        bounds = np.linspace(0, X.shape[0], min(self.chunks, X.shape[0]) + 1).astype(int)
        futures = [self.remote.remote(self.sim_ref, X[a:b], n_trials, n_episodes, seed, int(a))
                   for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
        return np.concatenate(self.ray.get(futures), axis=0)


def _ray_chunk(sim, X, n_trials, n_episodes, seed, first_rule):
    return sim.run(X, n_trials, n_episodes, seed, first_rule=first_rule).returns


def make_backend(cfg: DictConfig, sim: Simulator):
    backend = cfg.evaluation.backend
    require(backend in ("local", "ray"), "evaluation.backend", f"must be 'local' or 'ray', got {backend!r}")
    if backend == "local":
        return LocalBackend(sim)
    return RayBackend(sim, cfg.ray.address, cfg.ray.chunks)


class Fitness:
    """Section 3.5's fitness of a batch of rules; every call draws fresh, numbered random streams."""

    def __init__(self, evaluate, trials: int, episodes: int, last: int, seed: int, trial: int):
        self.evaluate, self.trials, self.episodes, self.last = evaluate, trials, episodes, last
        self.seed, self.trial = seed, trial
        self.calls = 0
        self.kernel_s = 0.0

    def __call__(self, X: np.ndarray) -> np.ndarray:
        seed = int(stream_seed(np.uint64(self.seed), 1_000_003 + self.trial, self.calls))
        self.calls += 1
        t0 = time.perf_counter()
        R = self.evaluate(np.ascontiguousarray(X, dtype=np.float64), self.trials, self.episodes, seed)
        self.kernel_s += time.perf_counter() - t0
        return R[:, :, -self.last:].mean(axis=(1, 2))


#: Task keys that do not touch training (the baseline's settings, the test phase, the reproduction's
#: plan): editing them must not make a long run's checkpoint unresumable.
NOT_TRAINING_TASK_KEYS = ("sarsa", "test", "reproduce", "quick", "paper_rule", "generalisation")


def config_hash(cfg: DictConfig) -> str:
    """What must match for a checkpoint to be resumed: everything that shapes training (the progress
    display, the backend, the thread count and the test phase may change)."""
    keys = ("task", "optimizer", "rule", "policy", "evolution", "seed", "observability")
    keep = OmegaConf.to_container(OmegaConf.masked_copy(cfg, list(keys)), resolve=True)
    for key in NOT_TRAINING_TASK_KEYS:
        keep["task"].pop(key, None)
    return hashlib.sha256(json.dumps(keep, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _save_checkpoint(path: Path, state: dict) -> None:
    def write(tmp):
        with open(tmp, "wb") as fh:
            pickle.dump(state, fh)

    atomic_write(path, write)


def prepare_evolution(cfg: DictConfig, task: Task, rule: RuleSettings, spec) -> Callable[[Path], list[str]]:
    """Validate the training settings and return the job that runs training and testing."""
    from .experiment import Progress, config_int, run_test_phase, summary_line

    n_evo = config_int(cfg, "evolution.trials")
    n_gen = config_int(cfg, "evolution.generations")
    f_trials = config_int(cfg, "task.fitness.trials")
    f_episodes = config_int(cfg, "task.fitness.episodes")
    f_last = config_int(cfg, "task.fitness.last")
    require(f_last <= f_episodes, "task.fitness.last", f"must be <= task.fitness.episodes ({f_episodes}), got {f_last}")
    make_optimizer(cfg.optimizer, rule.n_weights, np.random.default_rng(0))  # validates optimizer.*
    require(cfg.evaluation.backend in ("local", "ray"), "evaluation.backend", f"must be 'local' or 'ray', got {cfg.evaluation.backend!r}")
    seed = int(cfg.seed)
    chash = config_hash(cfg)

    def run(out: Path) -> list[str]:
        sim = Simulator(task, rule)
        backend = make_backend(cfg, sim)
        ckpt_path = out / "checkpoint.pkl"
        state = {"hash": chash, "trial": 0, "opt": None, "calls": 0, "rows": [], "gen0": [], "best": []}
        if ckpt_path.exists():
            try:
                with open(ckpt_path, "rb") as fh:
                    state = pickle.load(fh)
            except Exception as err:
                raise ConfigError("checkpoint", f"{ckpt_path} cannot be read ({type(err).__name__}); delete it to start over") from None
            if not isinstance(state, dict) or state.get("hash") != chash:
                raise ConfigError("hydra.run.dir", f"{out} holds a checkpoint of a run with other settings; choose another run directory")
        lines = []
        t_start, kernel_s = time.perf_counter(), 0.0
        total = n_evo * n_gen
        prog = Progress(f"evolving {cfg.optimizer.name} on {task.name}: generations", total, bool(cfg.evaluation.progress))
        while state["trial"] < n_evo:
            k = state["trial"]
            opt = make_optimizer(cfg.optimizer, rule.n_weights, np.random.default_rng([seed, k]))
            if state["opt"] is not None:
                opt.load_state_dict(state["opt"])
            fit = Fitness(backend, f_trials, f_episodes, f_last, seed, k)
            fit.calls = state["calls"]
            while opt.generation < n_gen:
                t0 = time.perf_counter()
                e0 = opt.evaluations
                f = opt.run_generation(fit)
                g = opt.generation - 1
                if g == 0:  # after one generation the hall of fame holds generation 0's best rule
                    state["gen0"].append((float(opt.best_f), opt.best_x.copy(), k))
                wall = time.perf_counter() - t0
                state["rows"].append(dict(trial=k, generation=g, best=float(np.max(f)), mean=float(np.mean(f)),
                                          worst=float(np.min(f)), best_ever=float(opt.best_f),
                                          evaluations=int(opt.evaluations - e0), wall_s=wall))
                state["opt"], state["calls"] = opt.state_dict(), fit.calls
                _save_checkpoint(ckpt_path, state)
                done = k * n_gen + opt.generation
                prog.update(done, f"trial {k + 1}/{n_evo}  best {np.max(f):9.2f}  ever {opt.best_f:9.2f}  "
                                  f"{(opt.evaluations - e0) / max(wall, 1e-9):8.0f} evals/s")
            kernel_s += fit.kernel_s
            state["best"].append((float(opt.best_f), opt.best_x.copy(), k))
            state["trial"], state["opt"], state["calls"] = k + 1, None, 0
            _save_checkpoint(ckpt_path, state)

        evo = pd.DataFrame(state["rows"])
        evo.insert(0, "task", pd.Categorical([task.name] * len(evo)))
        write_parquet(evo, out / "evolution.parquet")
        f0, x0, k0 = max(state["gen0"], key=lambda t: t[0])
        fF, xF, kF = max(state["best"], key=lambda t: t[0])
        meta = dict(task=task.name, optimizer=str(cfg.optimizer.name), seed=seed)
        save_rule(out / "rule_gen0.json", x0, rule.form, rule.window, fitness=f0, evolutionary_trial=k0, generation=0, **meta)
        save_rule(out / "rule_final.json", xF, rule.form, rule.window, fitness=fF, evolutionary_trial=kF, generation=n_gen - 1, **meta)
        lines.append(f"training: best fitness generation 0 = {f0:.2f} (trial {k0}), best found = {fF:.2f} (trial {kF})")
        train_s = time.perf_counter() - t_start
        if kernel_s > 0:
            lines.append(f"training wall time {train_s:.1f} s, {100 * (1 - kernel_s / train_s):.1f}% of it outside the population kernel")
        frames = []
        for label, w, col in (("rule_gen0", x0, "rule_gen0"), ("rule_final", xF, "rule_final")):
            frames.append(run_test_phase(sim, w, spec, label, scratch=out / ".partial"))
            lines.append(summary_line(frames[-1], task.name, label, spec.last, col))
        online = pd.concat(frames, ignore_index=True)
        for c in ("agent", "task"):
            online[c] = online[c].astype("category")
        write_parquet(online, out / "online.parquet")
        shutil.rmtree(out / ".partial", ignore_errors=True)
        lines.append(f"wrote {out / 'evolution.parquet'}, {out / 'online.parquet'}, rule_gen0.json, rule_final.json")
        return lines

    return run
