"""The lanes kernel (issue 13) against the scalar population kernel: byte-identical on every task family,
rule form and KernelSpec switch; refills, masks, scripts, tie logs, threads; lanes_fast's determinism and
the error of its transcendentals.

Compile budget: each KernelSpec (its switches, family and shape) is one scalar compile and one lanes
compile per (width, mode), so the grid below covers every switch value at least once with few specs; the task
readings of one family and shape within a spec (schedules, physics) cost no compile.
"""

import numba
import numpy as np
import pytest

import plasticrl
from plasticrl.engine.lanes import lanes_kernel
from plasticrl.kernels.simd import approximation_errors, fast_cos, fast_sin, fast_tanh, libm as _libm
from plasticrl.engine.simulate import KernelSpec, RuleSettings, Simulator, job_list, new_outputs, population_kernel

from .conftest import some_slow

MAX_TIES = 6  # small, so that some trials outgrow their log (n_logs = -1)

# spec -> (rule settings, task readings run under it); every switch value appears at least once:
# forms 3/1/2, argmax net/activation, pre input/current, reset step/synapse/trial/episode,
# output tanh/winner/onehot, observability partial/full, every family, the NS schedule and VP.
SPECS = {
    "mc_eq3": (RuleSettings(order_major="output"), [("mountain_car", "partial", {}), ("mountain_car_vp", "full", {}),
                                ("ns_mountain_car", "partial", {"schedule__block": 1})]),
    "mc_eq1": (RuleSettings(form=1, window=3, argmax="activation", recurrent_pre="current", state_reset="synapse",
                            output="winner"), [("mountain_car", "full", {"physics__goal_inclusive": 1})]),
    "acrobot_eq2": (RuleSettings(form=2, state_reset="trial", output="onehot", reset_policy_state=False,
                                 order_major="input"),
                    [("acrobot", "partial", {"physics__integrator": 2}),
                     ("acrobot", "full", {"physics__integrator": 1, "physics__coriolis_sign": 1,
                                          "physics__angle_limits": 1}),
                     ("acrobot", "partial", {})]),
    "cart_pole_eq3": (RuleSettings(argmax="activation", recurrent_pre="current", state_reset="episode",
                                   output="onehot", bias_position="first"),
                      [("cart_pole", "partial", {"max_steps": 400}),
                       ("cart_pole", "full", {"max_steps": 400, "physics__integrator": 1, "physics__substeps": 3})]),
    # synchronous rules (rule.update=sync) on lanes too: every form, recurrent (episode/trial) or not (synapse)
    "acrobot_sync1": (RuleSettings(form=1, window=2, update="sync", state_reset="episode", output="onehot"),
                      [("acrobot", "partial", {"max_steps": 300}), ("ns_mountain_car", "full", {"schedule__block": 1})]),
    "mc_sync3": (RuleSettings(update="sync", state_reset="trial", output="winner", recurrent_pre="current"),
                 [("mountain_car", "partial", {}), ("cart_pole", "partial", {"max_steps": 300})]),
    "mc_sync2": (RuleSettings(form=2, update="sync", state_reset="synapse", output="onehot", argmax="activation"),
                 [("mountain_car_vp", "partial", {})]),
}
CASES = [(spec, i) for spec, (_, tasks) in SPECS.items() for i in range(len(tasks))]
#: the default suite's share of the grid: one case per task family and the synchronous sweep (the rest: -m slow)
FAST = [("mc_eq3", 0), ("acrobot_eq2", 0), ("cart_pole_eq3", 0), ("mc_sync3", 0)]


def _sim(spec: str, i: int) -> Simulator:
    rule, tasks = SPECS[spec]
    name, obs, overrides = tasks[i]
    return Simulator(plasticrl.make_task(name, obs, **overrides), rule, max_ties=MAX_TIES)


def _jobs(sim: Simulator, J: int, seed: int):
    """J jobs of unequal length: random rules (some short-lived, some long), repeated rows and trial
    numbers, and tie scripts for a third of them."""
    rng = np.random.default_rng(seed)
    W = rng.uniform(-1, 1, (max(2, J // 2), sim.rule.n_weights))
    W[0] *= 0.05  # a near-zero rule: long, weakly learning trials beside the others
    job_row = rng.integers(0, W.shape[0], J)
    job_rule = job_row + 100
    job_trial = rng.integers(0, 4, J)
    scripts = rng.integers(0, 2, (J, MAX_TIES + 2))
    n_scripts = np.where(rng.random(J) < 0.35, rng.integers(1, MAX_TIES + 2, J), 0)
    return W, job_row, job_rule, job_trial, scripts, n_scripts


def _run(kernel, sim: Simulator, W, job_row, job_rule, job_trial, E: int, seed: int, scripts, n_scripts):
    out = new_outputs(len(job_row), E, sim.n_synapses, MAX_TIES)
    kernel(sim.task_params, sim.rule_params, np.ascontiguousarray(W), job_list(job_row, job_rule, job_trial, scripts, n_scripts),
           E, np.uint64(seed), out)
    return tuple(out)


def _same(a, b) -> bool:
    return all(x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes() for x, y in zip(a, b))


@pytest.fixture
def threads():
    """Set numba's thread count for a test and restore it afterwards."""
    before = numba.get_num_threads()
    yield lambda n: numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
    numba.set_num_threads(before)


@pytest.mark.parametrize("spec, i", some_slow(CASES, fast=[CASES.index(c) for c in FAST]))
def test_lanes_byte_identical_to_scalar(spec, i, threads):
    sim = _sim(spec, i)
    E = 3
    args = _jobs(sim, 21, seed=CASES.index((spec, i)))
    threads(2)
    ref = _run(population_kernel(sim.spec), sim, *args[:4], E, 9, *args[4:])
    got = _run(lanes_kernel(sim.spec, 8), sim, *args[:4], E, 9, *args[4:])
    assert _same(ref, got)
    if sim.rule.argmax == "activation":  # saturated outputs tie often: drawn ties, and logs that overflow
        assert (ref[4] == -1).any()


def test_lanes_threads_widths_and_refill(threads):
    """1 vs 2 threads, widths 8 and 6 (chunks of 4 + 2 lanes: no whole vector registers), fewer jobs than lanes."""
    sim = _sim("mc_eq3", 2)  # NS mountain car: episodes of very unequal length
    args = _jobs(sim, 19, seed=3)
    E = 4
    threads(1)
    ref = _run(population_kernel(sim.spec), sim, *args[:4], E, 5, *args[4:])
    steps = ref[1].sum(axis=1)
    assert steps.min() * 2 < steps.max()  # unequal lengths: lanes refill while others run on
    assert (ref[4] > 0).all() and (args[5] > 0).any()  # ties (the first step's), some scripted
    for n in (1, 2):
        threads(n)
        for L in (8, 6):
            assert _same(ref, _run(lanes_kernel(sim.spec, L), sim, *args[:4], E, 5, *args[4:])), (n, L)
    threads(2)
    few = tuple(a[:2] for a in args)  # 2 jobs, 8 lanes: six spare lanes, masked
    assert _same(_run(population_kernel(sim.spec), sim, *few[:4], E, 5, *few[4:]),
                 _run(lanes_kernel(sim.spec, 8), sim, *few[:4], E, 5, *few[4:]))


def test_lanes_edge_cases():
    sim = _sim("mc_eq3", 0)
    W, job_row, job_rule, job_trial, scripts, n_scripts = _jobs(sim, 3, seed=1)
    k, s = lanes_kernel(sim.spec, 8), population_kernel(sim.spec)
    for E in (0, 1):  # no episode: final weights are the initial ones and no ties
        assert _same(_run(s, sim, W, job_row, job_rule, job_trial, E, 1, scripts, n_scripts),
                     _run(k, sim, W, job_row, job_rule, job_trial, E, 1, scripts, n_scripts))
    empty = [a[:0] for a in (job_row, job_rule, job_trial, scripts, n_scripts)]
    _run(k, sim, W, *empty[:3], 2, 1, *empty[3:])  # no job: nothing to do, no error


def test_simulator_drop_in():
    """The kernel replaces population_kernel inside Simulator.run_jobs' call, arguments as they are."""
    sim = _sim("acrobot_eq2", 2)
    W = np.random.default_rng(2).uniform(-1, 1, (5, sim.rule.n_weights))
    ref = sim.run_jobs(W, np.arange(5), np.arange(5), np.zeros(5), 2, seed=4)
    out = new_outputs(5, 2, sim.n_synapses, sim.max_ties)
    lanes_kernel(sim.spec)(sim.task_params, sim.rule_params, W, job_list(np.arange(5), np.arange(5), np.zeros(5)), 2,
                           np.uint64(4), out)
    assert _same(tuple(ref), tuple(out))


def test_lanes_kernel_refuses_what_it_does_not_run():
    spec = KernelSpec.of(plasticrl.make_task("mountain_car"), RuleSettings())
    with pytest.raises(ValueError):
        lanes_kernel(spec, 0)
    with pytest.raises(ValueError, match="rule forms"):
        lanes_kernel(spec._replace(form=6))  # forms 1-5 (Eq. 1/2/3 and the ABCD forms) run on lanes
    with pytest.raises(ValueError, match="unknown task family"):
        lanes_kernel(spec._replace(family=7))


@pytest.mark.parametrize("spec, i", some_slow([("mc_eq3", 0), ("mc_eq3", 2), ("acrobot_eq2", 1), ("acrobot_eq2", 2),
                                               ("cart_pole_eq3", 1), ("cart_pole_eq3", 0)], fast=(5,)))  # the
# default case's kernels (exact and fast lanes, partial cart pole) are the ones test_lanes_byte_identical_to_scalar and
# test_portable_math_scalar_is_lanes_fast compile: one shared specialisation grid, no kernel of its own
def test_lanes_fast_deterministic(spec, i, threads):
    """lanes_fast: the same numbers whatever the threads, the chunking of the job list, the job order
    (hence the lane each job runs in) and the width; close to the exact kernel where both take one branch."""
    sim = _sim(spec, i)
    E = 3
    args = _jobs(sim, 23, seed=11)
    fast = lanes_kernel(sim.spec, 8, fast=True)
    threads(1)
    ref = _run(fast, sim, *args[:4], E, 2, *args[4:])
    threads(2)
    assert _same(ref, _run(fast, sim, *args[:4], E, 2, *args[4:]))
    W, jobs = args[0], args[1:]  # job_row, job_rule, job_trial, scripts, n_scripts

    def run(sel):
        j = [a[sel] for a in jobs]
        return _run(fast, sim, W, *j[:3], E, 2, *j[3:])

    perm = np.random.default_rng(0).permutation(len(jobs[0]))
    assert _same(ref, tuple(x[np.argsort(perm)] for x in run(perm)))
    parts = [run(sl) for sl in (slice(0, 5), slice(5, 6), slice(6, None))]
    assert _same(ref, tuple(np.concatenate([p[f] for p in parts]) for f in range(5)))
    threads(1)
    wide = lanes_kernel(sim.spec, 16, fast=True) if spec == "mc_eq3" and i == 0 else None
    if wide is not None:  # another width: other lane neighbours, the same numbers
        assert _same(ref, _run(wide, sim, *args[:4], E, 2, *args[4:]))
    exact = _run(lanes_kernel(sim.spec, 8), sim, *args[:4], E, 2, *args[4:])
    agree = (exact[1] == ref[1]).all(axis=1) & (exact[4] == ref[4])
    assert agree.any()  # many trials follow the same branch ...
    np.testing.assert_allclose(ref[2][agree], exact[2][agree], rtol=1e-4, atol=1e-4)  # ... up to rounding


@pytest.mark.parametrize("spec, i", some_slow(CASES, fast=[CASES.index(c) for c in (("cart_pole_eq3", 0), ("acrobot_eq2", 0))]))
def test_portable_math_scalar_is_lanes_fast(spec, i, threads):
    """evaluation.math=portable: the scalar kernel with the portable transcendentals (simd.generic's Cephes forms)
    gives lanes_fast's numbers byte for byte, so a wave of few jobs may run on the scalar kernel; through the
    Simulator the lanes (math=portable) and lanes_fast agree too."""
    sim = _sim(spec, i)
    E = 3
    args = _jobs(sim, 21, seed=CASES.index((spec, i)))
    threads(2)
    portable = _run(population_kernel(sim.spec, "portable"), sim, *args[:4], E, 9, *args[4:])
    assert _same(portable, _run(lanes_kernel(sim.spec, 8, fast=True), sim, *args[:4], E, 9, *args[4:]))
    W = args[0]
    by = {(k, m): Simulator(sim.task, sim.rule, max_ties=MAX_TIES, kernel=k, math=m).run(W, 9, E, seed=4, memo=False)
          for k, m in (("lanes", "portable"), ("scalar", "portable"), ("lanes_fast", "libm"))}
    first = by[("lanes", "portable")]
    for r in by.values():
        assert r.returns.tobytes() == first.returns.tobytes() and r.final_weights.tobytes() == first.final_weights.tobytes()


def test_portable_math_is_one_line_checked():
    sim = _sim("mc_eq3", 0)
    from plasticrl.errors import ConfigError

    with pytest.raises(ConfigError, match=r"evaluation.math: must be one of \['libm', 'portable'\]"):
        Simulator(sim.task, sim.rule, math="fast")


def test_fast_transcendentals_error_bound():
    """The bound documented in docs/lanes.md: at most 2 ulp (2.3e-16 absolute) from libm, as the kernels call it."""
    err = approximation_errors(n=200_001)
    for name in ("tanh", "sin", "cos"):
        assert err[name]["max_abs"] <= 2.3e-16 and err[name]["max_ulp"] <= 2.0, (name, err[name])
    x = np.array([0.0, -0.0, 1e-300, -1e-300, 0.5, -30.0, 30.0, np.inf, -np.inf, np.nan])
    t = fast_tanh(x)
    np.testing.assert_allclose(t[:9], _libm(0, x[:9]), rtol=0, atol=2.3e-16)
    assert np.signbit(t[1]) and t[6] == 1.0 and t[5] == -1.0 and np.isnan(t[9])
    assert np.isnan(fast_sin(np.array([np.nan]))[0]) and np.isnan(fast_cos(np.array([np.inf]))[0])


def test_the_default_kernel_is_lanes_and_every_choice_gives_the_scalar_numbers_or_says_so():
    from plasticrl.jobs.common import make_simulator
    from plasticrl.config import compose
    from plasticrl.errors import ConfigError
    from plasticrl.engine.simulate import Simulator

    cfg = compose(["task=acrobot"])
    task = plasticrl.make_task("acrobot", max_steps=200)
    from plasticrl.engine.simulate import DEFAULT_KERNEL

    assert cfg.evaluation.kernel == DEFAULT_KERNEL == "lanes" and make_simulator(cfg, task).kernel == "lanes"
    W = np.random.default_rng(5).uniform(-1, 1, (3, 6))
    a = Simulator(task, kernel="lanes").run(W, 4, 3, seed=9)
    b = Simulator(task, kernel="scalar").run(W, 4, 3, seed=9)
    for x, y in zip(a[:4], b[:4]):
        assert x.tobytes() == y.tobytes()
    with pytest.raises(ConfigError, match=r"^evaluation\.kernel: must be one of"):
        Simulator(task, kernel="simd")


def test_a_wave_of_fewer_jobs_than_lanes_runs_on_the_scalar_kernel():
    """evaluation.kernel=lanes: the kernel is chosen per wave; fewer jobs than lanes take the scalar kernel
    (the same bytes, no masked lanes), lanes_fast never does (its numbers are its own)."""
    from plasticrl.engine.lanes import LANES

    sim = _sim("mc_eq3", 0)
    assert sim.kernel == "lanes"
    assert sim._kernel(LANES - 1) is population_kernel(sim.spec)
    k = sim._kernel(LANES)
    assert k.numba is lanes_kernel(sim.spec, LANES).numba and k.lanes == LANES and not k.fast
    f = Simulator(sim.task, sim.rule, kernel="lanes_fast")._kernel(1)
    assert f.numba is lanes_kernel(sim.spec, LANES, fast=True).numba and f.fast
