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


# -- defaults written once: the packaged YAML (plasticrl.config.setting) ---------------------------------------------


def test_a_config_without_a_key_gets_the_packaged_yamls_value_resolved_against_it():
    import yaml

    from plasticrl.config import CONF_DIR, evaluation_settings, setting

    raw = yaml.safe_load(open(f"{CONF_DIR}/config.yaml"))  # the file read by another parser
    own = OmegaConf.create({"evaluation": {"episodes": 3000, "last": 500}, "evolution": {"trials": 2}})
    assert setting(own, "evolution.select") == raw["evolution"]["select"] == "best_ever"
    assert setting(own, "evolution.validation.mode") == raw["evolution"]["validation"]["mode"]
    assert setting(own, "evolution.validation.candidates") == raw["evolution"]["validation"]["candidates"]
    assert (setting(own, "evolution.validation.episodes"), setting(own, "evolution.validation.last")) == (3000, 500)
    assert setting(own, "evolution.target") is None  # ${oc.select:task.max_return,null}: no task here
    assert setting(own, "policy.hidden") == raw["policy"]["hidden"] and setting(own, "no.such.key") is None
    ev = evaluation_settings(own)
    assert (ev.memo, ev.kernel, ev.math) == (raw["evaluation"]["memo"], raw["evaluation"]["kernel"], raw["evaluation"]["math"])
    full = compose_cfg("task=cart_pole", "evaluation.memo=false", "evaluation.kernel=scalar")
    assert setting(full, "evolution.target") == full.task.max_return and not evaluation_settings(full).memo
    assert evaluation_settings(full).kernel == "scalar"
    with pytest.raises(Exception, match="evaluation.memo: must be true or false"):
        evaluation_settings(OmegaConf.create({"evaluation": {"memo": "yes"}}))


def test_no_default_of_the_packaged_config_is_written_again_in_code():
    """``OmegaConf.select(cfg, "<key>", default=...)`` in the package for a key conf/config.yaml defines would be a
    second copy of its default: such reads go through plasticrl.config.setting."""
    import re
    from pathlib import Path

    from plasticrl.config import package_defaults

    pkg = Path(__file__).resolve().parent.parent / "plasticrl"
    found = []
    for path in pkg.rglob("*.py"):
        for m in re.finditer(r"OmegaConf\.select\(\s*\w+,\s*f?\"([\w.]+)\",\s*default=", path.read_text()):
            if OmegaConf.select(package_defaults(), m.group(1), default=None) is not None:
                found.append(f"{path.relative_to(pkg)}: {m.group(1)}")
    assert found == []


def test_no_default_of_a_packaged_group_yaml_is_written_again_in_code():
    """A literal ``default=`` for a key that a packaged task, optimiser or rule YAML sets (``task.fitness.mode``,
    ``optimizer.scheme``, ``rule.share``) would be a second copy of that YAML's value: the code names the one
    source instead (a constant or a settings dataclass's field), or reads the key unset as None."""
    import re
    from pathlib import Path

    pkg = Path(__file__).resolve().parent.parent / "plasticrl"
    composed = [compose_cfg(f"task={t}", f"optimizer={o}", f"rule={r}") for t, o, r in
                [("mountain_car", "cosyne", "eq3"), ("cart_pole", "cma_cosyne", "eq2"), ("acrobot", "cosyne", "eq1"),
                 ("ns_mountain_car", "cosyne", "abcd_synapse"), ("gym", "cosyne", "eq3")]]
    found = []
    for path in pkg.rglob("*.py"):
        for m in re.finditer(r"OmegaConf\.select\(\s*\w+,\s*f?\"([\w.]+)\",\s*default=(\"[^\"]*\"|-?[\d.]+)", path.read_text()):
            if any(OmegaConf.select(c, m.group(1), default=None) is not None for c in composed):
                found.append(f"{path.relative_to(pkg)}: {m.group(1)} = {m.group(2)}")
    assert found == []
