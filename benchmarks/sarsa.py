"""Section ``sarsa``: SARSA(lambda) on mountain car with the full state and Table 3's settings (nT = 12),
the kernel (``plasticrl.sarsa.run_sarsa``, 1 thread) against the plain-Python
``plasticrl.sarsa.reference.reference_run_trial`` on the same episodes (the first of a trial, where
episodes are long and trace lists full). Target: >= 50x."""

from __future__ import annotations

import numpy as np
from harness import others, rate, set_threads, table, timed, verdict

TARGET = 50.0


def run(args) -> dict:
    from omegaconf import OmegaConf

    import plasticrl
    from plasticrl.sarsa import run_sarsa
    from plasticrl.sarsa.reference import reference_run_trial

    set_threads(1)
    cfg = plasticrl.compose_job(["task=mountain_car"])
    task = plasticrl.make_task("mountain_car", "full")
    settings = dict(OmegaConf.to_container(cfg.sarsa.full, resolve=True))
    E = 3 if args.quick else 8
    run_sarsa(task, settings, 1, 1, seed=1)  # warm-up
    got = []

    def ref(i):
        r, s = reference_run_trial(task, settings, E, seed=1, trial=0)
        got.append((np.asarray(r), np.asarray(s)))
        return int(np.sum(s))

    r, _ = timed(ref, 0.5 if args.quick else args.ref_time)
    k, _ = timed(lambda i: run_sarsa(task, settings, 1, E, seed=1)[1].sum(), 0.3 if args.quick else args.numba_time, min_calls=3)
    kr, ks = run_sarsa(task, settings, 1, E, seed=1)
    same = bool(np.array_equal(got[0][1], ks[0]) and np.array_equal(got[0][0], kr[0]))
    ratio = k["steps_per_s"] / r["steps_per_s"]
    print(table(["agent", "episodes", "steps/s", "others", "ratio", "same", ">=50x"],
                [["kernel run_sarsa", E, rate(k["steps_per_s"]), others(k["other_cpus"]), "", "", ""],
                 ["plain-Python reference", E, rate(r["steps_per_s"]), others(r["other_cpus"]), f"{ratio:.0f}", "yes" if same else "NO",
                  verdict(ratio >= TARGET)]],
                f"sarsa: SARSA(lambda), mountain car, full state, Table 3 (nT={settings['tilings']}), 1 thread"))
    return {"kernel": k, "reference": r, "ratio": ratio, "same": same}
