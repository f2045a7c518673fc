"""plasticrl outside its checkout: a wheel installed elsewhere runs from any directory, and the Python API."""

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import plasticrl
from plasticrl.errors import ConfigError

from .conftest import ROOT


def test_a_wheel_installed_in_a_fresh_venv_runs_from_another_directory(tmp_path):
    src = tmp_path / "src"  # a copy: building in place would leave build/ in the checkout
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "plasticrl", src / "plasticrl", ignore=shutil.ignore_patterns("__pycache__"))
    wheels = tmp_path / "wheels"
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(wheels), str(src)],
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr[-2000:]
    (wheel,) = wheels.glob("plasticrl-*.whl")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)], check=True)
    # the dependencies (numba, hydra, ...) come from this environment's site-packages, listed after the
    # venv's own: only the plasticrl package itself is the wheel's (the checkout's editable hook is a .pth
    # line that a path entry does not run)
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    where = subprocess.run([str(py), "-c", "import plasticrl; print(plasticrl.__file__)"], cwd=elsewhere, env=env,
                           capture_output=True, text=True, check=True).stdout.strip()
    assert where.startswith(str(venv)), where  # the wheel's copy, not the checkout
    res = subprocess.run([str(venv / "bin" / "plasticrl"), "agent=rule", "agent.weights=paper", "task=acrobot",
                          "evaluation.trials=2", "evaluation.episodes=3", "evaluation.progress=false"],
                         cwd=elsewhere, env=env, capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr[-2000:]
    (online,) = elsewhere.glob("outputs/rule/acrobot/*/online.parquet")
    assert len(pd.read_parquet(online)) == 6
    bad = subprocess.run([str(venv / "bin" / "plasticrl"), "task=nowhere"], cwd=elsewhere, env=env, capture_output=True, text=True)
    assert bad.returncode == 2 and "allowed: acrobot, cart_pole" in bad.stderr  # the shipped configs are found


def test_api_evolve_returns_tables_and_rules(tmp_path):
    run = plasticrl.evolve("mountain_car", trials=1, generations=2, optimizer__population=8, progress=False,
                           evaluation__trials=2, evaluation__episodes=4, run_dir=tmp_path)
    assert list(run.evolution["generation"]) == [0, 1] and (run.evolution["evaluations"] == 8).all()
    assert set(run.online["agent"]) == {"rule_gen0", "rule_final"} and sorted(run.rules) == ["rule_final", "rule_gen0"]
    pd.testing.assert_frame_equal(run.online, pd.read_parquet(tmp_path / "online.parquet"))
    # the saved rule, tested through the API, gives the same rows as the job's own test phase
    again = plasticrl.test_rule(tmp_path / "rule_final.json", "mountain_car", trials=2, episodes=4, progress=False, label="rule_final")
    ours = run.online[run.online["agent"] == "rule_final"].reset_index(drop=True)
    np.testing.assert_array_equal(again["return"].to_numpy(), ours["return"].to_numpy())


def test_api_test_rule_and_make_task_take_overrides():
    task = plasticrl.make_task("cart_pole", "full", max_steps=50, physics__n_actions=3)
    assert task.max_steps == 50 and task.n_actions == 3 and task.obs_dim == 4
    df = plasticrl.test_rule("paper", "acrobot", trials=2, episodes=3, progress=False)
    assert list(df.columns)[:6] == ["agent", "task", "trial", "episode", "return", "steps"] and len(df) == 6
    with pytest.raises(ConfigError, match=r"^policy\.output: must be one of"):
        plasticrl.test_rule("paper", "acrobot", trials=1, episodes=1, progress=False, policy__output="softmax")


def test_the_example_runs(tmp_path):
    res = subprocess.run([sys.executable, str(ROOT / "examples" / "quickstart.py")], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "rule_final weights" in res.stdout and "random agent on NS mountain car at p = 1.0" in res.stdout
