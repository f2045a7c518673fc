"""Section ``deep``: the deep plastic step (issue 35), numba against plain numpy, and the policy's share of a MuJoCo step.

* **step**: one step (forward pass through every layer, then the rule on every synapse) of a [27, 128, 64, 8] policy
  with Box actions (12,840 synapses, the output layer recurrent), timed three ways in one process, interleaved:
  the deep kernel called directly (a batch of one, as ``task=gym`` calls it each env step), the same kernel through
  :class:`plasticrl.PlasticAgent` (one's own loop: its Python wrapper included), and
  :class:`plasticrl.oracle.deep.DeepReference`, the same step in plain numpy (matrix products per layer; ABCD's
  update one vectorised expression a layer; Eq. 3's ordered sweep a Python loop over synapses, its recurrent state
  running from one synapse to the next). Rules: eq3 (one shared rule) and abcd_synapse. Target: the kernel >= 20x
  numpy.
* **HalfCheetah-v5** (with the ``mujoco`` extra): ``task=gym`` on a [17, 128, 64, 6] eq3 policy; the policy's share of
  the wall is ``1 - T_env / wall`` (``T_env`` summed around the envs' ``step``/``reset``). Target: under 20%.
"""

from __future__ import annotations

import time

import numpy as np
from harness import Measure, others, rate, table, verdict

SIZES = (27, 128, 64, 8)
TARGET_RATIO = 20.0
TARGET_SHARE = 0.20


def _agent_and_reference(form, share, rng):
    from gymnasium import spaces

    from plasticrl import PlasticAgent
    from plasticrl.kernels.deep import genome_size, make_layout
    from plasticrl.oracle.deep import DeepReference

    d, *hidden, A = SIZES
    layout = make_layout(d, A, tuple(hidden), True)
    genome = rng.normal(0.0, 0.01, genome_size(form, share, layout))
    obs_space = spaces.Box(-1.0, 1.0, (d,))
    act_space = spaces.Box(-1.0, 1.0, (A,))
    kw = dict(form=form, modulation="reward" if form == 5 else "none", normalise="max_abs" if form == 5 else "none")
    agent = PlasticAgent(genome, obs_space, act_space, hidden=hidden, init="normal", init_scale=0.1, share=share, **kw)
    W0, off, flat = [], 0, agent.policy_weights
    for no, ni in layout.shapes():
        W0.append(flat[off:off + no * ni].reshape(no, ni))
        off += no * ni
    ref = DeepReference(list(SIZES), W0, genome, form=form, share=share, box=(-np.ones(A), np.ones(A)),
                        modulated=form == 5, normalise=form == 5)
    return agent, ref, layout


def _steps_per_s(fn, n):
    with Measure() as m:
        for i in range(n):
            fn(i)
    return m.record(n)


def _step_section(quick):
    rng = np.random.default_rng(35)
    rows, out = [], {}
    for form, share, name in ((3, "all", "eq3"), (5, "synapse", "abcd_synapse")):
        agent, ref, layout = _agent_and_reference(form, share, rng)
        obs = rng.uniform(-1, 1, (64, SIZES[0]))
        rew = rng.normal(0.0, 1.0, 64)
        agent.step(obs[0], 0.0)
        ref.begin(obs[0])
        S, live = agent.state, agent._live
        f = agent._flags
        f[0, 0], f[1, 0], f[2, 0] = True, False, False
        agent._obs[0] = obs[1]
        kernel = lambda i: agent._step(live, agent._obs, agent._reward, f[0], f[1], f[2], agent._obs_start)  # noqa: E731
        n_fast = 200 if quick else 2000
        n_ref = (3 if quick else 20) if form == 3 else (50 if quick else 500)
        recs = {"kernel": [], "agent": [], "numpy": []}
        for _ in range(1 if quick else 3):  # interleaved repetitions
            recs["kernel"].append(_steps_per_s(kernel, n_fast))
            recs["agent"].append(_steps_per_s(lambda i: agent.step(obs[i % 64], rew[i % 64]), n_fast))
            recs["numpy"].append(_steps_per_s(lambda i: ref.step(obs[i % 64], rew[i % 64]), n_ref))
        assert np.all(np.isfinite(S.W))
        med = {k: float(np.median([r["steps_per_s"] for r in v])) for k, v in recs.items()}
        oth = {k: float(np.median([r["other_cpus"] or 0.0 for r in v])) for k, v in recs.items()}
        ratio = med["kernel"] / med["numpy"]
        out[name] = {"steps_per_s": med, "ratio_kernel_numpy": ratio, "ratio_agent_numpy": med["agent"] / med["numpy"],
                     "synapses": int(layout.n_weights), "records": recs}
        for k, label in (("kernel", "deep kernel (batch of one)"), ("agent", "PlasticAgent.step"), ("numpy", "plain numpy")):
            x = med[k] / med["numpy"]
            rows.append([name, label, rate(med[k]), others(oth[k]), f"{x:.1f}x" if k != "numpy" else "1x",
                         verdict(x >= TARGET_RATIO) if k == "kernel" else ""])
    print(table(["rule", "path", "steps/s", "others", "vs numpy", ">=20x"], rows,
                f"deep: one step of a {list(SIZES)} plastic policy (Box actions), median of interleaved runs"))
    return out


def _cheetah_section(quick):
    try:
        import mujoco  # noqa: F401
    except ImportError:
        print("deep: HalfCheetah-v5 skipped (pip install 'plasticrl[mujoco]')")
        return None
    from gym import _TimedEnv  # benchmarks/gym.py's timing proxy

    from plasticrl.config import compose
    from plasticrl.gym.deep import DeepSimulator
    from plasticrl.gym.task import EnvBatch
    from plasticrl.jobs.common import rule_settings
    from plasticrl.jobs.experiment import make_any_task

    steps = 100 if quick else 1000
    trials = 4 if quick else 16
    cfg = compose(["task=gym", "task.id=HalfCheetah-v5", f"task.max_steps={steps}", "policy.hidden=[128,64]",
                   "policy.init=normal", "rule=eq3"])
    task = make_any_task(cfg)
    sim = DeepSimulator(task, rule_settings(cfg))
    clock = [0.0]
    sim._batch = EnvBatch(task)
    sim._batch.envs = [_TimedEnv(task.make_env(), clock) for _ in range(trials)]
    W = np.random.default_rng(5).normal(0.0, 0.01, (trials, sim.n_weights))
    sim.run(W[:1], 1, 1, seed=0)  # compile, and the envs' first make
    clock[0] = 0.0
    with Measure() as m:
        ro = sim.run(W, 1, 1, seed=1)
    share = 1.0 - clock[0] / m.wall
    n = int(ro.steps.sum())
    print(table(["env", "policy", "agent-steps", "steps/s", "others", "policy share", "<20%"],
                [["HalfCheetah-v5", "[17, 128, 64, 6] eq3", n, rate(n / m.wall), others(m.others), f"{100 * share:.1f}%",
                  verdict(share < TARGET_SHARE)]], f"deep: task=gym, {trials} trials x 1 episode of {steps} steps"))
    return {"steps": n, "wall_s": m.wall, "env_s": clock[0], "policy_share": share,
            "env_ms_per_step": 1e3 * clock[0] / max(n, 1), "other_cpus": m.others}


def run(args) -> dict:
    t0 = time.perf_counter()
    out = {"step": _step_section(args.quick), "half_cheetah": _cheetah_section(args.quick)}
    out["wall_s"] = time.perf_counter() - t0
    return out


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    run(ap.parse_args())
