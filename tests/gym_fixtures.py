"""Small gymnasium envs that task=gym must refuse (or take), registered on import, so that a subprocess can
name them as ``tests.gym_fixtures:<Id>`` (gymnasium imports the module before it looks the id up)."""

import gymnasium
import numpy as np
from gymnasium import spaces


class _Env(gymnasium.Env):
    def __init__(self, observation_space, action_space):
        self.observation_space, self.action_space = observation_space, action_space

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, True, False, {}


def dict_obs():
    return _Env(spaces.Dict({"x": spaces.Box(-1, 1, (2,))}), spaces.Discrete(2))


def image_obs():
    return _Env(spaces.Box(0, 255, (8, 8, 3), dtype=np.uint8), spaces.Discrete(2))


def multi_binary():
    return _Env(spaces.Box(-1, 1, (2,)), spaces.MultiBinary(3))


def unbounded_box():
    return _Env(spaces.Box(-1, 1, (2,)), spaces.Box(-np.inf, np.inf, (2,)))


def broken():
    raise RuntimeError("this env cannot be made")


for _id, _entry in (("DictObs-v0", dict_obs), ("ImageObs-v0", image_obs), ("Broken-v0", broken), ("MultiBinary-v0", multi_binary),
                     ("UnboundedBox-v0", unbounded_box)):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry)
