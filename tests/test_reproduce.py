"""The reproduction pipeline's wiring on a tiny budget, and the full quick budget behind ``-m slow``."""

import subprocess
import sys

import pandas as pd
import pytest

from plasticrl.analysis import paper
from plasticrl.analysis.paper import TABLE2

from .conftest import compose_cfg, plasticrl

TINY = ["evolution.generations=2", "evolution.trials=1", "evaluation.trials=2", "evaluation.episodes=12",
        "optimizer.population=8", "agent.table1.trials=1", "agent.table1.episodes=3",
        "agent.table1.grid=100", "task.max_steps=200"]


def test_generalisation_schedule_covers_all_ordered_pairs():
    g = compose_cfg("task=ns_mountain_car").reproduction.generalisation
    levels = list(g.levels)
    pairs = {(a, b) for a, b in zip(levels, levels[1:])}
    assert len(levels) * g.block == g.episodes == 210
    assert pairs == {(a, b) for a in (0, 0.25, 0.5, 0.75, 1) for b in (0, 0.25, 0.5, 0.75, 1) if a != b}


def _check_report(root):
    report = (root / "report.md").read_text()
    for name in ("figure1.png", "figure2a.png", "figure2b.png", "table2.parquet", "table1_comparison.parquet"):
        assert (root / name).stat().st_size > 0, name
    t2 = pd.read_parquet(root / "table2.parquet")
    assert set(t2["task"]) >= set(TABLE2)
    for task, row in TABLE2.items():
        for value in row.values():
            assert f"{value:.1f}" in report or f"{value / 1000:g}k" in report
    assert "p per run (trial means)" in report and "Table 1" in report


PROFILE = ["reproduction.profile=bias_first"]  # every task's profile here (a real one is per task, in reproduction/<task>.yaml)


def test_quick_pipeline_wiring_tiny(tmp_path, cli_env):
    sweep = tmp_path / "quick"
    res = plasticrl("+experiment=reproduce_quick", f"hydra.sweep.dir={sweep}", *TINY, *PROFILE, env=cli_env)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "report:" in res.stdout
    _check_report(sweep)
    online = pd.read_parquet(sweep / "acrobot" / "evolve" / "online.parquet")
    assert online["trial"].nunique() == 2 and online["episode"].nunique() == 12
    # every evolved cell once per seed (agent.seeds: 3 in the quick budget), the report over the runs
    others = [pd.read_parquet(sweep / "acrobot" / f"evolve_s{s}" / "online.parquet") for s in (1, 2)]
    assert [set(o["seed"]) for o in others] == [{1}, {2}]
    runs = pd.read_parquet(sweep / "table2_runs.parquet").set_index(["task", "agent"])
    assert runs.loc[("acrobot", "rule_final"), "runs"] == 3 and runs.loc[("acrobot", "sarsa_full"), "runs"] == 1
    assert runs.loc[("acrobot", "rule_final"), "label"] == "Rule (Gen 2)"
    # full-state SARSA with replacing traces: its own folder and label, reported beside "SARSA (full)"
    replacing = pd.read_parquet(sweep / "mountain_car" / "sarsa_full_replacing" / "online.parquet")
    assert set(replacing["agent"]) == {"sarsa_full_replacing"} and len(replacing) == 2 * 12
    assert "| SARSA (full, replacing traces, no collisions) |" in (sweep / "report.md").read_text()
    assert not (sweep / "cart_pole" / "sarsa_full_replacing").exists()  # not in cart pole's parts
    # the per-task profile (bias_first here): its own rows, its runs hidden from the report's search
    prof = pd.read_parquet(sweep / "acrobot" / "profile" / "online.parquet")
    assert set(prof["agent"]) == {"rule_profile_gen0", "rule_profile"} and set(prof["reading"]) == {"bias_first"}
    assert set(prof["seed"]) == {0, 1, 2} and (sweep / "acrobot" / ".profile" / "s2" / "online.parquet").exists()
    assert runs.loc[("acrobot", "rule_profile"), "runs"] == 3 and not (sweep / "mountain_car_vp" / "profile").exists()
    text = (sweep / "report.md").read_text()
    assert "| Rule (best), per-task profile" in text and "Acrobot: `+reading=bias_first`" in text
    # table2.csv: one row per cell, its reading and budget as the runs' configs and tables say
    csv = pd.read_csv(sweep / "table2.csv").set_index(["task", "agent"])
    assert list(csv.columns) == ["reading", "budget", "seeds", "median", "min", "max", "paper", "fitness_window", "first_50"]
    assert csv.loc[("acrobot", "rule_final"), ["reading", "budget", "seeds"]].tolist() == ["default", "1 x 2, cap 200", 3]
    assert csv.loc[("acrobot", "rule_profile"), "reading"] == "bias_first"
    assert csv.loc[("acrobot", "sarsa_full"), ["reading", "budget"]].tolist() == ["-", "cap 200"]
    assert csv.loc[("acrobot", "rule_final"), "median"] == runs.loc[("acrobot", "rule_final"), "median"]
    assert csv.loc[("cart_pole", "rule_final"), "paper"] == TABLE2["cart_pole"]["rule_final"]
    # table2_seeds.csv: each seed's value, as computed here from that seed's own online table
    seeds = pd.read_csv(sweep / "table2_seeds.csv")
    final = seeds[(seeds["task"] == "acrobot") & (seeds["agent"] == "rule_final")].set_index("seed")
    assert sorted(final.index) == [0, 1, 2] and set(final["reading"]) == {"default"} and set(final["trials"]) == {2}
    for s, folder in ((0, "evolve"), (1, "evolve_s1"), (2, "evolve_s2")):
        o = pd.read_parquet(sweep / "acrobot" / folder / "online.parquet")
        o = o[o["agent"] == "rule_final"].sort_values(["trial", "episode"])
        mine = o.groupby("trial")["return"].apply(lambda r: r.tail(paper.last_episodes("acrobot")).mean()).mean()
        assert final.loc[s, "value"] == pytest.approx(mine, rel=1e-12)
        first = o[o["episode"] < 50].groupby("trial")["return"].mean().mean()
        assert final.loc[s, "first_50"] == pytest.approx(first, rel=1e-12)
    assert final["value"].median() == pytest.approx(csv.loc[("acrobot", "rule_final"), "median"], rel=1e-12)
    assert set(seeds.loc[seeds["agent"] == "rule_profile", "reading"]) == {"bias_first"}
    # each part's wall time: parts.csv per task, summed into cost.csv and the report's cost section
    parts = pd.read_csv(sweep / "acrobot" / "parts.csv")
    assert parts["part"].tolist() == ["evolve", "evolve_s1", "evolve_s2", "profile", "paper", "sarsa_full",
                                      "sarsa_partial", "sarsa_full_replacing"]
    assert set(parts["status"]) == {"ran"} and parts["wall_s"].dtype == float
    cost = pd.read_csv(sweep / "cost.csv").set_index(["task", "part"])
    assert cost.loc[("acrobot", "evolve_s1"), "runs"] == 1
    assert cost.loc[("acrobot", "evolve_s1"), "wall_s"] == parts.set_index("part").loc["evolve_s1", "wall_s"]
    assert ("mountain_car_vp", "table1") in cost.index and "## Cost: wall time per part" in text
    # rerunning resumes: every part is found done, nothing is recomputed, and the costs stay those of the first run
    again = plasticrl("+experiment=reproduce_quick", f"hydra.sweep.dir={sweep}", *TINY, *PROFILE, env=cli_env)
    assert again.returncode == 0 and "evolve: done earlier" in again.stdout
    logged = pd.read_csv(sweep / "acrobot" / "parts.csv")
    assert len(logged) == 2 * len(parts) and set(logged["status"][len(parts):]) == {"done earlier"}
    assert pd.read_csv(sweep / "cost.csv").set_index(["task", "part"]).equals(cost)
    # redrawing from the parquet files alone
    out = tmp_path / "redrawn"
    res = subprocess.run([sys.executable, "-m", "plasticrl.report", str(sweep), str(out)], capture_output=True, text=True, env=cli_env)
    assert res.returncode == 0, res.stderr
    _check_report(out)


@pytest.mark.slow
def test_reproduce_quick_full_budget(tmp_path, cli_env):
    sweep = tmp_path / "quick"
    res = plasticrl("+experiment=reproduce_quick", f"hydra.sweep.dir={sweep}", env=cli_env)
    assert res.returncode == 0, res.stderr[-3000:]
    _check_report(sweep)


def test_a_profile_that_changes_the_task_runs_on_its_own_task(tmp_path):
    """onehot3 gives cart pole three actions: the profile's cells are the plain `+reading=onehot3` run's, seed for
    seed (they ran on the default's two-action task until session 13)."""
    from plasticrl.api import compose_job, run_config

    budget = ["evolution.generations=2", "evolution.trials=1", "optimizer.population=8", "evaluation.trials=2",
              "evaluation.episodes=3", "evaluation.progress=false", "task.max_steps=300", "threads=1"]
    run_config(compose_job(["+experiment=reproduce", "task=cart_pole", "agent.seeds=1", "agent.parts=[evolve]",
                            "reproduction.profile=onehot3", *budget]), tmp_path / "rep")
    run_config(compose_job(["task=cart_pole", "+reading=onehot3", *budget]), tmp_path / "plain")
    prof = pd.read_parquet(tmp_path / "rep" / ".profile" / "s0" / "online.parquet")
    plain = pd.read_parquet(tmp_path / "plain" / "online.parquet")
    assert prof["return"].tolist() == plain["return"].tolist() and prof["steps"].tolist() == plain["steps"].tolist()
    ev = pd.read_parquet(tmp_path / "rep" / ".profile" / "s0" / "evolution.parquet")
    assert ev["best"].tolist() == pd.read_parquet(tmp_path / "plain" / "evolution.parquet")["best"].tolist()


def test_a_finished_part_made_with_other_settings_is_refused_in_one_line_and_nothing_changes(tmp_path):
    """A rerun of `make reproduce` skips finished parts; one made with other settings for that part (session 13's
    profile cells were taken so) is refused before anything runs, naming the config nodes that differ."""
    from plasticrl.jobs.reproduce import PART_KEY
    from plasticrl.api import compose_job, run_config
    from plasticrl.errors import ConfigError

    base = ["+experiment=reproduce", "task=mountain_car", "agent.seeds=1", "agent.parts=[evolve,paper,sarsa_partial]",
            "reproduction.profile=null", "evolution.generations=2", "evolution.trials=1", "optimizer.population=8",
            "evaluation.trials=2", "evaluation.episodes=3", "evaluation.progress=false", "task.max_steps=200", "threads=1"]
    out = tmp_path / "rep"
    run_config(compose_job(base), out)

    def files():
        return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}

    before = files()
    assert {f"{p}/{PART_KEY}" for p in ("evolve", "paper", "sarsa_partial")} <= set(before)
    for over, part, nodes in [("sarsa.partial.alpha=0.3", "sarsa_partial", "sarsa.partial"),
                              ("evaluation.episodes=4", "evolve", "evaluation"),
                              ("rule.state_reset=episode", "evolve", "rule")]:
        with pytest.raises(ConfigError) as err:
            run_config(compose_job([*base, over]), out)
        msg = str(err.value)
        assert msg.startswith(f"hydra.sweep.dir: {out / part} holds the {part} part made with other settings ({nodes}")
        assert "\n" not in msg and files() == before  # refused before anything ran or was logged
    # settings no part here reads (display, threads, the full-state SARSA not listed) leave the parts standing
    run_config(compose_job([*base, "sarsa.full.alpha=0.3", "threads=2"]), out)
    after = files()
    logs = ("parts.csv", "provenance.jsonl")  # each run of the command appends to these
    assert {k: v for k, v in after.items() if k not in logs} == {k: v for k, v in before.items() if k not in logs}
    # a part finished before part.json existed is taken as it is, and stamped
    (out / "paper" / PART_KEY).unlink()
    run_config(compose_job(base), out)
    assert (out / "paper" / PART_KEY).read_bytes() == before[f"paper/{PART_KEY}"]
    # what the message says to do: without its table the evolved cell is tested again from its checkpoint (the
    # training settings are the same), with the new settings, and stamped with them
    with pytest.raises(ConfigError, match="remove its online.parquet to run it again"):
        run_config(compose_job([*base, "evaluation.episodes=4"]), out)
    (out / "evolve" / "online.parquet").unlink()
    with pytest.raises(ConfigError, match=f"{out / 'paper'} holds the paper part"):  # the next part made with the old
        run_config(compose_job([*base, "evaluation.episodes=4"]), out)
    assert not (out / "evolve" / "online.parquet").exists()  # refused before anything ran
    for part in ("paper", "sarsa_partial"):
        (out / part / "online.parquet").unlink()
    run_config(compose_job([*base, "evaluation.episodes=4"]), out)
    assert pd.read_parquet(out / "evolve" / "online.parquet")["episode"].max() == 3
    assert (out / "evolve" / "checkpoint.npz").read_bytes() == before["evolve/checkpoint.npz"]  # not trained again
    assert (out / "evolve" / PART_KEY).read_bytes() != before[f"evolve/{PART_KEY}"]
