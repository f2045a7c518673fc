"""The ``plasticrl`` command end to end, as a subprocess: outputs, determinism, and bad input."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from .conftest import plasticrl

TINY = ["evaluation.trials=3", "evaluation.episodes=4", "evaluation.progress=false"]


def test_rule_run_writes_online_parquet_same_for_1_and_2_threads(tmp_path, cli_env):
    frames = []
    for threads in (1, 2):
        out = tmp_path / f"t{threads}"
        res = plasticrl("agent=rule", "agent.weights=paper", "task=acrobot", f"threads={threads}", *TINY,
                        f"hydra.run.dir={out}", env=cli_env)
        assert res.returncode == 0, res.stderr
        assert "paper, Table 2 rule_final: -74" in res.stdout
        frames.append(pd.read_parquet(out / "online.parquet"))
    df = frames[0]
    assert list(df.columns) == ["agent", "task", "trial", "episode", "return", "steps", "seed", "run"]
    assert len(df) == 12 and set(df["agent"]) == {"rule_paper"} and isinstance(df["agent"].dtype, pd.CategoricalDtype)
    pd.testing.assert_frame_equal(frames[0], frames[1])


def test_the_one_job_of_a_command_is_validated_once_and_runs_as_a_fresh_validation_would(tmp_path, monkeypatch):
    """The command line's check prepares the job; Hydra's task function composes the config again and takes that
    job when the two configs are equal, instead of preparing it a second time. The run's tables are those of a
    job prepared afresh (the Python API's path)."""
    import plasticrl.api
    from plasticrl import cli
    from plasticrl.jobs import experiment

    calls = []
    real = experiment.prepare
    monkeypatch.setattr(experiment, "prepare", lambda cfg: (calls.append(1), real(cfg))[1])
    monkeypatch.setattr(plasticrl.api, "prepare", experiment.prepare)
    args = ["agent=rule", "agent.weights=paper", "task=acrobot", "threads=1", *TINY]
    monkeypatch.setattr(sys, "argv", ["plasticrl", *args, f"hydra.run.dir={tmp_path / 'cli'}"])
    cli.main()
    assert len(calls) == 1 and cli.PREPARED == {}
    plasticrl.api.run_config(plasticrl.api.compose_job(args), tmp_path / "api")
    assert len(calls) == 2
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "cli" / "online.parquet"),
                                  pd.read_parquet(tmp_path / "api" / "online.parquet"))


def test_evolve_then_test_saved_rule(tmp_path, cli_env):
    out = tmp_path / "evo"
    res = plasticrl("task=mountain_car", "evolution.trials=2", "evolution.generations=3", "optimizer.population=12",
                    *TINY, f"hydra.run.dir={out}", env=cli_env)
    assert res.returncode == 0, res.stderr
    evo = pd.read_parquet(out / "evolution.parquet")
    assert list(evo.columns)[:8] == ["task", "trial", "generation", "best", "mean", "worst", "best_ever", "evaluations"]
    assert len(evo) == 6 and (evo["evaluations"] == 12).all() and (evo["best"] >= evo["worst"]).all()
    online = pd.read_parquet(out / "online.parquet")
    assert set(online["agent"]) == {"rule_gen0", "rule_final"}
    rule = json.loads((out / "rule_final.json").read_text())
    assert rule["fitness"] == pytest.approx(evo["best_ever"].max())
    again = tmp_path / "again"
    res = plasticrl("agent=rule", f"agent.weights={out / 'rule_final.json'}", "task=mountain_car", *TINY,
                    f"hydra.run.dir={again}", env=cli_env)
    assert res.returncode == 0, res.stderr
    tested = pd.read_parquet(again / "online.parquet")
    ours = online[online["agent"] == "rule_final"]
    np.testing.assert_array_equal(tested["return"].to_numpy(), ours["return"].to_numpy())


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("files")
    (d / "malformed.json").write_text("{not json")
    (d / "short.json").write_text(json.dumps({"form": 3, "weights": [0.1, 0.2, 0.3, 0.4, 0.5]}))
    return d


BAD = [
    (["task=nope"], "task: unknown choice 'nope'; allowed:"),
    (["agent=rule", "evaluation.trials=-3"], "evaluation.trials: must be an integer >= 1, got -3"),
    (["agent=rule", "evaluation.episodes=0"], "evaluation.episodes: must be an integer >= 1"),
    (["agent=rule", "agent.weights=paper", "rule=eq1", "rule.window=0"], "rule.window: must be an integer >= 1"),
    (["agent=rule", "agent.weights={d}/missing.json"], "agent.weights: no rule file at"),
    (["agent=rule", "agent.weights={d}/malformed.json"], "agent.weights:"),
    (["agent=rule", "agent.weights={d}/short.json"], "agent.weights:"),
    (["optimizer.population=2"], "optimizer.population"),
    (["optimizer.mutation_prob=1.5"], "optimizer.mutation_prob"),
    (["optimizer.mutation_scale=-1"], "optimizer.mutation_scale"),
    (["observability=half"], "observability: must be one of"),
    (["evaluation.trails=3"], "evaluation.trails"),
    (["agent=rule", "agent.weights=paper", "policy.output=softmax"], "policy.output: must be one of ['tanh', 'winner', 'onehot']"),
    (["task=gym", "task.id=Pendulum-v1", "policy.hidden=[0]"], "policy.hidden: must be a list of hidden layer sizes"),
    (["task=mountain_car", "policy.hidden=[8]"], "policy.hidden: runs on task=gym"),
]


@pytest.mark.parametrize("args, message", BAD)
def test_bad_input_one_line_error_nothing_touched(args, message, bad_files, tmp_path, cli_env):
    earlier = tmp_path / "earlier"
    earlier.mkdir()
    (earlier / "online.parquet").write_bytes(b"earlier results")
    args = [a.format(d=bad_files) for a in args]
    res = plasticrl(*args, f"hydra.run.dir={earlier}", env=cli_env)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("plasticrl: error: ")
    assert message in lines[0]
    assert sorted(p.name for p in earlier.iterdir()) == ["online.parquet"]
    assert (earlier / "online.parquet").read_bytes() == b"earlier results"


def test_parallel_sweep_gives_every_job_its_own_directory(tmp_path, cli_env):
    sweep = tmp_path / "sweep"
    res = plasticrl("-m", "hydra/launcher=local", "agent=rule", "agent.weights=paper", "task=mountain_car,acrobot",
                    "seed=0,1", "threads=1", *TINY, f"hydra.sweep.dir={sweep}", env=cli_env)
    assert res.returncode == 0, res.stderr[-2000:]
    found = sorted(p.relative_to(sweep).parts[:2] + (p.parent.name,) for p in sweep.rglob("online.parquet"))
    assert len(found) == 4 and len(set(found)) == 4
    tasks = {pd.read_parquet(p)["task"].iloc[0] for p in sweep.rglob("online.parquet")}
    assert tasks == {"mountain_car", "acrobot"}


def test_a_sweep_with_a_bad_element_launches_nothing(tmp_path, cli_env):
    sweep = tmp_path / "sweep"
    res = plasticrl("-m", "agent=rule", "agent.weights=paper", "task=mountain_car,acrobot", "evaluation.trials=2,-1",
                    *TINY[1:], f"hydra.sweep.dir={sweep}", env=cli_env)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "evaluation.trials: must be an integer >= 1, got -1" in lines[0] and "sweep job" in lines[0]
    assert not sweep.exists()  # not one job ran


def test_a_sweep_lists_the_jobs_that_failed_while_running(tmp_path, cli_env):
    sweep = tmp_path / "sweep"
    # seed=1's job directory already holds a foreign checkpoint: found only when that job runs
    job = sweep / "s1"
    job.mkdir(parents=True)
    (job / "checkpoint.npz").write_bytes(b"not a checkpoint")
    res = plasticrl("-m", "task=mountain_car", "seed=0,1", "evolution.trials=1", "evolution.generations=1",
                    "optimizer.population=8", *TINY, f"hydra.sweep.dir={sweep}", "hydra.sweep.subdir=s${seed}",
                    env=cli_env)
    assert res.returncode == 1, res.stderr[-2000:]
    assert "sweep: 2 job(s)" in res.stdout and ", 1 failed" in res.stdout
    assert "failed: s1: checkpoint:" in res.stdout
    assert (sweep / "s0" / "online.parquet").exists()


def test_summary_lines_also_go_to_the_run_log(tmp_path, cli_env):
    out = tmp_path / "run"
    res = plasticrl("agent=rule", "agent.weights=paper", "task=acrobot", *TINY, f"hydra.run.dir={out}", env=cli_env)
    assert res.returncode == 0, res.stderr
    log = (out / "plasticrl.log").read_text()
    assert "rule_paper on acrobot: mean return over the last" in log and f"wrote {out / 'online.parquet'}" in log


CRAFTED = '''
import pickle, numpy as np, pathlib
class Boom:
    def __reduce__(self):
        return (pathlib.Path.write_text, (pathlib.Path({marker!r}), "pwned"))
np.savez({path!r}, evil=np.array([Boom()], dtype=object))
pathlib.Path({pkl!r}).write_bytes(pickle.dumps(Boom()))
'''


@pytest.mark.parametrize("name", ["checkpoint.npz", "checkpoint.pkl"])
def test_a_crafted_checkpoint_runs_no_code(tmp_path, cli_env, name):
    out = tmp_path / "run"
    out.mkdir()
    marker = tmp_path / "pwned.txt"
    code = CRAFTED.format(marker=str(marker), path=str(out / "checkpoint.npz"), pkl=str(tmp_path / "evil.pkl"))
    subprocess.run([sys.executable, "-c", code], check=True)
    assert not marker.exists()
    if name == "checkpoint.pkl":  # the old pickle format: refused without being opened
        (out / "checkpoint.npz").unlink()
        (out / "checkpoint.pkl").write_bytes((tmp_path / "evil.pkl").read_bytes())
    res = plasticrl("task=mountain_car", "evolution.trials=1", "evolution.generations=1", "optimizer.population=8", *TINY,
                    f"hydra.run.dir={out}", env=cli_env)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("plasticrl: error: ") and "checkpoint" in lines[0], lines
    assert not marker.exists()  # nothing in the file was executed
    assert not (out / "evolution.parquet").exists()


def test_frames_of_two_seeds_pooled_keep_their_runs_apart(tmp_path, cli_env):
    from plasticrl.analysis.stats import per_trial_means

    frames = []
    for seed in (0, 1):
        out = tmp_path / f"s{seed}"
        res = plasticrl("task=acrobot", "evolution.trials=1", "evolution.generations=1", "optimizer.population=8",
                        f"seed={seed}", *TINY, f"hydra.run.dir={out}", env=cli_env)
        assert res.returncode == 0, res.stderr
        frames.append(pd.read_parquet(out / "online.parquet"))
    assert frames[0]["run"].iloc[0] != frames[1]["run"].iloc[0] and set(frames[1]["seed"]) == {1}
    pooled = per_trial_means(pd.concat(frames, ignore_index=True), last=4)
    apart = pd.concat([per_trial_means(f, last=4) for f in frames], ignore_index=True)
    assert len(pooled) == 2 * 2 * 3  # 2 runs x 2 agents x 3 trials: trial k of seed 0 never meets trial k of seed 1
    key = ["seed", "agent", "trial"]
    a = pooled.astype({"agent": str}).sort_values(key)["mean_return"].to_numpy()
    b = apart.astype({"agent": str}).sort_values(key)["mean_return"].to_numpy()
    np.testing.assert_array_equal(a, b)


STUDY_TINY = ["evolution.trials=1", "evolution.generations=2", "optimizer.population=8", *TINY]


def test_study_sweeps_without_dash_m_one_folder_per_cell_and_skips_what_is_done(tmp_path, cli_env):
    sweep = tmp_path / "study"
    args = ("+experiment=study", "task=mountain_car", "+reading=default,input_major", "seed=0,1", *STUDY_TINY,
            f"hydra.sweep.dir={sweep}")
    res = plasticrl(*args, env=cli_env)
    assert res.returncode == 0, res.stderr[-2000:]
    cells = sorted(str(p.parent.relative_to(sweep)) for p in sweep.rglob("online.parquet"))
    assert cells == ["mountain_car/default/s0", "mountain_car/default/s1",
                     "mountain_car/input_major/s0", "mountain_car/input_major/s1"]
    # the sweep ends with the study's tables: one row per cell, each with the command that makes it
    summary = pd.read_csv(sweep / "cells.csv")
    assert len(summary) == 4 and (sweep / "study.md").exists()
    row = summary[(summary["reading"] == "input_major") & (summary["seed"] == 1)].iloc[0]
    assert row["command"].split() == ["plasticrl", "task=mountain_car", "+reading=input_major", "seed=1",
                                      *(o for o in STUDY_TINY if not o.startswith("evaluation.progress"))]
    assert row["scale"] == "1 x 2, 3 test trials"
    # a cell is the plain command: the same run id, the same numbers
    plain = tmp_path / "plain"
    res1 = plasticrl("task=mountain_car", "policy.order=input", "seed=1", *STUDY_TINY, f"hydra.run.dir={plain}", env=cli_env)
    assert res1.returncode == 0, res1.stderr[-2000:]
    pd.testing.assert_frame_equal(pd.read_parquet(plain / "online.parquet"),
                                  pd.read_parquet(sweep / "mountain_car/input_major/s1/online.parquet"))
    # rerun: every cell is done, nothing is simulated, the tables stay as they were
    before = {p: p.stat().st_mtime_ns for p in sweep.rglob("*.parquet")}
    other = {**cli_env, "GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F"}  # glibc's other math variant
    res2 = plasticrl(*args, env=other)
    assert res2.returncode == 0, res2.stderr[-2000:]
    assert res2.stdout.count("done earlier") == 4
    assert {p: p.stat().st_mtime_ns for p in sweep.rglob("*.parquet")} == before
    # each cell logged both invocations, with what they ran on; the report counts the combinations
    from plasticrl.runtime.provenance import read_provenance
    from plasticrl.report.report import run_machines

    logs = [read_provenance(p) for p in sorted(sweep.rglob("provenance.jsonl"))]
    assert len(logs) == 4 and all([x["status"] for x in log] == ["ran", "ran"] for log in logs)
    assert all(log[1]["glibc_tunables"] == other["GLIBC_TUNABLES"] for log in logs)
    prints = {x["libm"] for log in logs for x in log}
    assert list(run_machines(sweep)["invocations"]) == ([4, 4] if len(prints) == 2 else [8])


def test_study_with_a_bad_reading_launches_nothing(tmp_path, cli_env):
    sweep = tmp_path / "study"
    res = plasticrl("+experiment=study", "task=mountain_car", "+reading=default,nope", *STUDY_TINY,
                    f"hydra.sweep.dir={sweep}", env=cli_env)
    assert res.returncode == 2
    assert "reading: unknown choice 'nope'" in res.stderr and not sweep.exists()


def test_a_finished_run_is_tested_again_when_its_test_settings_change(tmp_path, cli_env):
    out = tmp_path / "run"
    base = ("task=mountain_car", *STUDY_TINY[:3], "evaluation.progress=false", "evaluation.episodes=4", f"hydra.run.dir={out}")
    assert plasticrl(*base, "evaluation.trials=2", env=cli_env).returncode == 0
    res = plasticrl(*base, "evaluation.trials=3", env=cli_env)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "done earlier" not in res.stdout
    assert pd.read_parquet(out / "online.parquet")["trial"].nunique() == 3


def test_help_lists_the_groups_and_choices_a_user_picks_and_loads_neither_hydra_nor_numba():
    script = Path(sys.executable).with_name("plasticrl")
    if not script.exists():
        pytest.skip("no console script beside this interpreter")
    res = subprocess.run([sys.executable, "-X", "importtime", str(script), "--help"], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    loaded = {line.split("|")[-1].strip() for line in res.stderr.splitlines() if line.startswith("import time:")}
    assert not {m for m in loaded if m.split(".")[0] in ("numba", "hydra", "omegaconf", "gymnasium", "pandas")}
    out = res.stdout
    from plasticrl.config import CONF_DIR

    for group in ("task", "agent", "optimizer", "rule", "experiment", "reading"):
        assert f"{group}=\n" in out
        for path in Path(CONF_DIR, group).glob("*.yaml"):
            if not path.stem.endswith("_schema"):
                line = next(x for x in out.splitlines() if x.strip().startswith(path.stem + " "))
                assert len(line.split(None, 1)) == 2, line  # every choice has its line
    for internal in ("_schema", "optimizer_task", "evaluation_task", "evolution_task", "reproduction=", "sarsa="):
        assert internal not in out
    assert out.startswith("plasticrl: evolved nonlinear local RL rules")
    # with overrides, Hydra's own help (the composed config) answers
    full = subprocess.run([str(script), "--help", "task=acrobot"], capture_output=True, text=True, timeout=300)
    assert full.returncode == 0 and "name: acrobot" in full.stdout
