"""task=gym: any gymnasium env as a task (plasticrl.gym.task) and PlasticAgent (plasticrl.gym.plastic_agent).

The oracle for the agent-step kernel is the fused kernel itself on our own envs: ``task=gym
task.id=plasticrl/<Task>-v0`` must give byte-identical returns, steps, final weights and tie logs to the
built-in task (the fused kernel is checked against plasticrl.oracle.reference in test_simulate). On gymnasium's own
CartPole-v1 the batched path must equal PlasticAgent driven by a plain loop over one gymnasium.make env per
trial, seeded as documented.
"""

import subprocess
import sys

import gymnasium
import numpy as np
import pandas as pd
import pytest

from plasticrl.gym.agent import obs_scaling
from plasticrl.gym.plastic_agent import PlasticAgent
from plasticrl.jobs.common import rule_settings
from plasticrl.config import compose
from plasticrl.errors import ConfigError
from plasticrl.jobs.experiment import make_any_task, prepare
from plasticrl.gym.task import GymSimulator, env_seed
from plasticrl.analysis.paper import TABLE4
from plasticrl.engine.simulate import Simulator

GYM_IDS = {"mountain_car": "plasticrl/MountainCar-v0", "acrobot": "plasticrl/Acrobot-v0", "cart_pole": "plasticrl/CartPole-v0",
           "ns_mountain_car": "plasticrl/NSMountainCar-v0"}


def pair(name, *overrides, max_steps=None, reading=()):
    """(fused Simulator, GymSimulator) of task ``name`` and its plasticrl/<Task>-v0 twin, same rule."""
    extra = [f"task.max_steps={max_steps}"] if max_steps else []
    cfg = compose([f"task={name}", *extra, *reading, *overrides])
    gextra = [f"+task.kwargs.max_steps={max_steps}"] if max_steps else []
    gextra.append(f"task.reward_scale={cfg.task.reward_scale}")  # the rule's reward scale is the task config's (NS: 100)
    gcfg = compose(["task=gym", f"task.id={GYM_IDS[name]}", "+task.kwargs.observability=partial", *gextra, *reading, *overrides])
    rule = rule_settings(cfg)
    return Simulator(make_any_task(cfg), rule, memo=False, kernel="scalar"), GymSimulator(make_any_task(gcfg), rule_settings(gcfg))


def assert_same_jobs(a, b):
    for f in ("returns", "steps", "final", "logs", "n_logs"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


@pytest.mark.parametrize("name,max_steps,episodes", [("mountain_car", None, 4), ("acrobot", 200, 3), ("cart_pole", 300, 3)])
def test_gym_path_is_the_fused_kernel_on_our_envs(name, max_steps, episodes):
    fused, gym = pair(name, max_steps=max_steps)
    rng = np.random.default_rng(3)
    W = np.vstack([TABLE4[name], rng.normal(0, 1, (2, 6))])  # Table 4's rule and two random ones
    rows = np.repeat(np.arange(3), 2)
    args = (W, rows, rows + 5, np.tile([0, 7], 3), episodes, 11)
    a, b = fused.run_jobs(*args), gym.run_jobs(*args)
    assert_same_jobs(a, b)
    assert a.n_logs.max() > 0, "the check should meet ties (every weight starts at 1.0)"


@pytest.mark.slow
@pytest.mark.parametrize("reading", [("rule=eq2",), ("rule=eq1", "rule.window=2"), ("+reading=sync",), ("rule.state_reset=episode",),
                                     ("policy.output=onehot", "policy.order=output")])
@pytest.mark.parametrize("name", ["mountain_car", "acrobot", "ns_mountain_car"])
def test_gym_path_is_the_fused_kernel_under_every_reading(name, reading):
    fused, gym = pair(name, max_steps=150 if name == "acrobot" else None, reading=reading)
    W = np.random.default_rng(5).normal(0, 1, (3, fused.n_weights))
    rows = np.arange(3)
    args = (W, rows, rows, rows, 4, 2)
    assert_same_jobs(fused.run_jobs(*args), gym.run_jobs(*args))


@pytest.mark.parametrize("rule", ["abcd", "abcd_mod", "abcd_synapse"])
def test_gym_path_is_the_fused_kernel_under_the_abcd_rules(rule):
    """The field's ABCD rules (reward modulation, per-synapse coefficients, W / max|W|) through the agent-step kernel."""
    fused, gym = pair("mountain_car", reading=(f"rule={rule}", "policy.output=winner"))
    assert gym.n_weights == fused.n_weights == (5 * fused.n_synapses if rule == "abcd_synapse" else 5)
    W = np.random.default_rng(8).normal(0, 0.5, (3, fused.n_weights))
    rows = np.arange(3)
    args = (W, rows, rows, rows, 3, 6)
    a, b = fused.run_jobs(*args), gym.run_jobs(*args)
    assert_same_jobs(a, b)
    assert not np.allclose(a.final, 1.0), "the rule should change the weights"


def test_plastic_agent_in_a_plain_loop_is_the_fused_kernel():
    fused, _ = pair("mountain_car", max_steps=300)
    w = np.asarray(TABLE4["mountain_car"])
    ro = fused.run(w[None], 2, 3, seed=4, first_rule=2, memo=False)
    import plasticrl.gym.envs as ge

    ge.register_envs()
    env = gymnasium.make("plasticrl/MountainCar-v0", observability="partial", max_steps=300)
    agent = PlasticAgent(w, env.observation_space, env.action_space, seed=4, rule_index=2, trial=0)
    for trial in range(2):
        if trial:
            agent.reset_trial()
        for ep in range(3):
            obs, _ = env.reset()
            reward, total, t = 0.0, 0.0, 0
            while True:
                obs, reward, term, trunc, _ = env.step(agent.step(obs, reward))
                total += reward
                t += 1
                if term or trunc:
                    agent.end_episode(obs, reward)
                    break
            assert (total, t) == (ro.returns[0, trial, ep], ro.steps[0, trial, ep])
        np.testing.assert_array_equal(agent.policy_weights, ro.final_weights[0, trial])


def test_cartpole_v1_batch_equals_one_agent_per_trial_and_any_batch():
    cfg = compose(["task=gym", "task.id=CartPole-v1", "task.observe=[0,2]", "task.max_steps=60"])
    task = make_any_task(cfg)
    assert task.obs_dim == 2 and task.n_actions == 2 and task.env_max_steps == 60
    np.testing.assert_array_equal(task.obs_half[[0, 2]], [np.float32(4.8), np.float32(0.41887903)])  # the Box bounds
    sim = GymSimulator(task, rule_settings(cfg))
    W = np.random.default_rng(1).normal(0, 1, (3, 6))
    ro = sim.run(W, 2, 4, seed=9)
    alone = sim.run(W[1:2], 1, 4, seed=9, first_rule=1, first_trial=1)  # a trial's numbers do not depend on its batch
    np.testing.assert_array_equal(alone.returns[0, 0], ro.returns[1, 1])
    np.testing.assert_array_equal(alone.final_weights[0, 0], ro.final_weights[1, 1])
    assert len({tuple(r) for r in ro.returns.reshape(6, 4)}) > 1
    for i in range(3):
        for k in range(2):
            env = gymnasium.make("CartPole-v1", max_episode_steps=60)
            agent = PlasticAgent(W[i], env.observation_space, env.action_space, observe=[0, 2], seed=9, rule_index=i, trial=k)
            for ep in range(4):
                obs, _ = env.reset(seed=env_seed(9, i, k) if ep == 0 else None)
                reward, total, t = 0.0, 0.0, 0
                while True:
                    obs, reward, term, trunc, _ = env.step(agent.step(obs, reward))
                    total, t = total + reward, t + 1
                    if term or trunc:
                        agent.end_episode(obs, reward)
                        break
                assert (total, t) == (ro.returns[i, k, ep], ro.steps[i, k, ep])


def test_learn_on_truncation_false_skips_only_truncated_last_transitions():
    base = ["task=gym", "task.id=CartPole-v1", "task.observe=[0,2]", "task.max_steps=8"]
    W = np.array([[0.1, -0.9, 0.05, 0.2, -0.3, 0.1]])
    runs = {}
    for flag in ("true", "false"):
        cfg = compose([*base, f"task.learn_on_truncation={flag}"])
        task = make_any_task(cfg)
        runs[flag] = GymSimulator(task, rule_settings(cfg)).run(W, 1, 6, seed=1)
    assert (runs["true"].steps == 8).any(), "the check needs truncated episodes"
    assert not np.array_equal(runs["true"].final_weights, runs["false"].final_weights)
    env = gymnasium.make("CartPole-v1", max_episode_steps=8)
    agent = PlasticAgent(W[0], env.observation_space, env.action_space, observe=[0, 2], seed=1)
    for ep in range(6):
        obs, _ = env.reset(seed=env_seed(1, 0, 0) if ep == 0 else None)
        reward = 0.0
        while True:
            obs, reward, term, trunc, _ = env.step(agent.step(obs, reward))
            if term or trunc:
                agent.end_episode(obs, reward, learn=term)
                break
    np.testing.assert_array_equal(agent.policy_weights, runs["false"].final_weights[0, 0])


def test_obs_scaling_of_box_bounds():
    box = gymnasium.spaces.Box(np.array([-1.2, -0.5, -np.inf, 0.0]), np.array([0.6, 0.5, np.inf, 4.0]), dtype=np.float64)
    idx, c, h = obs_scaling(box)
    np.testing.assert_array_equal(idx, [0, 1, 2, 3])
    np.testing.assert_allclose(c, [-0.3, 0.0, 0.0, 2.0])
    np.testing.assert_allclose(h, [0.9, 0.5, 1.0, 2.0])  # an infinite bound: passed as it is
    unit = gymnasium.spaces.Box(np.array([-1.0 + 2**-53, -1.0]), np.array([1.0 - 2**-53, 1.0]), dtype=np.float64)
    np.testing.assert_array_equal(obs_scaling(unit)[2], [1.0, 1.0])  # [-1, 1] up to an ulp: exactly as it is
    _, c, h = obs_scaling(box, [3, 0], scale="none")
    np.testing.assert_array_equal(h, [1.0] * 4)


BAD = [
    (["task.id=tests.gym_fixtures:MultiBinary-v0"], "task.id", "must be Discrete or a flat Box"),
    (["task.id=tests.gym_fixtures:UnboundedBox-v0"], "task.id", "finite bounds"),
    (["task.id=Pendulum-v1", "policy.output=winner"], "policy.output", "no winner"),
    (["task.id=Pendulum-v1", "policy.argmax=activation"], "policy.argmax", "no argmax"),
    (["task.id=Pendulum-v1", "rule=eq2"], "rule", "look-ahead"),
    (["task.id=CartPole-v1", "policy.hidden=[8]", "rule=eq1"], "rule", "look-ahead"),
    (["task.id=CartPole-v1", "policy.hidden=[0]"], "policy.hidden", "integer >= 1"),
    (["task.id=CartPole-v1", "policy.hidden=[-3]"], "policy.hidden", "integer >= 1"),
    (["task.id=CartPole-v1", "policy.hidden=abc"], "policy.hidden", "list of hidden layer sizes"),
    (["task.id=CartPole-v1", "policy.init=zeros"], "policy.init", "must be one of"),
    (["task.id=CartPole-v1", "policy.init=normal", "policy.init_scale=0"], "policy.init_scale", "> 0"),
    (["task.id=CartPole-v1", "rule.share=neuron"], "rule.share", "must be one of"),
    (["task.id=CartPole-v1", "rule=abcd_synapse", "rule.share=all"], "rule.share", "share=synapse"),
    (["task.id=CartPole-v1", "rule=eq3", "rule.share=synapse"], "rule.share", "not built"),
    (["task.id=CartPole-v1", "policy.hidden=[4]", "rule=eq3", "rule.update=sync", "rule.state_reset=episode",
      "policy.output=onehot"], "rule.update", "one-layer"),
    (["task.id=CartPole-v1", "task.clip=0"], "task.clip", "> 0"),
    (["task.id=CartPole-v1", "+task.variant.body_mass.torso=2"], "task.variant", "MuJoCo"),
    (["task.id=tests.gym_fixtures:DictObs-v0"], "task.id", "must be a Box"),
    (["task.id=tests.gym_fixtures:ImageObs-v0"], "task.id", "flat vector"),
    (["task.id=NoSuchEnv-v9"], "task.id", "unknown gymnasium environment"),
    (["task.id=tests.gym_fixtures:Broken-v0"], "task.id", "cannot be made"),
    (["task.id=CartPole-v1", "+task.kwargs.gravity_x=3"], "task.kwargs", "failed"),
    (["task.id=CartPole-v1", "task.observe=[0,4]"], "task.observe", "out of range"),
    (["task.id=CartPole-v1", "task.observe=[]"], "task.observe", "non-empty"),
    (["task.id=CartPole-v1", "task.scale=minmax"], "task.scale", "must be one of"),
    (["task.id=CartPole-v1", "task.reward_scale=0"], "task.reward_scale", "> 0"),
    (["task.id=CartPole-v1", "task.max_steps=0"], "task.max_steps", ">= 1"),
    (["task.id=CartPole-v1", "task.learn_on_truncation=3"], "task.learn_on_truncation", "true or false"),
    (["task.id=CartPole-v1", "agent=sarsa"], "agent", "does not run on task=gym"),
    (["task.id=CartPole-v1", "task.fitness.mode=expected"], "task.fitness.mode", "sampled"),
    ([], "task.id", "must be a gymnasium environment id"),
]


@pytest.mark.parametrize("overrides,key,words", BAD)
def test_bad_gym_input_is_a_config_error_naming_the_key(overrides, key, words):
    with pytest.raises(ConfigError) as err:
        prepare(compose(["task=gym", *overrides]))
    msg = str(err.value)
    assert msg.startswith(key + ":") and words in msg and "\n" not in msg, msg


def test_cli_bad_gym_input_exits_2_and_writes_nothing(tmp_path):
    for i, args in enumerate((["task.id=tests.gym_fixtures:MultiBinary-v0"], ["task.id=CartPole-v1", "task.observe=[9]"])):
        out = tmp_path / f"run{i}"
        res = subprocess.run([sys.executable, "-c", "from plasticrl.cli import main; main()", "task=gym", *args,
                              f"hydra.run.dir={out}"], capture_output=True, text=True, timeout=600)
        assert res.returncode == 2, res.stderr
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("plasticrl: error: task."), res.stderr
        assert not out.exists()


def test_cli_evolve_on_gym_equals_the_builtin_task_and_resumes(tmp_path):
    """Item 3 end to end: the same command on task=mountain_car and on its gym twin gives the same numbers;
    rerunning the gym run finds its tables (resume)."""
    common = ["evolution.trials=1", "evolution.generations=2", "optimizer.population=6", "evaluation.trials=2",
              "evaluation.episodes=2", "evaluation.progress=false", "task.fitness.episodes=2", "task.fitness.last=1", "seed=3"]
    runs = {}
    for label, task in (("fused", ["task=mountain_car", "evaluation.kernel=scalar"]),
                        ("gym", ["task=gym", "task.id=plasticrl/MountainCar-v0", "+task.kwargs.observability=partial"])):
        out = tmp_path / label
        res = subprocess.run([sys.executable, "-c", "from plasticrl.cli import main; main()", *task, *common,
                              f"hydra.run.dir={out}"], capture_output=True, text=True, timeout=1800)
        assert res.returncode == 0, res.stderr
        runs[label] = (pd.read_parquet(out / "evolution.parquet"), pd.read_parquet(out / "online.parquet"))
    cols = ["trial", "generation", "best", "mean", "worst", "best_ever", "evaluations"]
    pd.testing.assert_frame_equal(runs["fused"][0][cols], runs["gym"][0][cols])
    cols = ["trial", "episode", "return", "steps", "seed"]
    pd.testing.assert_frame_equal(runs["fused"][1][cols], runs["gym"][1][cols])
    assert list(runs["gym"][1]["agent"].unique()) == ["rule_gen0", "rule_final"]
    res = subprocess.run([sys.executable, "-c", "from plasticrl.cli import main; main()", "task=gym", "task.id=plasticrl/MountainCar-v0",
                          "+task.kwargs.observability=partial", *common, f"hydra.run.dir={tmp_path / 'gym'}"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0 and "done earlier" in res.stdout, res.stdout + res.stderr
    out = tmp_path / "rule"
    res = subprocess.run([sys.executable, "-c", "from plasticrl.cli import main; main()", "agent=rule",
                          f"agent.weights={tmp_path / 'gym' / 'rule_final.json'}", "task=gym", "task.id=plasticrl/MountainCar-v0",
                          "+task.kwargs.observability=partial", *common, f"hydra.run.dir={out}"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    tested = pd.read_parquet(out / "online.parquet")[cols]  # agent=rule on the saved rule: the evolve run's test rows
    final = runs["gym"][1]
    pd.testing.assert_frame_equal(tested, final[final["agent"] == "rule_final"][cols].reset_index(drop=True))
    from plasticrl.report.__main__ import main as report

    assert report([str(tmp_path / "gym")]) == 0  # the report reads a gym run (its task.max_steps is null)
    assert "plasticrl/MountainCar-v0" in (tmp_path / "gym" / "report.md").read_text()


def test_gym_resume_after_kill_equals_uninterrupted(tmp_path, monkeypatch):
    """test_evolution's kill harness on CartPole-v1: the resumed run's tables equal the uninterrupted run's."""
    from .test_evolution import test_resume_after_kill_equals_uninterrupted as kill_and_resume

    kill_and_resume(tmp_path, monkeypatch, "gym", "cosyne", ["task.id=CartPole-v1", "task.observe=[0,2]", "task.max_steps=50"])


def test_a_pickled_simulator_in_chunks_equals_one_call():
    """What the Ray backend does (chunks of rules on a shipped copy of the simulator) changes no number."""
    import pickle

    cfg = compose(["task=gym", "task.id=CartPole-v1", "task.observe=[0,2]", "task.max_steps=40"])
    sim = GymSimulator(make_any_task(cfg), rule_settings(cfg))
    W = np.random.default_rng(4).normal(0, 1, (4, 6))
    whole = sim.run(W, 2, 3, seed=5)
    copy = pickle.loads(pickle.dumps(sim))
    assert copy._batch is None  # the envs stay behind
    parts = [copy.run(W[a:b], 2, 3, seed=5, first_rule=a) for a, b in ((0, 1), (1, 4))]
    np.testing.assert_array_equal(np.concatenate([p.returns for p in parts]), whole.returns)
    np.testing.assert_array_equal(np.concatenate([p.final_weights for p in parts]), whole.final_weights)
