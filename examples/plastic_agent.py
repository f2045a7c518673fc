"""An evolved plastic rule in your own loop: plasticrl.PlasticAgent on gymnasium's CartPole-v1.

The agent carries the plastic policy (weights start at 1.0) and the rule that changes it every step; you step
the environment. ``step(obs, reward)`` takes the reward that followed the previous action (ignored at an
episode's first step) and returns the next action; ``end_episode(obs, reward)`` lets the rule learn from the
episode's last transition (terminated or truncated); ``reset_trial()`` starts a fresh trial. The numbers are the
kernels' (tests/test_gym_task.py): the same rule and seeds under ``plasticrl task=gym task.id=CartPole-v1
task.observe=[0,2]`` give the same returns.

    python examples/plastic_agent.py [rule]    # a published rule (zoo:<task>/<reading>/s<seed>) or a rule file, else a fixed one
"""

import sys

import gymnasium
import numpy as np

import plasticrl
from plasticrl.gym.task import env_seed

weights = plasticrl.load_rule(sys.argv[1]) if len(sys.argv) > 1 else np.array([0.3, -0.8, -0.1, 0.5, -0.2, 0.4])
env = gymnasium.make("CartPole-v1")
agent = plasticrl.PlasticAgent(weights, env.observation_space, env.action_space, observe=[0, 2], seed=0)
for episode in range(10):
    obs, _ = env.reset(seed=env_seed(0, 0, 0) if episode == 0 else None)  # as task=gym seeds trial 0 of rule 0
    reward, total = 0.0, 0.0
    while True:
        obs, reward, terminated, truncated, _ = env.step(agent.step(obs, reward))
        total += reward
        if terminated or truncated:
            agent.end_episode(obs, reward)
            break
    print(f"episode {episode}: return {total:.0f}")
print("policy weights after the trial:\n", np.round(agent.policy_weights, 3))
