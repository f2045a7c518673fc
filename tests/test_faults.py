"""Faults a long run meets, on the real command in a subprocess: SIGTERM / SIGINT, two writers on one run
directory, a stale lock after kill -9, a sweep mapping two jobs to one directory."""

import json
import os
import pty
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from plasticrl.runtime.io import load_checkpoint
from plasticrl.runtime.provenance import PROVENANCE_LOG, read_provenance
from plasticrl.runtime.lock import LOCK, LockError, acquire, check_free, release

from .conftest import CLI, plasticrl, some_slow

TINY = ["evaluation.trials=3", "evaluation.episodes=4", "evaluation.progress=false", "threads=1"]
#: long enough that a signal sent after the first checkpoint lands in training (300 generations)
LONG = ["task=mountain_car", "evolution.trials=1", "evolution.generations=300", "optimizer.population=8", *TINY]
def start(*args, env=None):
    return subprocess.Popen([*CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def wait_for(path, proc, deadline_s=600):
    """Until ``path`` exists (the process is then past that point); fails if the process ends first."""
    end = time.monotonic() + deadline_s
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, f"{path} never appeared"
        time.sleep(0.02)


def tables(out):
    evo = pd.read_parquet(out / "evolution.parquet").drop(columns=["wall_s"])
    return evo, pd.read_parquet(out / "online.parquet"), (out / "rule_final.json").read_text()


def assert_same_tables(a, b):
    for x, y in zip(tables(a), tables(b)):
        if isinstance(x, pd.DataFrame):
            pd.testing.assert_frame_equal(x, y)
        else:
            assert x == y


def one_line(stderr):
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


@pytest.fixture(scope="module")
def whole(tmp_path_factory, cli_env):
    """The uninterrupted run that every interrupted one must end equal to."""
    out = tmp_path_factory.mktemp("whole") / "run"
    res = plasticrl(*LONG, f"hydra.run.dir={out}", env=cli_env)
    assert res.returncode == 0, res.stderr
    return out


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), pytest.param(signal.SIGINT, 130, marks=pytest.mark.slow)])
def test_a_signal_in_training_keeps_the_checkpoint_says_where_to_resume_and_the_rerun_ends_equal(
        sig, status, whole, tmp_path, cli_env):
    out = tmp_path / "cut"
    proc = start(*LONG, f"hydra.run.dir={out}", env=cli_env)
    wait_for(out / "checkpoint.npz", proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == status
    line = one_line(err)
    assert line.startswith(f"plasticrl: interrupted by {signal.Signals(sig).name};") and f"kept in {out}" in line
    assert line.endswith("resume with: plasticrl " + " ".join(LONG) + f" hydra.run.dir={out}")
    state = load_checkpoint(out / "checkpoint.npz", "evolution")  # intact: the last finished generation
    assert 1 <= len(state["rows"]) < 300
    assert not (out / "evolution.parquet").exists() and not (out / LOCK).exists()
    res = plasticrl(*LONG, f"hydra.run.dir={out}", env=cli_env)
    assert res.returncode == 0, res.stderr
    assert_same_tables(whole, out)


def test_a_signal_in_testing_keeps_finished_chunks_and_the_rerun_ends_equal(tmp_path, cli_env):
    # without memoisation one thread tests one trial per chunk: 40 chunks, each saved in .partial/
    args = ["agent=rule", "agent.weights=paper", "task=acrobot", "evaluation.memo=false", "evaluation.trials=40",
            "evaluation.episodes=50", "evaluation.progress=false", "threads=1"]
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert plasticrl(*args, f"hydra.run.dir={whole}", env=cli_env).returncode == 0
    proc = start(*args, f"hydra.run.dir={cut}", env=cli_env)
    wait_for(cut / ".partial" / "rule_paper_trials_0_1.parquet", proc)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 130
    assert one_line(err).startswith("plasticrl: interrupted by SIGINT;")
    assert not (cut / "online.parquet").exists()
    chunks = sorted((cut / ".partial").glob("*.parquet"))
    assert 1 <= len(chunks) < 40 and all(len(pd.read_parquet(c)) == 50 for c in chunks)
    res = plasticrl(*args, f"hydra.run.dir={cut}", env=cli_env)
    assert res.returncode == 0, res.stderr
    pd.testing.assert_frame_equal(pd.read_parquet(whole / "online.parquet"), pd.read_parquet(cut / "online.parquet"))


def test_a_signal_in_a_sweep_stops_launching_and_lists_what_finished(tmp_path, cli_env):
    sweep = tmp_path / "sweep"
    args = ["-m", "task=mountain_car", "evolution.trials=1", "evolution.generations=2,300,3", "optimizer.population=8",
            *TINY, f"hydra.sweep.dir={sweep}", "hydra.sweep.subdir=g${evolution.generations}"]
    proc = start(*args, env=cli_env)
    wait_for(sweep / "g300" / "checkpoint.npz", proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 143
    lines = err.strip().splitlines()
    assert "Traceback" not in err and lines[0].startswith("plasticrl: interrupted by SIGTERM;"), err
    assert "the sweep launched no further job; 1 job(s) of" in lines[0] and "resume with: plasticrl -m" in lines[0]
    assert lines[1:] == ["  finished: g2"]
    assert (sweep / "g2" / "online.parquet").exists() and (sweep / "g300" / "INTERRUPTED.txt").exists()
    assert not (sweep / "g3").exists()  # never launched


def test_a_signal_while_a_launchers_workers_run_the_jobs_does_not_say_nothing_was_written(tmp_path):
    """hydra/launcher=local: the jobs run in worker processes, so this process started none itself; the sweep's
    folder says which jobs started (make reproduce at the paper's scale said "nothing was written" here)."""
    from plasticrl.cli import RUNNING, interrupted_lines
    from plasticrl.runtime.faults import Interrupted

    try:
        RUNNING.update(sweep=tmp_path)
        assert "before any job ran; nothing was written" in interrupted_lines(Interrupted(signal.SIGTERM), ["-m"])[0]
        for job in ("cart_pole", "acrobot"):
            (tmp_path / job / ".hydra").mkdir(parents=True)
            (tmp_path / job / ".hydra" / "overrides.yaml").write_text("[]\n")
        lines = interrupted_lines(Interrupted(signal.SIGTERM), ["-m", "task=cart_pole,acrobot"])
    finally:
        RUNNING.clear()
    assert lines == [f"plasticrl: interrupted by SIGTERM; the sweep's jobs ran in the launcher's worker processes: 2 "
                     f"job folder(s) in {tmp_path} (this run's and any earlier run's), each keeping its checkpoint and the tables it finished; the rerun "
                     f"skips what finished and resumes the rest: plasticrl -m task=cart_pole,acrobot"]


def test_a_sweep_job_another_process_runs_is_listed_as_running_not_finished(tmp_path):
    """Two commands on one sweep folder (``make study`` cells started side by side): the interrupted one must
    not list the other's job, still training, as finished."""
    from plasticrl.cli import RUNNING, interrupted_lines
    from plasticrl.runtime.faults import Interrupted

    for job in ("a", "b", "c"):
        (tmp_path / job / ".hydra").mkdir(parents=True)
        (tmp_path / job / ".hydra" / "overrides.yaml").write_text("[]\n")
    (tmp_path / "c" / "INTERRUPTED.txt").write_text("SIGTERM\n")
    fd = acquire(tmp_path / "b")
    try:
        RUNNING.update(last=tmp_path / "c", root=tmp_path)
        lines = interrupted_lines(Interrupted(signal.SIGTERM), ["-m", "seed=0,1,2"])
    finally:
        release(tmp_path / "b", fd)
        RUNNING.clear()
    assert "1 job(s) of" in lines[0], lines
    assert lines[1:] == ["  finished: a", "  running in another process: b"]


def test_a_second_writer_is_refused_at_once_naming_the_holder(tmp_path, cli_env):
    out = tmp_path / "run"
    endless = [a.replace("generations=300", "generations=1000000") for a in LONG]  # still training when refused
    first = start(*endless, f"hydra.run.dir={out}", env=cli_env)
    try:
        wait_for(out / "checkpoint.npz", first)
        listing = lambda: sorted(p.name for p in out.iterdir() if not p.name.endswith(".tmp"))  # noqa: E731  (the first's writes in flight)
        before = listing()
        res = plasticrl(*endless, f"hydra.run.dir={out}", env=cli_env)
        assert res.returncode == 2
        line = one_line(res.stderr)
        assert line.startswith(f"plasticrl: error: hydra.run.dir: {out} is in use by PID {first.pid} on host "
                               f"{socket.gethostname()} since ")
        assert listing() == before
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=600)
    assert first.returncode == 143


def test_a_stale_lock_after_kill_9_is_taken_over_with_a_warning_and_the_run_resumes(whole, tmp_path, cli_env):
    out = tmp_path / "cut"
    proc = start(*LONG, f"hydra.run.dir={out}", env=cli_env)
    wait_for(out / "checkpoint.npz", proc)
    proc.kill()  # SIGKILL: no handler runs, the lock file stays behind
    proc.communicate(timeout=600)
    held = json.loads((out / LOCK).read_text())
    assert held["pid"] == proc.pid and held["host"] == socket.gethostname()
    assert [x["status"] for x in read_provenance(out / PROVENANCE_LOG)] == ["running"]  # its machine is on record
    res = plasticrl(*LONG, f"hydra.run.dir={out}", env=cli_env)
    assert res.returncode == 0, res.stderr
    warning = one_line(res.stderr)
    assert warning == (f"plasticrl: warning: {out}: taking over the stale lock of PID {proc.pid} on host "
                       f"{held['host']} since {held['since']} ({held['command']}): no such process")
    assert not (out / LOCK).exists()
    assert [x["status"] for x in read_provenance(out / PROVENANCE_LOG)] == ["killed", "ran"]
    assert_same_tables(whole, out)


def test_the_lock_in_process(tmp_path):
    fd = acquire(tmp_path)
    try:
        with pytest.raises(LockError, match=f"in use by PID {os.getpid()}"):
            check_free(tmp_path)
        with pytest.raises(LockError, match="hydra.run.dir: "):
            acquire(tmp_path)
    finally:
        release(tmp_path, fd)
    check_free(tmp_path)  # free again
    release(tmp_path, acquire(tmp_path))


def test_a_sweep_mapping_two_jobs_to_one_directory_is_refused_at_the_precheck(tmp_path, cli_env):
    sweep = tmp_path / "sweep"
    res = plasticrl("-m", "agent=rule", "agent.weights=paper", "task=acrobot", "seed=0,1", *TINY,
                    f"hydra.sweep.dir={sweep}", "hydra.sweep.subdir=same", env=cli_env)
    assert res.returncode == 2
    line = one_line(res.stderr)
    assert line == (f"plasticrl: error: hydra.sweep.subdir: sweep jobs agent=rule agent.weights=paper task=acrobot seed=0 "
                    f"{' '.join(TINY)} and agent=rule agent.weights=paper task=acrobot seed=1 {' '.join(TINY)} would both "
                    f"write {sweep / 'same'}; give every job its own directory (a subdir naming each swept key)")
    assert not sweep.exists()


# --- a full or read-only disk while a table, a rule or the checkpoint is written ---------------------------------

#: Run the real command with a fault at the n-th write of one file: ``full`` fills the run's (small, real)
#: filesystem just before that write, so the disk itself refuses it; ``readonly`` makes that write fail as a
#: read-only disk does (EROFS, injected: a filesystem with files open for writing cannot be remounted read-only).
FAULTY = '''
import errno, os, subprocess
from pathlib import Path
import plasticrl.runtime.io as io
target, nth, mode = os.environ["FAULT_FILE"], int(os.environ["FAULT_NTH"]), os.environ["FAULT_MODE"]
real, seen = io.atomic_write, [0]

def fill(disk):  # dd stops when the disk is full
    subprocess.run(["dd", "if=/dev/zero", f"of={Path(disk) / 'filler'}", "bs=64k"], capture_output=True)

def refuse(tmp):
    raise OSError(errno.EROFS, os.strerror(errno.EROFS), tmp)

def faulty(path, write):
    if Path(path).name == target:
        seen[0] += 1
        if seen[0] == nth:
            if mode == "full":
                fill(os.environ["FAULT_DISK"])
            else:
                write = refuse
    return real(path, write)

io.atomic_write = faulty
from plasticrl.cli import main
main()
'''


@pytest.fixture
def small_disk(tmp_path):
    """A 4 MiB tmpfs of its own (needs root); skipped where it cannot be mounted."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(disk)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here (not root?)")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=True)


SHORT = ["task=mountain_car", "evolution.trials=1", "evolution.generations=3", "optimizer.population=8", *TINY]
#: (the file whose write fails, which write of it, the files written before it that must stay readable)
WRITES = [("checkpoint.npz", 3, []), ("evolution.parquet", 1, []), ("rule_final.json", 1, ["evolution.parquet", "rule_gen0.json"]),
          ("online.parquet", 1, ["evolution.parquet", "rule_gen0.json", "rule_final.json"])]


@pytest.fixture(scope="module")
def short_whole(tmp_path_factory, cli_env):
    out = tmp_path_factory.mktemp("short") / "run"
    assert plasticrl(*SHORT, f"hydra.run.dir={out}", env=cli_env).returncode == 0
    return out


def _disk_fault(out, name, nth, mode, disk, cli_env):
    env = dict(cli_env, FAULT_FILE=name, FAULT_NTH=str(nth), FAULT_MODE=mode, FAULT_DISK=str(disk))
    res = subprocess.run([sys.executable, "-c", FAULTY, *SHORT, f"hydra.run.dir={out}"], capture_output=True, text=True,
                         env=env, timeout=3600)
    assert res.returncode == 74, res.stderr
    reason = "No space left on device" if mode == "full" else "Read-only file system"
    assert one_line(res.stderr) == (f"plasticrl: error: {out / name}: cannot write: {reason}; the files written before are "
                                    f"intact, free space (or make the disk writable) and rerun the same command to resume")


def _intact_then_resumed(out, name, earlier, disk, short_whole, cli_env):
    state = load_checkpoint(out / "checkpoint.npz", "evolution")
    assert len(state["rows"]) == (2 if name == "checkpoint.npz" else 3)  # the last checkpoint that was written
    for f in earlier:
        (pd.read_parquet if f.endswith(".parquet") else lambda p: json.loads(p.read_text()))(out / f)
    assert not (out / name).exists() or name == "checkpoint.npz"
    assert not list(out.glob(".*.tmp")), list(out.iterdir())
    (disk / "filler").unlink(missing_ok=True)
    res = plasticrl(*SHORT, f"hydra.run.dir={out}", env=cli_env)
    assert res.returncode == 0, res.stderr
    assert_same_tables(short_whole, out)


@pytest.mark.parametrize("name, nth, earlier", some_slow(WRITES, fast=(0, 3)))
def test_a_full_disk_while_writing_one_line_earlier_files_intact_rerun_resumes(name, nth, earlier, small_disk, short_whole,
                                                                               cli_env):
    out = small_disk / "run"
    _disk_fault(out, name, nth, "full", small_disk, cli_env)
    _intact_then_resumed(out, name, earlier, small_disk, short_whole, cli_env)


@pytest.mark.parametrize("name, nth, earlier", some_slow(WRITES, fast=(2,)))
def test_a_read_only_disk_while_writing_one_line_earlier_files_intact_rerun_resumes(name, nth, earlier, tmp_path,
                                                                                    short_whole, cli_env):
    out = tmp_path / "run"
    _disk_fault(out, name, nth, "readonly", tmp_path, cli_env)
    _intact_then_resumed(out, name, earlier, tmp_path, short_whole, cli_env)


@pytest.mark.parametrize("ro", [True, False], ids=["read-only", "full"])
def test_a_run_directory_on_a_read_only_or_full_disk_is_refused_before_anything_is_written(ro, small_disk, cli_env):
    if ro:
        subprocess.run(["mount", "-o", "remount,ro", str(small_disk)], check=True)
    else:  # dd stops when the disk is full
        subprocess.run(["dd", "if=/dev/zero", f"of={small_disk / 'filler'}", "bs=64k"], capture_output=True)
    before = sorted(p.name for p in small_disk.iterdir())
    res = plasticrl(*SHORT, f"hydra.run.dir={small_disk / 'run'}", env=cli_env)
    assert res.returncode == 2
    line = one_line(res.stderr)
    assert line.startswith(f"plasticrl: error: hydra.run.dir: {small_disk / 'run'}")
    assert ("is not writable" if ro else "is full") in line
    assert sorted(p.name for p in small_disk.iterdir()) == before


# --- damaged files in a run directory: one line naming the file, never a traceback ------------------------------

def _truncate(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _garbage(path):
    path.write_bytes(b"\x00garbage\xff" * 10)


def _bad_json_part(path):  # a valid .npz whose JSON part is not JSON
    import numpy as np

    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["__json__"] = np.frombuffer(b'{"schema": 1, "kind": "evol', dtype=np.uint8)
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


#: (the file, what damages it, whether the run's tables are removed first so that the rerun must read it)
DAMAGES = [("online.parquet", _truncate, False), ("evolution.parquet", _garbage, False),
           ("checkpoint.npz", _truncate, True), ("checkpoint.npz", _bad_json_part, True),
           (".partial/rule_gen0_trials_0_3.parquet", _truncate, "partial")]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    from plasticrl.api import compose_job, run_config

    cfg = compose_job(SHORT)
    out = tmp_path_factory.mktemp("finished") / "run"
    run_config(cfg.copy(), out)
    return out, cfg


@pytest.mark.parametrize("name, damage, unfinish", DAMAGES, ids=[f"{d[0]}-{d[1].__name__}" for d in DAMAGES])
def test_a_damaged_file_in_a_run_directory_is_one_line_naming_it(name, damage, unfinish, finished, tmp_path):
    import shutil

    from plasticrl.api import run_config
    from plasticrl.errors import ConfigError
    from plasticrl.runtime.io import online_frame, write_parquet

    src, cfg = finished
    out = tmp_path / "run"
    shutil.copytree(src, out)
    if unfinish:
        for f in ("online.parquet", "evolution.parquet"):
            (out / f).unlink()
    if unfinish == "partial":  # a test chunk saved by an interrupted testing phase
        import numpy as np

        write_parquet(online_frame("rule_gen0", "mountain_car", np.zeros((3, 4)), np.ones((3, 4))), out / name)
    damage(out / name)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    with pytest.raises(ConfigError) as err:
        run_config(cfg.copy(), out)
    message = str(err.value)
    assert str(out / name) in message and "\n" not in message
    assert "delete it" in message
    assert all(p.read_bytes() == b for p, b in before.items())  # nothing there was changed


def test_a_damaged_table_on_the_command_line_is_one_line_status_2(finished, tmp_path, cli_env):
    import shutil

    out = tmp_path / "run"
    shutil.copytree(finished[0], out)
    _truncate(out / "online.parquet")
    res = plasticrl(*SHORT, f"hydra.run.dir={out}", env=cli_env)
    assert res.returncode == 2
    assert one_line(res.stderr) == (f"plasticrl: error: {out / 'online.parquet'}: is not a readable parquet table "
                                    f"(ArrowInvalid); delete it and rerun the same command to recompute it")


@pytest.mark.parametrize("damage", [_truncate, pytest.param(_garbage, marks=pytest.mark.slow)])
def test_a_damaged_rule_file_is_one_line_naming_it(damage, finished, tmp_path, cli_env):
    rule = tmp_path / "rule_final.json"
    rule.write_bytes((finished[0] / "rule_final.json").read_bytes())
    damage(rule)
    res = plasticrl("agent=rule", f"agent.weights={rule}", "task=mountain_car", *TINY, f"hydra.run.dir={tmp_path / 'r'}",
                    env=cli_env)
    assert res.returncode == 2
    line = one_line(res.stderr)
    assert line.startswith(f"plasticrl: error: agent.weights: '{rule}' is not a rule file")
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_written_files_get_the_mode_open_gives_them_not_mkstemps_private_one(mask, tmp_path):
    """Tables, rules and logs are written to a temporary file and renamed; they end with the mode a plain open()
    gives under the same umask (a group sharing a run folder can read them), not mkstemp's 0600."""
    import stat

    import numpy as np

    from plasticrl.runtime.io import online_frame, write_parquet, write_text

    old = os.umask(mask)
    try:
        with open(tmp_path / "plain.txt", "w") as fh:
            fh.write("x")
        write_parquet(online_frame("rule_final", "mountain_car", np.zeros((1, 2)), np.ones((1, 2), dtype=np.int64)),
                      tmp_path / "online.parquet")
        write_text(tmp_path / "part.json", "{}\n")
    finally:
        os.umask(old)
    want = stat.S_IMODE((tmp_path / "plain.txt").stat().st_mode)
    assert want == 0o666 & ~mask
    assert [stat.S_IMODE((tmp_path / f).stat().st_mode) for f in ("online.parquet", "part.json")] == [want, want]


# -- the default display on: the path a user takes (the progress line open on stderr when the signal lands) --

#: the installed console script itself, as a user runs it (its early signal handlers apply to it alone)
SCRIPT = Path(sys.executable).with_name("plasticrl")


def start_shown(args, how, env):
    """Start the console script with the progress display on (the default) and stderr a pipe or a pty; a thread
    reads stderr as it comes. Returns ``(proc, read)``: ``read()`` is everything written to stderr so far."""
    cmd = [str(SCRIPT)] if SCRIPT.exists() else list(CLI)
    got, lock = [], threading.Lock()
    if how == "pty":
        master, slave = pty.openpty()
        proc = subprocess.Popen([*cmd, *args], stdout=subprocess.DEVNULL, stderr=slave, env=env)
        os.close(slave)
        source = lambda: os.read(master, 4096)  # noqa: E731
    else:
        proc = subprocess.Popen([*cmd, *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
        source = lambda: os.read(proc.stderr.fileno(), 4096)  # noqa: E731

    def pump():
        while True:
            try:
                chunk = source()
            except OSError:  # the pty's other end closed
                return
            if not chunk:
                return
            with lock:
                got.append(chunk)

    reader = threading.Thread(target=pump, daemon=True)
    reader.start()

    def read(final=False):
        if final:
            reader.join(timeout=60)
        with lock:
            return b"".join(got).decode(errors="replace").replace("\r\n", "\n")
    return proc, read


def signal_once_shown(proc, read, prefix, sig, deadline_s=600):
    """Send ``sig`` once a progress line starting ``prefix`` is on stderr (drawn, so open); the stderr text."""
    end = time.monotonic() + deadline_s
    while f"\r{prefix}" not in read():
        assert proc.poll() is None, read(final=True)
        assert time.monotonic() < end, "the progress line never appeared"
        time.sleep(0.02)
    proc.send_signal(sig)
    proc.wait(timeout=600)
    return read(final=True)


def after_the_progress_line(err):
    """What stderr says once the progress line is ended: it must end with a newline of its own, so the message
    starts a line; the lines after it, with no traceback."""
    assert "Traceback" not in err and "Error" not in err, err
    drawn, _, said = err.rpartition("    \n")  # a progress line ends with its padding, then end_line's newline
    assert drawn.lstrip().startswith("\r") or drawn.startswith("\r"), err
    return said.strip().split("\n")


#: training long enough to be drawn: a few seconds of generations after the first checkpoint
SHOWN = ["task=mountain_car", "evolution.trials=1", "evolution.generations=300", "optimizer.population=8",
         "evaluation.trials=3", "evaluation.episodes=4", "threads=1"]


@pytest.fixture(scope="module")
def whole_shown(tmp_path_factory, cli_env):
    out = tmp_path_factory.mktemp("whole_shown") / "run"
    res = plasticrl(*SHOWN, "evaluation.progress=false", f"hydra.run.dir={out}", env=cli_env)
    assert res.returncode == 0, res.stderr
    return out


@pytest.mark.parametrize("how", ["pipe", "pty"])
def test_sigterm_in_training_under_the_default_display_is_one_line_and_the_rerun_ends_equal(
        how, whole_shown, tmp_path, cli_env):
    out = tmp_path / "cut"
    proc, read = start_shown([*SHOWN, f"hydra.run.dir={out}"], how, cli_env)
    err = signal_once_shown(proc, read, "evolving ", signal.SIGTERM)
    assert proc.returncode == 143, err
    lines = after_the_progress_line(err)
    assert len(lines) == 1 and lines[0].startswith("plasticrl: interrupted by SIGTERM;"), err
    assert f"kept in {out}" in lines[0]
    res = plasticrl(*SHOWN, f"hydra.run.dir={out}", env=cli_env)  # the rerun, display on, resumes
    assert res.returncode == 0, res.stderr
    assert_same_tables(whole_shown, out)


@pytest.mark.parametrize("how", ["pipe", "pty"])
def test_sigterm_in_testing_under_the_default_display_is_one_line_and_the_rerun_ends_equal(how, tmp_path, cli_env):
    # long enough that the signal lands in the phase: 12,000 episodes of 1,000 steps (Table 4's mountain car rule
    # does not reach the goal under the default reading), about 2 s here; acrobot's 2,000 short episodes ended
    # before the signal on a fast, idle machine (the rerun then found online.parquet written)
    args = ["agent=rule", "agent.weights=paper", "task=mountain_car", "evaluation.memo=false", "evaluation.trials=40",
            "evaluation.episodes=300", "threads=1"]
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert plasticrl(*args, "evaluation.progress=false", f"hydra.run.dir={whole}", env=cli_env).returncode == 0
    proc, read = start_shown([*args, f"hydra.run.dir={cut}"], how, cli_env)
    err = signal_once_shown(proc, read, "testing ", signal.SIGTERM)
    assert proc.returncode == 143, err
    lines = after_the_progress_line(err)
    assert len(lines) == 1 and lines[0].startswith("plasticrl: interrupted by SIGTERM;"), err
    assert not (cut / "online.parquet").exists()
    res = plasticrl(*args, f"hydra.run.dir={cut}", env=cli_env)
    assert res.returncode == 0, res.stderr
    pd.testing.assert_frame_equal(pd.read_parquet(whole / "online.parquet"), pd.read_parquet(cut / "online.parquet"))


def test_an_error_said_while_the_progress_line_is_open_starts_a_line_of_its_own(capsys):
    from plasticrl.cli import say
    from plasticrl.runtime.progress import Progress

    bar = Progress("evolving cosyne on mountain_car: generations", 10)
    bar.shown -= 2.0  # as if a second had passed since the last draw
    bar.update(3)
    say("evolution.trials: must be a positive integer")
    err = capsys.readouterr().err
    assert err.startswith("\revolving cosyne on mountain_car: generations 3/10")
    assert err.endswith("    \nplasticrl: error: evolution.trials: must be a positive integer\n")
    say("again")  # the line is closed now: no blank line before the next message
    assert capsys.readouterr().err == "plasticrl: error: again\n"
