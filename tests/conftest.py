"""Shared fixtures: composed configs and built tasks."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from plasticrl.config import compose
from plasticrl.kernels.envs import build_task

ROOT = Path(__file__).resolve().parent.parent

if os.environ.get("PLASTICRL_COMPILE_LOG"):  # where the cold suite's time goes (tests/compile_log.py)
    from .compile_log import install

    install(os.environ["PLASTICRL_COMPILE_LOG"])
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


_PER_TEST = ("PYTHONUNBUFFERED", "PYTEST_CURRENT_TEST")  # keys that differ between tests, not between processes


def plasticrl(*args, env=None, timeout=3600, cwd=None):
    """Run the command line (in ``cwd``, default this one); its ``CompletedProcess`` (text stdout and stderr).

    Where the process would see nothing this one does not (``env`` None or this environment, as ``cli_env``
    gives), the command runs in this process through :func:`plasticrl.cli.main`, the console script's own
    function, without a second interpreter's imports (seconds a call); any other ``env`` (a fault injected, another
    cache, glibc's other math) gets a real subprocess, as does every call under ``PLASTICRL_TEST_SUBPROCESS=1``.
    Signals, ``--help``'s import budget and the installed script are tested on real processes elsewhere."""
    same = lambda e: {k: v for k, v in e.items() if k not in _PER_TEST}  # noqa: E731
    plain = env is None or same(env) == same(os.environ)
    if plain and os.environ.get("PLASTICRL_TEST_SUBPROCESS") != "1":
        return in_process(*args, cwd=cwd)
    return subprocess.run([*CLI, *args], capture_output=True, text=True, env=env, timeout=timeout, cwd=cwd)


def in_process(*args, cwd=None) -> subprocess.CompletedProcess:
    """``plasticrl *args`` run by :func:`plasticrl.cli.main` in this process: its exit status, stdout and stderr."""
    import contextlib
    import io
    import logging

    from hydra.core.global_hydra import GlobalHydra

    from plasticrl import cli

    args = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    argv, here, handlers = sys.argv, os.getcwd(), logging.getLogger().handlers[:]
    status = 0
    try:
        sys.argv = ["plasticrl", *args]
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                cli.main()
            except SystemExit as stop:
                status = stop.code if isinstance(stop.code, int) else (0 if stop.code is None else 1)
                if isinstance(stop.code, str):
                    print(stop.code, file=sys.stderr)
    finally:
        sys.argv = argv
        os.chdir(here)
        GlobalHydra.instance().clear()
        root = logging.getLogger()
        for h in root.handlers[:]:  # Hydra's handlers of this run (its log file, a stream bound to `out`)
            if h not in handlers:
                root.removeHandler(h)
                h.close()
        for h in handlers:
            if h not in root.handlers:
                root.addHandler(h)
    return subprocess.CompletedProcess(["plasticrl", *args], status, out.getvalue(), err.getvalue())
