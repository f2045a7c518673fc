"""Section ``evolution``: the share of the training job's wall time spent outside the population kernel
(optimiser, glue, checkpoints), from the job's own clock (``Result.timing``: the kernel's seconds are
summed by ``Fitness``). Mountain car, one evolutionary trial, a one-episode test phase. Target < 5%."""

from __future__ import annotations

import tempfile

from harness import table, verdict

TARGET = 0.05


def run(args) -> dict:
    import plasticrl

    gens = 3 if args.quick else 20
    with tempfile.TemporaryDirectory() as tmp:
        plasticrl.evolve("mountain_car", trials=1, generations=1, progress=False, run_dir=f"{tmp}/warm",
                         evaluation__trials=1, evaluation__episodes=1, evaluation__last=1)
        res = plasticrl.evolve("mountain_car", trials=1, generations=gens, progress=False, run_dir=f"{tmp}/timed",
                               evaluation__trials=1, evaluation__episodes=1, evaluation__last=1)
    t = res.timing
    share = 1 - t["kernel_s"] / t["train_s"]
    print(table(["generations", "training s", "kernel s", "outside", "<5%"],
                [[gens, f"{t['train_s']:.2f}", f"{t['kernel_s']:.2f}", f"{100 * share:.1f}%", verdict(share < TARGET)]],
                "evolution: the training job (agent=evolve, CoSyNe, population 200), wall time outside the kernel"))
    return {"generations": gens, **t, "outside_share": share}
