"""The field's optimisers (optimizer=cmaes, openai_es) from the command line: a ``plasticrl`` subprocess killed
after its first checkpoint and rerun ends with the same tables as an uninterrupted one (the in-process kill and
resume of every optimiser is in test_evolution.py); bad optimizer values give the command's one-line error."""

import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from plasticrl.runtime.io import load_checkpoint

from .test_evolution import _tables

pytest.importorskip("cma")


def _assert_same(a_dir, b_dir):
    for a, b in zip(_tables(a_dir), _tables(b_dir)):
        if isinstance(a, pd.DataFrame):
            pd.testing.assert_frame_equal(a, b)
        else:
            assert a == b


CLI_ARGS = ["task=mountain_car", "optimizer=cmaes", "evolution.trials=2", "evolution.generations=6",
            "optimizer.population=8", "task.fitness.episodes=3", "task.fitness.last=1", "evaluation.trials=3",
            "evaluation.episodes=4", "evaluation.progress=false"]


def _cli(out):
    return [sys.executable, "-c", "from plasticrl.cli import main; main()", *CLI_ARGS, f"hydra.run.dir={out}"]


def test_cli_killed_after_first_checkpoint_and_rerun_gives_identical_tables(tmp_path, cli_env):
    whole = tmp_path / "whole"
    res = subprocess.run(_cli(whole), capture_output=True, text=True, env=cli_env, timeout=1800)
    assert res.returncode == 0, res.stderr[-2000:]

    cut = tmp_path / "cut"
    proc = subprocess.Popen(_cli(cut), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=cli_env)
    try:
        deadline = time.monotonic() + 1800
        while not (cut / "checkpoint.npz").exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        proc.kill()  # SIGKILL; nothing if the run already ended
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, "the run ended before it could be killed"
    assert not (cut / "evolution.parquet").exists() and not (cut / "online.parquet").exists()
    state = load_checkpoint(cut / "checkpoint.npz", "evolution")
    assert 1 <= len(state["rows"]) < 12  # killed mid-training, after at least one generation
    res = subprocess.run(_cli(cut), capture_output=True, text=True, env=cli_env, timeout=1800)
    assert res.returncode == 0, res.stderr[-2000:]
    _assert_same(whole, cut)


@pytest.mark.parametrize("args, message", [
    (["optimizer=cmaes", "optimizer.sigma0=0"], "plasticrl: error: optimizer.sigma0: must be a finite number in (0, inf)"),
    (["optimizer=openai_es", "optimizer.population=7"], "plasticrl: error: optimizer.population: must be an even integer"),
    (["optimizer=cmaes", "+optimizer.options.popsize=3"], "plasticrl: error: optimizer.options.popsize: not a pycma option"),
    (["optimizer.scheme=gomez"], "plasticrl: error: optimizer.scheme: must be one of ['jmlr', 'cosyne11'], got 'gomez'"),
    (["optimizer.scheme=cosyne11", "optimizer.stagnation=1"], "plasticrl: error: optimizer.stagnation: must be an integer >= 2"),
    (["evolution.select=validate"], "plasticrl: error: evolution.select: must be one of ['best_ever', 'validated']"),
    (["evolution.select=validated", "evolution.validation.trials=0"], "plasticrl: error: evolution.validation.trials: must be"),
])
def test_bad_optimizer_values_one_line_error(args, message, tmp_path, cli_env):
    out = tmp_path / "run"
    cmd = [sys.executable, "-c", "from plasticrl.cli import main; main()", *args, f"hydra.run.dir={out}"]
    res = subprocess.run(cmd, capture_output=True, text=True, env=cli_env, timeout=600)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and lines[0].startswith(message), res.stderr
    assert not out.exists()
