"""Shared fixtures: composed configs and built tasks."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from plasticrl.config import compose
from plasticrl.kernels.envs import build_task

ROOT = Path(__file__).resolve().parent.parent
TASKS = ("mountain_car", "mountain_car_vp", "ns_mountain_car", "acrobot", "cart_pole")


def some_slow(cases, fast):
    """A parametrize grid with the cases at the indices in ``fast`` in the default suite and the rest behind
    ``-m slow`` (``make test-slow``): the default suite keeps one case per kernel path, the slow tier the whole grid."""
    return [c if i in fast else pytest.param(*(c if isinstance(c, tuple) else (c,)), marks=pytest.mark.slow)
            for i, c in enumerate(cases)]


def compose_cfg(*overrides: str):
    return compose(overrides)


def make_task(name: str, observability: str = "partial", *overrides: str):
    cfg = compose_cfg(f"task={name}", *overrides)
    return build_task(cfg.task, observability)


def resumed_and_whole(make, evaluate, total: int, cut: int, tmp_path):
    """An optimiser run ``total`` generations straight, and one checkpointed after ``cut`` (through the checkpoint
    file format), restored into a fresh ``make()`` and run to ``total``: ``(resumed, whole, restored_at_cut)``."""
    from plasticrl.runtime.io import load_checkpoint, save_checkpoint

    whole, first = make(), make()
    for _ in range(total):
        whole.run_generation(evaluate)
    for _ in range(cut):
        first.run_generation(evaluate)
    save_checkpoint(tmp_path / "opt.npz", {"opt": first.state_dict()}, "test")
    resumed = make()
    resumed.load_state_dict(load_checkpoint(tmp_path / "opt.npz", "test")["opt"])
    at_cut = (resumed.generation, resumed.evaluations, resumed.best_f, resumed.best_x.copy(), first)
    for _ in range(total - cut):
        resumed.run_generation(evaluate)
    return resumed, whole, at_cut


@pytest.fixture(scope="session")
def cli_env():
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    return env


#: The ``plasticrl`` command as a subprocess (the installed entry point's code, whatever the venv's bin).
CLI = [sys.executable, "-c", "from plasticrl.cli import main; main()"]


def plasticrl(*args, env=None, timeout=3600, cwd=None):
    """Run the command line (in ``cwd``, default this one); its ``CompletedProcess`` (text stdout and stderr)."""
    return subprocess.run([*CLI, *args], capture_output=True, text=True, env=env, timeout=timeout, cwd=cwd)
