"""The package's shape: arrows point down (no import cycle, deferred imports included), and the engine
imports no plotting library."""

import ast
import subprocess
import sys
from pathlib import Path

PKG = Path(__file__).resolve().parent.parent / "plasticrl"


def module_graph(pkg: Path) -> dict[str, set[str]]:
    """module -> the package modules it imports anywhere in its source (function bodies too).

    An import of a submodule also names its parent packages; those edges (a module needing its own
    package's ``__init__``) and a package's ``__init__`` importing its own submodules are not arrows
    between rooms, so they are left out.
    """
    files = {}
    for f in pkg.rglob("*.py"):
        parts = list(f.relative_to(pkg.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        files[".".join(parts)] = f
    graph = {m: set() for m in files}
    for mod, f in files.items():
        is_pkg = f.name == "__init__.py"
        here = mod.split(".") if is_pkg else mod.split(".")[:-1]
        for node in ast.walk(ast.parse(f.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = here[: len(here) - (node.level - 1)]
                    base = ".".join(up + ([node.module] if node.module else []))
                names = [base] + [f"{base}.{a.name}" for a in node.names]
            for name in names:
                while name and name not in files:
                    name = name.rpartition(".")[0]
                if not name or name == mod or mod.startswith(name + ".") or (is_pkg and name.startswith(mod + ".")):
                    continue
                graph[mod].add(name)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (iterative Tarjan)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]; counter[0] += 1; stack.append(root); on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter[0]; counter[0] += 1; stack.append(w); on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop(); on.discard(w); comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def test_the_cycle_finder_finds_a_planted_cycle(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "agents").mkdir(parents=True)
    for f in ("__init__.py", "agents/__init__.py", "experiment.py", "agents/evolve.py", "util.py"):
        (pkg / f).write_text("")
    (pkg / "experiment.py").write_text("from .agents import evolve\n")
    (pkg / "agents" / "evolve.py").write_text("def f():\n    from ..experiment import x\nfrom ..util import y\n")
    found = cycles(module_graph(pkg))
    assert found == [["pkg.agents.evolve", "pkg.experiment"]]
    (pkg / "agents" / "evolve.py").write_text("from ..util import y\n")
    assert cycles(module_graph(pkg)) == []


def test_no_import_cycle_in_the_package():
    graph = module_graph(PKG)
    assert "plasticrl.jobs.evolve" in graph and "plasticrl.engine.simulate" in graph["plasticrl.jobs.evolve"]
    assert cycles(graph) == []


#: The rooms, top to bottom (docs/architecture.md): an import goes from a room to one of a lower rank only.
RANKS = {"cli": 9, "api": 8, "jobs": 7, "report": 6, "gym": 5, "oracle": 5, "zoo": 5, "engine": 4, "sarsa": 4,
         "config": 3, "optim": 2, "runtime": 2, "kernels": 1, "analysis": 1, "errors": 0}


def room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "plasticrl"


def test_the_package_has_few_modules_at_the_top_and_no_confusable_names():
    top = sorted(p.stem for p in PKG.glob("*.py"))
    assert len(top) <= 8, top
    assert set(RANKS) >= {room(m) for m in module_graph(PKG)} - {"plasticrl"}
    for a, b in (("agent", "agents"), ("gym_envs", "gym_task"), ("normalise", "rule")):
        assert not ((PKG / f"{a}.py").exists() and ((PKG / b).exists() or (PKG / f"{b}.py").exists()))


def test_imports_point_down_the_rooms():
    """The layers as the folders show them: every import between rooms goes to a lower rank (deferred imports
    included); the package's own ``__init__`` (the API's lazy names) stands above them all."""
    wrong = []
    for mod, deps in module_graph(PKG).items():
        a = room(mod)
        if a == "plasticrl":
            continue
        for dep in deps:
            b = room(dep)
            if b not in (a, "plasticrl") and RANKS[b] >= RANKS[a]:
                wrong.append(f"{mod} -> {dep}")
    assert wrong == []


def test_report_imports_no_agent():
    graph = module_graph(PKG)
    for mod, deps in graph.items():
        if mod.startswith("plasticrl.report"):
            assert not [d for d in deps if d.startswith(("plasticrl.jobs", "plasticrl.jobs.experiment", "plasticrl.api", "plasticrl.cli"))], mod


def test_the_engine_imports_no_plotting_library():
    code = ("import sys, plasticrl, plasticrl.kernels.envs, plasticrl.engine.simulate, plasticrl.cli, plasticrl.api, plasticrl.jobs.experiment; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('matplotlib', 'seaborn', 'plotly')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


def test_run_id_follows_what_shapes_the_agent():
    """An evolve run's id ignores the baseline's and the reproduction's settings, not its own."""
    from plasticrl.jobs.identity import run_id
    from plasticrl.config import compose

    base = run_id(compose(["task=mountain_car"]))
    assert run_id(compose(["task=mountain_car", "sarsa.full.alpha=0.3", "reproduction.profile=onehot3"])) == base
    assert run_id(compose(["task=mountain_car", "threads=1", "evaluation.progress=false"])) == base
    for shaping in ("evaluation.trials=3", "policy.order=output", "seed=1", "task.fitness.trials=2", "evaluation.math=portable"):
        assert run_id(compose(["task=mountain_car", shaping])) != base, shaping
    # libm, the default, leaves the ids (and checkpoints) of the runs made before evaluation.math existed as they were
    from plasticrl.jobs.identity import config_hash

    from omegaconf import open_dict

    before = compose(["task=mountain_car"])
    with open_dict(before):
        del before.evaluation["math"]
    assert run_id(before) == base and config_hash(before) == config_hash(compose(["task=mountain_car"]))
    assert config_hash(compose(["task=mountain_car", "evaluation.math=portable"])) != config_hash(before)
    sarsa = run_id(compose(["task=mountain_car", "agent=sarsa"]))
    assert run_id(compose(["task=mountain_car", "agent=sarsa", "sarsa.partial.alpha=0.3"])) != sarsa
    assert run_id(compose(["task=mountain_car", "agent=sarsa", "rule=eq2"])) == sarsa
