"""A lost Ray worker (``-m slow``): a local two-node Ray cluster on 127.0.0.1 that the test starts and stops
itself; a worker process is killed (-9) while it runs a chunk of the population, and the generation still
completes, equal to the local backend."""

import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.slow

RAY = str(Path(sys.executable).parent / "ray")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _procs():
    """``{pid: (ppid, cmdline)}`` of every process."""
    out = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
                out[int(d.name)] = (ppid, (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace"))
            except (OSError, IndexError, ValueError):
                pass
    return out


def _workers_running_a_chunk(temp: str, node_ip_marker: str):
    """Worker processes of *this* cluster's worker node (children of its raylet) running a population chunk."""
    procs = _procs()
    raylets = {p for p, (_, cmd) in procs.items() if "raylet" in cmd.split(" ")[0] and temp in cmd and node_ip_marker in cmd}
    return [p for p, (pp, cmd) in procs.items() if pp in raylets and cmd.startswith("ray::_ray_chunk")]


def _stop(temp: str) -> None:
    """Stop this cluster's processes only (those naming its temp dir, and their children), by PID:
    ``ray stop`` would stop every Ray process of the machine, other people's clusters included."""
    procs = _procs()
    ours = {p for p, (_, cmd) in procs.items() if temp in cmd and p != os.getpid()}
    while True:
        more = {p for p, (pp, _) in procs.items() if pp in ours} - ours
        if not more:
            break
        ours |= more
    for sig in (signal.SIGTERM, signal.SIGKILL):
        for pid in ours:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        time.sleep(1)


@pytest.fixture
def cluster():
    """A head (1 CPU) and one worker node (2 CPUs) on 127.0.0.1, in a temp dir of their own; always stopped."""
    temp = tempfile.mkdtemp(prefix="prl-ray-", dir="/tmp")  # short: Ray's socket paths are length-limited
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    env["RAY_USAGE_STATS_ENABLED"] = "0"
    env["RAY_TMPDIR"] = temp  # not /tmp/ray: its ray_current_cluster file would point others' address=auto here
    common = ["--node-ip-address=127.0.0.1", "--disable-usage-stats"]
    try:
        subprocess.run([RAY, "start", "--head", f"--port={port}", "--num-cpus=1", f"--temp-dir={temp}",
                        "--include-dashboard=false", f"--node-manager-port={_free_port()}",
                        f"--object-manager-port={_free_port()}", *common], check=True, env=env, capture_output=True)
        worker_port = _free_port()
        subprocess.run([RAY, "start", f"--address=127.0.0.1:{port}", "--num-cpus=2", f"--node-manager-port={worker_port}",
                        f"--object-manager-port={_free_port()}", *common], check=True, env=env, capture_output=True)
        yield f"127.0.0.1:{port}", temp, f"--node_manager_port={worker_port}"
    finally:
        import ray

        ray.shutdown()
        _stop(temp)


def test_a_worker_killed_mid_generation_is_retried_and_the_generation_equals_the_local_backend(cluster):
    import ray

    from plasticrl.jobs.evolve import Fitness, LocalBackend, make_backend
    from plasticrl.engine.simulate import Simulator

    from .conftest import compose_cfg, make_task

    address, temp, worker_node = cluster
    sim = Simulator(make_task("acrobot"))
    X = np.random.default_rng(5).uniform(-1, 1, (60, 6))
    cfg = compose_cfg("evaluation.backend=ray", f"ray.address={address}", "ray.chunks=3")
    backend = make_backend(cfg, sim)
    backend(X[:3], 1, 1, 0)  # every worker has the kernels compiled before the generation that loses one
    fitness = Fitness(backend, trials=2, episodes=60, last=10, seed=7, trial=0)
    got = {}
    run = threading.Thread(target=lambda: got.setdefault("f", fitness(X)))
    run.start()
    killed = []
    while not killed and run.is_alive():
        for pid in _workers_running_a_chunk(temp, worker_node):
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)
            break
        time.sleep(0.05)
    run.join()
    assert killed, "the generation ended before a worker could be killed"
    assert killed[0] not in _procs()
    local = Fitness(LocalBackend(sim), trials=2, episodes=60, last=10, seed=7, trial=0)
    np.testing.assert_array_equal(got["f"], local(X))
    print(f"killed worker {killed[0]} mid-generation; the generation completed equal to the local backend")
    ray.shutdown()


def test_a_lost_head_is_one_line_and_the_rerun_resumes_to_the_tables_of_an_uninterrupted_run(cluster, tmp_path, cli_env):
    """The head's GCS killed (-9) mid-training: exit 69 with one line within seconds (not Ray's own exit 1 a
    minute later, with its log lines), the checkpoint intact; the rerun (here on the local backend: the backend
    does not shape the numbers) ends with the tables of an uninterrupted run."""
    import pandas as pd

    from .conftest import CLI, plasticrl

    address, temp, _ = cluster
    run = tmp_path / "run"
    small = ["task=acrobot", "evolution.trials=1", "evolution.generations=6", "task.fitness.trials=2",
             "task.fitness.episodes=5", "evaluation.trials=2", "evaluation.episodes=5", "threads=1", "evaluation.progress=false"]
    env = {**cli_env, "RAY_TMPDIR": temp, "RAY_USAGE_STATS_ENABLED": "0"}
    proc = subprocess.Popen([*CLI, *small, "evaluation.backend=ray", f"ray.address={address}",
                             f"hydra.run.dir={run}"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    while not (run / "checkpoint.npz").exists() and proc.poll() is None:
        time.sleep(0.2)
    assert proc.poll() is None, proc.communicate()
    gcs = [p for p, (_, cmd) in _procs().items() if temp in cmd and "gcs_server" in cmd.split(" ")[0]]
    assert gcs
    for pid in gcs:
        os.kill(pid, signal.SIGKILL)
    t0 = time.monotonic()
    _, err = proc.communicate(timeout=120)
    waited = time.monotonic() - t0
    assert proc.returncode == 69, err
    assert err.strip().splitlines()[-1].startswith("plasticrl: error: ray.address: lost the Ray cluster's head"), err
    assert "Traceback" not in err and waited < 40, (waited, err)
    assert (run / "checkpoint.npz").exists() and not (run / "evolution.parquet").exists()
    for where in (run, tmp_path / "whole"):
        res = plasticrl(*small, f"hydra.run.dir={where}", env=cli_env)
        assert res.returncode == 0, res.stderr
    a, b = (pd.read_parquet(d / "evolution.parquet").drop(columns="wall_s") for d in (run, tmp_path / "whole"))
    pd.testing.assert_frame_equal(a, b)
    pd.testing.assert_frame_equal(pd.read_parquet(run / "online.parquet"), pd.read_parquet(tmp_path / "whole" / "online.parquet"))
    print(f"head lost: exit 69 after {waited:.1f} s, one line; the rerun resumed to the uninterrupted run's tables")
