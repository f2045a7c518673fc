"""A rule form of one's own (plasticrl.kernels.rule_form; docs/extending.md, "A rule form"): one module, named in a
rule YAML's ``form``. Eq. 3 written that way (examples/rules/eq3_again.py) gives rule=eq3's numbers to the bit; a
rule with a hidden layer (examples/rules/hidden_rule.py) on the lane kernel equals the plain-Python oracle; the CLI
evolves it, saves its rule file and tests it again; task=gym runs it as the fused kernel does; a malformed module
is a one-line error naming rule.form."""

import json
import textwrap

import numpy as np
import pandas as pd
import pytest

from plasticrl.config import compose
from plasticrl.engine.simulate import Simulator
from plasticrl.errors import ConfigError
from plasticrl.kernels.envs import build_task
from plasticrl.kernels.envs.family import add_search_dir
from plasticrl.kernels.rule import RuleSettings
from plasticrl.kernels.rule_form import RuleFormHandle
from plasticrl.oracle.reference import reference_trial
from plasticrl.zoo import load_rule

from .conftest import ROOT, plasticrl

CONF = ROOT / "examples" / "rules" / "conf"
SMALL = ["task=mountain_car", "rule=hidden2", "evolution.trials=1", "evolution.generations=3",
         "optimizer.population=12", "evaluation.trials=2", "evaluation.episodes=6", "evaluation.last=3",
         "evaluation.progress=false"]


@pytest.fixture(scope="module")
def mountain_car():
    add_search_dir(CONF)
    return build_task(compose(["task=mountain_car"]).task)


def _jobs(sim, W, trials=2, episodes=4, seed=7):
    rows = np.repeat(np.arange(W.shape[0]), trials)
    return sim.run_jobs(W, rows, rows, np.tile(np.arange(trials), W.shape[0]), episodes, seed=seed)


def test_eq3_written_as_an_outside_form_gives_rule_eq3s_numbers_to_the_bit(mountain_car):
    """The published mountain car rule (rules/mountain_car/default/s0.json) and five random ones, through the
    built-in Eq. 3 and through the module: returns, steps, final weights and tie logs, byte for byte."""
    again = RuleSettings(form="eq3_again")
    assert isinstance(again.form, RuleFormHandle) and again.n_weights == 6
    W = np.vstack([load_rule("zoo:mountain_car/default/s0")[None],
                   np.random.default_rng(3).normal(size=(5, 6))])
    a = _jobs(Simulator(mountain_car, RuleSettings(), kernel="scalar"), W)
    b = _jobs(Simulator(mountain_car, again, kernel="scalar"), W)
    for x, y in zip(a, b):
        assert x.tobytes() == y.tobytes()
    assert a.returns[0, -1] > -200 and len(np.unique(a.final[::2], axis=0)) == len(W)  # one row per rule: all differ


def test_a_hidden_layer_rule_on_the_lane_kernel_equals_the_plain_python_oracle(mountain_car):
    """examples/rules/hidden_rule.py (14 weights) on the lanes: every trial's returns, steps and final policy
    weights equal reference_trial's, which runs the order, the resets, the episodes and the ties itself and takes
    only each synapse's change from the module."""
    rule = RuleSettings(form="hidden_rule")
    assert rule.n_weights == 14
    W = np.random.default_rng(5).normal(size=(3, 14))
    got = _jobs(Simulator(mountain_car, rule, kernel="lanes"), W, trials=2, episodes=3)
    for j in range(6):
        r, s, Wf = reference_trial(mountain_car, rule, W[j // 2], 3, seed=7, individual=j // 2, trial=j % 2)
        np.testing.assert_array_equal(got.returns[j], r)
        np.testing.assert_array_equal(got.steps[j], s)
        np.testing.assert_allclose(got.final[j].reshape(Wf.shape), Wf, rtol=1e-12, atol=1e-12)
    assert len(np.unique(got.final[::2].round(6), axis=0)) == 3  # the rules do differ


def test_the_cli_evolves_the_outside_form_saves_it_and_tests_its_file_again(tmp_path):
    out, again = tmp_path / "run", tmp_path / "again"
    res = plasticrl("--config-dir", str(CONF), *SMALL, f"hydra.run.dir={out}")
    assert res.returncode == 0, res.stderr
    rule = json.loads((out / "rule_final.json").read_text())
    assert rule["form"] == "hidden_rule" and len(rule["weights"]) == 14 and rule["names"][-1] == "out"
    res = plasticrl("--config-dir", str(CONF), *SMALL, "agent=rule", f"agent.weights={out / 'rule_final.json'}",
                    f"hydra.run.dir={again}")
    assert res.returncode == 0, res.stderr
    evolved = pd.read_parquet(out / "online.parquet").query("agent == 'rule_final'")
    tested = pd.read_parquet(again / "online.parquet")
    np.testing.assert_array_equal(evolved["return"].to_numpy(), tested["return"].to_numpy())
    res = plasticrl("task=mountain_car", "agent=rule", f"agent.weights={out / 'rule_final.json'}", f"hydra.run.dir={tmp_path / 'x'}")
    assert res.returncode == 2 and "agent.weights:" in res.stderr and "rule.form=hidden_rule" in res.stderr


@pytest.mark.parametrize("name, body, message", [
    ("rf_no_names", "from numba import njit\n@njit\ndef synapse(pre, post, theta, r, w, y, z=0.0):\n    return 0.0\n",
     "WEIGHT_NAMES must be a non-empty tuple of distinct names"),
    ("rf_plain", "WEIGHT_NAMES = ('a',)\ndef synapse(pre, post, theta, r, w, y, z=0.0):\n    return 0.0\n",
     "synapse must be a numba @njit function"),
    ("rf_broken", "raise RuntimeError('no')\n", "fails to import: RuntimeError: no"),
])
def test_a_malformed_rule_form_is_a_one_line_error_naming_rule_form(tmp_path, name, body, message):
    (tmp_path / f"{name}.py").write_text(textwrap.dedent(body))
    add_search_dir(tmp_path / "conf")
    with pytest.raises(ConfigError, match=message) as err:
        RuleSettings(form=name)
    assert str(err.value).startswith("rule.form: ") and "\n" not in str(err.value)


@pytest.mark.parametrize("override, message", [
    ("rule.form=no_such_rule", "rule.form: unknown rule form 'no_such_rule'"),
    ("rule.update=sync", "rule.update: the rule form 'hidden_rule' runs in the ordered asynchronous sweep"),
    ("rule.window=2", "rule.window: the rule form 'hidden_rule' has no history window"),
    ("policy.hidden=[4]", "rule.form: a rule form of one's own ('hidden_rule') runs on the paper's one-layer policy"),
])
def test_a_bad_outside_form_setting_is_one_line_exit_2_nothing_written(override, message, tmp_path):
    out = tmp_path / "bad"
    res = plasticrl("--config-dir", str(CONF), *SMALL, override, f"hydra.run.dir={out}")
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and message in lines[0], res.stderr
    assert not out.exists()


def test_task_gym_runs_the_outside_form_as_the_fused_kernel_does(mountain_car):
    """Through gymnasium (plasticrl/MountainCar-v0, the agent-step kernel) and through the fused scalar kernel, the
    hidden-layer rule gives the same returns, steps, final weights and tie logs."""
    from tests.test_gym_task import assert_same_jobs, pair

    fused, gym = pair("mountain_car", reading=("rule.form=hidden_rule",))
    assert fused.rule.outside and gym.rule.outside and fused.n_weights == gym.n_weights == 14
    W = np.random.default_rng(9).normal(size=(3, 14))
    rows = np.arange(3)
    assert_same_jobs(fused.run_jobs(W, rows, rows, rows, 3, 4), gym.run_jobs(W, rows, rows, rows, 3, 4))
