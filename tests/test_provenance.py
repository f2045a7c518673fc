"""provenance.jsonl: one line per invocation of a run folder, what it ran on, read back as plain JSON."""

import json
import math
import platform
import subprocess
import sys

import pandas as pd
import pytest

from plasticrl.errors import ConfigError
from plasticrl.runtime.provenance import (PROVENANCE_LOG, git_commit, invocation, libm_fingerprint, machine,
                                  read_provenance)
from plasticrl.report.report import run_machines

NO_FMA = "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F"


def fingerprint_in(env_extra: dict) -> str:
    import os

    code = "from plasticrl.runtime.provenance import libm_fingerprint; print(libm_fingerprint())"
    res = subprocess.run([sys.executable, "-c", code], env={**os.environ, **env_extra}, capture_output=True,
                         text=True, check=True)
    return res.stdout.strip()


def test_the_fingerprint_is_of_the_c_library_the_kernels_call():
    # the same numbers numba's compiled sin/cos/tanh/exp give (both call libm), hashed as the module does
    import hashlib
    import struct

    import numpy as np
    from numba import njit

    @njit
    def four(x):
        return np.sin(x), np.cos(x), np.tanh(x), np.exp(x)

    n = 64
    h = hashlib.sha1()
    xs = [-40.0 + 80.0 * i / n + 1e-3 * math.sqrt(i) for i in range(n)]
    got = [four(x) for x in xs]
    for which in range(4):
        for g in got:
            h.update(struct.pack("<d", g[which]))
    assert h.hexdigest()[:12] == libm_fingerprint(n)
    assert len(libm_fingerprint()) == 12 and libm_fingerprint() == libm_fingerprint()


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc" or "fma" not in machine()["cpu_features"],
                    reason="glibc's math variants by CPU feature: needs glibc on a CPU with FMA")
def test_glibc_picks_other_last_bits_without_fma():
    # the fact the log exists for: the same library on the same inputs, other bits when FMA is masked
    assert fingerprint_in({}) == libm_fingerprint()
    assert fingerprint_in({"GLIBC_TUNABLES": NO_FMA}) != libm_fingerprint()


def test_one_line_per_invocation_and_none_for_a_refused_job(tmp_path):
    with invocation(tmp_path, threads=2):
        pass
    with pytest.raises(KeyboardInterrupt), invocation(tmp_path, threads=None):
        raise KeyboardInterrupt
    with pytest.raises(ConfigError), invocation(tmp_path):  # a bad setting or file: the folder stays as it was
        raise ConfigError("task.max_steps", "must be >= 1")
    lines = read_provenance(tmp_path / PROVENANCE_LOG)
    assert [(x["status"], x["threads"]) for x in lines] == [("ran", 2), ("KeyboardInterrupt", None)]
    for x in lines:
        assert x["libm"] == libm_fingerprint() and x["numba"] == __import__("numba").__version__
        assert x["python"] == platform.python_version()
    assert all(json.loads(raw) == x for raw, x in zip((tmp_path / PROVENANCE_LOG).read_text().splitlines(), lines))


def test_the_line_is_written_when_the_job_starts_and_one_killed_without_a_word_is_marked_killed(tmp_path):
    """kill -9 runs no handler: the line written at the start stays `running`, and the next invocation (which holds
    the directory's lock, so no other one is alive) marks it `killed`; a refused job leaves the log's bytes."""
    path = tmp_path / PROVENANCE_LOG
    with invocation(tmp_path, threads=1):
        assert [x["status"] for x in read_provenance(path)] == ["running"]  # on record while it computes
    left = read_provenance(path) + [{**read_provenance(path)[0], "status": "running", "threads": 7}]  # as a kill -9 leaves it
    path.write_text("".join(json.dumps(x) + "\n" for x in left))
    raw = path.read_bytes()
    with pytest.raises(ConfigError), invocation(tmp_path):
        raise ConfigError("task.max_steps", "must be >= 1")
    assert path.read_bytes() == raw
    with invocation(tmp_path, threads=2):
        pass
    assert [(x["status"], x["threads"]) for x in read_provenance(path)] == [("ran", 1), ("killed", 7), ("ran", 2)]
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    with pytest.raises(ConfigError), invocation(fresh):
        raise ConfigError("task.max_steps", "must be >= 1")
    assert not (fresh / PROVENANCE_LOG).exists()


def test_the_commit_is_the_package_checkouts_or_none(tmp_path):
    head = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                          cwd=__import__("plasticrl").__path__[0])
    expected = head.stdout.strip() if head.returncode == 0 else None
    assert git_commit() == expected
    # a folder no repository tracks (a wheel's site-packages): none, even inside some other repository
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    (tmp_path / "__init__.py").write_text("")
    assert git_commit(tmp_path) is None


@pytest.mark.parametrize("text", ['{"libm": "x"}\nnot json\n', '[1, 2]\n', '{"libm": {"nested": 1}}\n', b"\xff\xfe"])
def test_a_damaged_log_is_one_line_naming_it(tmp_path, text):
    path = tmp_path / PROVENANCE_LOG
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(ConfigError) as err:
        read_provenance(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_run_machines_counts_the_combinations_that_decide_the_numbers(tmp_path):
    base = {**machine(), "started": "2026-01-01T00:00:00+00:00", "status": "ran"}
    for folder, libm in (("a", "aaaaaaaaaaaa"), ("a", "bbbbbbbbbbbb"), ("b", "aaaaaaaaaaaa")):
        (tmp_path / folder).mkdir(exist_ok=True)
        with open(tmp_path / folder / PROVENANCE_LOG, "a") as f:
            f.write(json.dumps({**base, "libm": libm, "host": folder}) + "\n")  # the host does not count
    got = run_machines(tmp_path).set_index("libm")
    assert got.loc["aaaaaaaaaaaa", "invocations"] == 2 and got.loc["aaaaaaaaaaaa", "folders"] == 2
    assert got.loc["bbbbbbbbbbbb", "invocations"] == 1
    assert len(got) == 2
    assert run_machines(tmp_path / "nowhere").empty
    assert isinstance(run_machines(tmp_path), pd.DataFrame)


MACHINE_RUN = """
import hashlib, sys
import numpy as np
from plasticrl.jobs.common import rule_settings
from plasticrl.config import compose
from plasticrl.kernels.envs import build_task
from plasticrl.engine.simulate import Simulator
cfg = compose(["task=acrobot"])
task, rule = build_task(cfg.task, "partial"), rule_settings(cfg)
# 64 random rules from near zero to large: a few of their trials meet an input where glibc's variants part
W = np.random.default_rng(1).standard_normal((64, rule.size(task.n_synapses))) * np.geomspace(0.01, 3, 64)[:, None]
for kernel, math in (("%s", "portable"), ("scalar", "libm")):
    r = Simulator(task, rule, memo=False, kernel=kernel, math=math).run(W, 2, 10, seed=3)
    print(math, hashlib.sha1(r.returns.tobytes() + r.final_weights.tobytes()).hexdigest())
"""


def _run_on(kernel: str, env_extra: dict) -> dict:
    import os

    res = subprocess.run([sys.executable, "-c", MACHINE_RUN % kernel], env={**os.environ, **env_extra},
                         capture_output=True, text=True, timeout=1800)
    assert res.returncode == 0, res.stderr[-2000:]
    return dict(line.split() for line in res.stdout.splitlines())


def test_portable_math_gives_the_same_numbers_under_either_glibc_variant():
    # two "machines": this CPU's glibc math, and glibc's other variant (FMA masked), the portable run on another kernel
    here, there = _run_on("scalar", {}), _run_on("lanes", {"GLIBC_TUNABLES": NO_FMA})
    assert here["portable"] == there["portable"]
    if fingerprint_in({"GLIBC_TUNABLES": NO_FMA}) != libm_fingerprint():  # glibc on an FMA CPU: libm's numbers part
        assert here["libm"] != there["libm"]


CMA_RUN = """
import hashlib, sys
import numpy as np
import plasticrl.optim.cmaes as cm
if sys.argv[1] == "np.exp":
    cm._exp = np.exp  # what (1+1)-CMA took before session 13
rng = np.random.default_rng(0)
es = cm.OnePlusOneCMA(rng.standard_normal((16, 6)), -np.inf, 0.5, 1)
for _ in range(300):
    X = es.ask()
    es.tell(-np.sum((X - 1.0) ** 2, axis=1))
print(hashlib.sha1(es.sigma.tobytes() + es.x.tobytes()).hexdigest())
"""
NO_AVX512_NUMPY = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}


def _cma_on(exp: str, env_extra: dict) -> str:
    import os

    res = subprocess.run([sys.executable, "-c", CMA_RUN, exp], env={**os.environ, **env_extra}, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    return res.stdout.strip()


def test_cma_step_sizes_do_not_follow_numpys_vector_code():
    # numpy's float64 exp is its own vector code on an AVX-512 CPU (elsewhere libm's); (1+1)-CMA takes libm's
    assert _cma_on("libm", {}) == _cma_on("libm", NO_AVX512_NUMPY)
    import numpy._core._multiarray_umath as umath

    if umath.__cpu_features__.get("AVX512_SKX"):  # where numpy has its own exp, np.exp's runs part
        assert _cma_on("np.exp", {}) != _cma_on("np.exp", NO_AVX512_NUMPY)
