"""Section ``gym``: rules on gymnasium's own ``CartPole-v1`` through ``task=gym`` (issue 23).

Three ways to run 200 trials of the plastic policy and its rule (``task.observe=[0,2]``: position and angle),
timed interleaved in one process:

* ``task=gym``: :class:`plasticrl.gym.task.GymSimulator`, a batch of 200 trials (200 seeded U(-1, 1) Eq. 3 rules
  x 1 trial x ``E`` episodes, one generation of Section 3.5's fitness): every step one Python pass steps each
  live trial's env, then one numba call updates every live trial's policy and rule;
* ``agent loop``: one ``gymnasium.make`` env per trial and a :class:`plasticrl.PlasticAgent` per trial in a plain
  Python loop (a kernel call per env step): what a user's own loop costs;
* ``env only``: the same plain loop over one env per trial with uniformly random actions, no agent: the floor.

Agent-steps/s are ``sum(steps) / wall``. *plasticrl's share* of ``task=gym``'s wall is ``1 - T_env / wall``,
``T_env`` being the time inside the envs' ``step``/``reset`` calls, summed by a thin timing proxy around each env
(the proxy's own call is counted as plasticrl's, so the share is if anything overstated). Target: < 20%.
"""

from __future__ import annotations

import time

import numpy as np
from harness import Measure, others, rate, table, verdict

TARGET_SHARE = 0.20
TRIALS = 200


class _TimedEnv:
    """An env whose ``step``/``reset`` time is added to ``clock[0]``."""

    def __init__(self, env, clock):
        self.env, self.clock = env, clock

    def step(self, action):
        t = time.perf_counter()
        out = self.env.step(action)
        self.clock[0] += time.perf_counter() - t
        return out

    def reset(self, **kw):
        t = time.perf_counter()
        out = self.env.reset(**kw)
        self.clock[0] += time.perf_counter() - t
        return out

    def close(self):
        self.env.close()


def _agent_loop(task, W, episodes, seed, random_actions=False):
    import gymnasium

    from plasticrl import PlasticAgent
    from plasticrl.gym.task import env_seed

    steps = 0
    rng = np.random.default_rng(seed)
    for i in range(W.shape[0]):
        env = gymnasium.make(task.id)
        agent = None if random_actions else PlasticAgent(W[i], env.observation_space, env.action_space, observe=list(task.obs_idx),
                                                         seed=seed, rule_index=i)
        for ep in range(episodes):
            obs, _ = env.reset(seed=env_seed(seed, i, 0) if ep == 0 else None)
            reward = 0.0
            while True:
                a = int(rng.integers(2)) if agent is None else agent.step(obs, reward)
                obs, reward, term, trunc, _ = env.step(a)
                steps += 1
                if term or trunc:
                    if agent is not None:
                        agent.end_episode(obs, reward)
                    break
        env.close()
    return steps


def run(args) -> dict:
    from plasticrl.jobs.common import rule_settings
    from plasticrl.config import compose
    from plasticrl.jobs.experiment import make_any_task
    from plasticrl.gym.task import EnvBatch, GymSimulator

    episodes = 3 if args.quick else 10
    reps = 1 if args.quick else 3
    cfg = compose(["task=gym", "task.id=CartPole-v1", "task.observe=[0,2]"])
    task = make_any_task(cfg)
    sim = GymSimulator(task, rule_settings(cfg))
    clock = [0.0]
    sim._batch = EnvBatch(task)
    sim._batch.envs = [_TimedEnv(task.make_env(), clock) for _ in range(TRIALS)]
    W = np.random.default_rng(2023).uniform(-1.0, 1.0, (TRIALS, sim.rule.n_weights))
    sim.run(W[:2], 1, 1, seed=0)  # compile
    _agent_loop(task, W[:1], 1, 0)
    rows, out = [], {"trials": TRIALS, "episodes": episodes, "reps": reps, "gym": [], "agent_loop": [], "env_only": []}
    for r in range(reps):
        clock[0] = 0.0
        with Measure() as m:
            ro = sim.run(W, 1, episodes, seed=r)
        rec = m.record(int(ro.steps.sum()))
        rec["env_s"] = clock[0]
        rec["plasticrl_share"] = 1.0 - clock[0] / m.wall
        out["gym"].append(rec)
        with Measure() as m:
            n = _agent_loop(task, W, episodes, r)
        out["agent_loop"].append(m.record(n))
        with Measure() as m:
            n = _agent_loop(task, W, episodes, r, random_actions=True)
        out["env_only"].append(m.record(n))
    med = lambda key, f: float(np.median([x[f] for x in out[key]]))  # noqa: E731
    share = med("gym", "plasticrl_share")
    for key, label in (("gym", "task=gym (one numba call per step)"), ("agent_loop", "plain loop, PlasticAgent per trial"),
                       ("env_only", "plain loop, random actions (env only)")):
        rows.append([label, int(med(key, "steps")), rate(med(key, "steps_per_s")), others(med(key, "other_cpus")),
                     f"{100 * share:.1f}%" if key == "gym" else "-", verdict(share < TARGET_SHARE) if key == "gym" else ""])
    print(table(["path", "agent-steps", "steps/s", "others", "plasticrl share", "<20%"], rows,
                f"gym: CartPole-v1, observe=[0,2], {TRIALS} trials x {episodes} episodes, median of {reps}"))
    out["plasticrl_share_median"] = share
    out["gym_steps_per_s_median"] = med("gym", "steps_per_s")
    out["agent_loop_steps_per_s_median"] = med("agent_loop", "steps_per_s")
    out["env_only_steps_per_s_median"] = med("env_only", "steps_per_s")
    return out


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    run(ap.parse_args())
