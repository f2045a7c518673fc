"""Table 1: the search for the optimal return, and the table's shape at a tiny budget."""

import numpy as np
import pytest

from plasticrl.kernels.envs.mountain_car import VP_PENALTY
from plasticrl.sarsa import table1
from plasticrl.sarsa.table1 import TINY_BUDGET, exact_optimum, level_task, replay


@pytest.mark.parametrize("domain,p,expected", [
    ("mountain_car", 0.5, -102.0),  # the standard task
    ("mountain_car", 0.0, -44.0),
    ("mountain_car_vp", 0.5, -108.0),
])
def test_exact_optimum_near_the_searched_values(domain, p, expected):
    task, _ = level_task(domain, p)
    opt = exact_optimum(task.levels[0], task.max_steps, grid=1000)
    assert abs(opt.ret - expected) <= 2
    assert opt.steps == len(opt.actions) == -opt.ret + 1  # goal step pays 0
    assert not opt.penalised
    ret, steps, done = replay(task.levels[0], opt.actions)
    assert done and ret == opt.ret and steps == opt.steps


def test_penalised_arrival_when_slowing_down_is_impossible():
    # a penalty of -1 makes the fast arrival the better one: the search must return it
    task, _ = level_task("mountain_car_vp", 0.5)
    params = task.levels[0].copy()
    params[VP_PENALTY] = -1.0
    opt = exact_optimum(params, task.max_steps, grid=500)
    assert opt.penalised and opt.ret == -(opt.steps - 1) - 1.0
    fast = exact_optimum(level_task("mountain_car", 0.5)[0].levels[0], task.max_steps, grid=500)
    assert opt.steps == fast.steps


def test_tiny_table_has_the_right_shape():
    df = table1(TINY_BUDGET, grid=400)
    assert list(df.columns[:5]) == ["domain", "level", "p", "sarsa_best", "exact_optimum"]
    assert len(df) == 6
    assert df["domain"].tolist() == ["mountain_car"] * 3 + ["mountain_car_vp"] * 3
    assert df["level"].tolist() == ["easy", "medium", "hard"] * 2
    assert df["p"].tolist() == [0.0, 0.5, 1.0] * 2
    assert np.isfinite(df["sarsa_best"]).all() and (df["sarsa_best"] >= -1000).all()
    assert (df["sarsa_best"] <= df["exact_optimum"]).all()  # nothing beats the optimum
    # harder levels take longer, slowing down costs steps
    mc, vp = df["exact_optimum"].to_numpy()[:3], df["exact_optimum"].to_numpy()[3:]
    assert (np.diff(mc) < 0).all() and (vp <= mc).all()
