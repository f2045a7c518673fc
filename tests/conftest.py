"""Shared fixtures: composed configs and built tasks."""

import os
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from plasticrl.envs import build_task

ROOT = Path(__file__).resolve().parent.parent
CONF = str(ROOT / "conf")
TASKS = ("mountain_car", "mountain_car_vp", "ns_mountain_car", "acrobot", "cart_pole")


def compose_cfg(*overrides: str):
    with initialize_config_dir(config_dir=CONF, version_base=None):
        return compose("config", overrides=list(overrides))


def make_task(name: str, observability: str = "partial", *overrides: str):
    cfg = compose_cfg(f"task={name}", *overrides)
    return build_task(cfg.task, observability)


@pytest.fixture(scope="session")
def cli_env():
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    return env
