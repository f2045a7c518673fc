"""The study's summaries: the criterion that picks the default, the readings table, the docs' generated tables."""

from pathlib import Path

import pandas as pd
import pytest

from plasticrl.report import docs, study

ROOT = Path(__file__).resolve().parents[1]


def cells(values):
    """Cells from {(reading, task): [test_final per seed]}; Gen 0 fixed."""
    rows = []
    for (reading, task), finals in values.items():
        for seed, v in enumerate(finals):
            rows.append({"task": task, "reading": reading, "scale": "paper", "seed": seed, "test_final": v, "test_gen0": -200.0})
    return pd.DataFrame(rows)


def test_default_is_the_smallest_worst_task_gap_and_departures_are_not_candidates():
    # gaps to Table 2's Gen 100 (mountain car -104, acrobot -74) of the median over seeds:
    # A: 1% / 50%; B: 20% / 30%; sync (a departure): 0% / 0%
    c = cells({("A", "mountain_car"): [-105.04, -105.04, -300.0], ("A", "acrobot"): [-111.0, -111.0, -50.0],
               ("B", "mountain_car"): [-124.8] * 3, ("B", "acrobot"): [-96.2] * 3,
               ("sync", "mountain_car"): [-104.0] * 3, ("sync", "acrobot"): [-74.0] * 3})
    default, crit, profile = study.choose(c, min_seeds=3)
    assert default == "B" and list(crit["reading"]) == ["B", "A"]
    assert crit.set_index("reading").loc["A", "worst"] == pytest.approx(0.5)
    assert profile == {"Mountain Car": "A", "Acrobot": "B"}
    # a reading short of seeds on a task is no candidate
    fewer = c[~((c["reading"] == "B") & (c["seed"] == 2))]
    assert study.choose(fewer, min_seeds=3)[0] == "A"
    # no reading on every task: no default, each task still has its closest reading
    apart = cells({("A", "mountain_car"): [-104.0], ("B", "acrobot"): [-80.0]})
    default, crit, profile = study.choose(apart)
    assert default is None and crit.empty and profile == {"Mountain Car": "A", "Acrobot": "B"}


def test_readings_table_median_min_max_and_budget_columns():
    c = cells({("A", "mountain_car"): [-100.0, -120.0, -110.0]})
    c = pd.concat([c, c.assign(scale="3 x 100, cap 2000", task="cart_pole", test_final=[200.0, 2000.0, 2000.0])])
    t = study.readings_table(c).set_index(["reading", "column"])
    assert t.loc[("A", "Mountain Car"), ["median", "min", "max", "seeds"]].tolist() == [-110.0, -120.0, -100.0, 3]
    assert ("A", "Cart Pole (3 x 100, cap 2000)") in t.index
    md = study.readings_markdown(c)
    assert "-110.0 [-120.0, -100.0] (3)" in md and "Cart Pole (3 x 100, cap 2000)" in md


def test_scale_label():
    row = {"evolution_trials": 10, "generations": 100, "test_trials": 30}
    assert study.scale_label(row, 1000, 1000) == "paper"
    assert study.scale_label({**row, "evolution_trials": 3}, 2000, 100000) == "3 x 100, cap 2000"


def test_docs_generated_tables_match_the_committed_summaries():
    blocks = [m.group("name") for p in (ROOT / "docs").glob("*.md") for m in docs.BLOCK.finditer(p.read_text())]
    assert "sarsa/index" in blocks  # the check below has tables to check
    study_md = (ROOT / "docs" / "results" / "study" / "study.md").read_text()
    assert [m.group("name") for m in docs.BLOCK.finditer(study_md)] == ["study/readings", "study/gen0", "study/choice"]
    assert docs.redraw(ROOT, check=True) == []


def test_docs_check_finds_a_stale_table(tmp_path):
    (tmp_path / "docs" / "results" / "study").mkdir(parents=True)
    cells({("default", "mountain_car"): [-104.0]}).assign(
        run="x", evolution_trials=10, generations=100, train_fitness=-100.0, test_final_min_trial=-104.0,
        test_final_max_trial=-104.0, test_trials=30, branches_final=1, wall_s=1.0, command="plasticrl"
    ).to_csv(tmp_path / "docs" / "results" / "study" / "cells.csv", index=False)
    doc = tmp_path / "docs" / "a.md"
    doc.write_text("x\n<!-- generated: study/readings -->\nstale\n<!-- /generated -->\ny\n")
    assert docs.redraw(tmp_path, check=True) == ["docs/a.md: study/readings"]
    assert "stale" in doc.read_text()  # check writes nothing
    assert docs.redraw(tmp_path) == ["docs/a.md: study/readings"]
    assert "-104.0 (1)" in doc.read_text() and doc.read_text().startswith("x\n") and docs.redraw(tmp_path, check=True) == []


def test_every_committed_run_is_what_its_command_makes():
    """Each row of docs/results/study/cells.csv names the command that makes it: composing that command gives
    the run id the row's tables carry (the id of everything that shapes a run's numbers)."""
    from plasticrl.jobs.identity import run_id
    from plasticrl.config import compose

    cells = pd.read_csv(ROOT / "docs" / "results" / "study" / "cells.csv")
    assert len(cells) >= 20
    wrong = [row.command for row in cells.itertuples() if run_id(compose(row.command.split()[1:])) != row.run]
    assert wrong == []


def test_the_configured_default_and_profiles_are_the_studys_choice():
    """The committed cells decide: the uniform default composes to the chosen reading, and each paper-scale
    task's reproduction.profile is its closest reading (null where that is the default itself)."""
    from omegaconf import OmegaConf

    from plasticrl.config import compose

    cells = pd.read_csv(ROOT / "docs" / "results" / "study" / "cells.csv")
    crit = docs.criterion_cells(cells)
    assert study.choose(crit, min_seeds=crit["seed"].nunique())[0] == study.DEFAULT_READING
    default, profile = docs.study_choice(cells)
    for task in ("mountain_car", "acrobot"):
        bare = OmegaConf.to_container(compose([f"task={task}"]))
        chosen = OmegaConf.to_container(compose([f"task={task}", f"+reading={default}"]))
        assert bare == chosen, f"the default config is not the reading {default!r}"
    for task in ("mountain_car", "acrobot", "cart_pole", "ns_mountain_car"):  # every task measured at the paper's scale
        configured = compose([f"task={task}"]).reproduction.profile or default
        assert configured == profile[paper_label(task)], task


def paper_label(task):
    from plasticrl.analysis import paper

    return paper.task_label(task)


def test_the_criterion_compares_only_tasks_every_candidate_was_measured_on():
    # A and B on mountain car and acrobot, seeds 0-2; cart pole at the paper's scale only under A, seed 0
    c = cells({("A", "mountain_car"): [-105.0] * 3, ("A", "acrobot"): [-90.0] * 3,
               ("B", "mountain_car"): [-110.0] * 3, ("B", "acrobot"): [-80.0] * 3, ("A", "cart_pole"): [900.0]})
    crit = docs.criterion_cells(c)
    assert set(crit["task"]) == {"mountain_car", "acrobot"} and set(crit["seed"]) == {0, 1, 2}
    assert study.choose(crit, min_seeds=3)[0] == "B"  # worst gaps: A 21.6%, B 8.1%
