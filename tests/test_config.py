"""The configs: Section 3.5's per-task settings are the defaults, every group owns its keys, presets compose."""

import pytest
from omegaconf import OmegaConf

from plasticrl.config import options
from plasticrl.jobs.experiment import prepare

from .conftest import compose_cfg

# Section 3.3 / 3.5: optimiser, population, mutation probability, Cauchy scale (CMA: 20 iterations, sigma 1.0)
PAPER_OPTIMIZER = {
    "mountain_car": ("cosyne", 200, 0.3, 0.3),
    "acrobot": ("cosyne", 200, 0.3, 0.3),
    "ns_mountain_car": ("cosyne", 100, 0.3, 0.3),
    "cart_pole": ("cma_cosyne", 80, 0.4, 0.4),
}
# Section 3.4 / 3.5: fitness trials, episodes, last; test trials, episodes, last
PAPER_PROTOCOL = {
    "mountain_car": ((1, 10, 3), (30, 1000, 200)),
    "acrobot": ((1, 10, 3), (30, 1000, 200)),
    "cart_pole": ((5, 10, 3), (30, 1000, 200)),
    "ns_mountain_car": ((5, 350, 350), (30, 3000, 500)),
}


@pytest.mark.parametrize("task", sorted(PAPER_OPTIMIZER))
def test_the_papers_settings_are_the_defaults(task):
    cfg = compose_cfg(f"task={task}")
    name, pop, mp, ms = PAPER_OPTIMIZER[task]
    o = cfg.optimizer
    assert (o.name, o.population, o.mutation_prob, o.mutation_scale, o.permutation_prob) == (name, pop, mp, ms, 1.0)
    if name == "cma_cosyne":
        assert (o.cma_iterations, o.cma_sigma) == (20, 1.0)
    (ft, fe, fl), (tt, te, tl) = PAPER_PROTOCOL[task]
    assert (cfg.task.fitness.trials, cfg.task.fitness.episodes, cfg.task.fitness.last, cfg.task.fitness.mode) == (ft, fe, fl, "sampled")
    assert (cfg.evaluation.trials, cfg.evaluation.episodes, cfg.evaluation.last) == (tt, te, tl)
    assert (cfg.evolution.trials, cfg.evolution.generations) == (10, 100)


def test_each_group_owns_its_keys():
    cfg = compose_cfg("task=cart_pole")
    assert set(cfg.task) == {"name", "family", "max_steps", "max_return", "reward_scale", "physics", "observation", "schedule", "fitness"}
    assert "cma_iterations" not in compose_cfg("task=acrobot").optimizer  # CMA keys only in cma_cosyne
    assert compose_cfg("task=cart_pole", "optimizer=cosyne").optimizer.name == "cosyne"  # the command line wins


@pytest.mark.parametrize("reading", options("reading"))
def test_every_reading_preset_composes_and_validates_on_every_task(reading):
    for task in PAPER_OPTIMIZER:
        cfg = compose_cfg(f"task={task}", f"+reading={reading}")
        prepare(cfg)  # every key validated; nothing runs
    onehot = OmegaConf.to_container(compose_cfg("task=cart_pole", "+reading=onehot3"))
    assert onehot["policy"]["output"] == "onehot" and onehot["task"]["physics"]["n_actions"] == 3
    # the reproduction's per-task profile applies a preset to a composed config: the same config as +reading
    from plasticrl.config import reading_overlay

    merged = OmegaConf.merge(compose_cfg("task=acrobot"), reading_overlay(reading))
    assert OmegaConf.to_container(merged) == OmegaConf.to_container(compose_cfg("task=acrobot", f"+reading={reading}"))
