"""Shared fixtures: composed configs and built tasks."""

import os
from pathlib import Path

import pytest

from plasticrl.config import CONF_DIR as CONF, compose
from plasticrl.envs import build_task

ROOT = Path(__file__).resolve().parent.parent
TASKS = ("mountain_car", "mountain_car_vp", "ns_mountain_car", "acrobot", "cart_pole")


def compose_cfg(*overrides: str):
    return compose(overrides)


def make_task(name: str, observability: str = "partial", *overrides: str):
    cfg = compose_cfg(f"task={name}", *overrides)
    return build_task(cfg.task, observability)


@pytest.fixture(scope="session")
def cli_env():
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    return env
