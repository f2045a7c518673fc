"""The numba cache of plasticrl's kernels follows the package's source, and nobody else's cache moves."""

import os
import subprocess
import sys
import textwrap

from plasticrl import kernel_cache_dir


def test_cache_dir_changes_with_any_kernel_source_and_with_nothing_else(tmp_path):
    pkg = tmp_path / "plasticrl"
    for d in ("kernels/envs", "engine", "gym", "jobs"):
        (pkg / d).mkdir(parents=True)
    (pkg / "engine" / "simulate.py").write_text("from numba import njit\n\nfrom plasticrl.kernels.envs.acrobot import G\n\n\n"
                                                "@njit(cache=True)\ndef kernel():\n    return G\n")
    (pkg / "kernels" / "envs" / "acrobot.py").write_text("G = 9.8\n")  # no jitted code, but a kernel reads it
    (pkg / "gym" / "task.py").write_text("from plasticrl.engine.simulate import kernel\n\nX = 1\n")  # Python around a kernel
    (pkg / "jobs" / "evolve.py").write_text("X = 1\n")
    first = kernel_cache_dir(pkg)
    assert kernel_cache_dir(pkg) == first  # deterministic
    (pkg / "kernels" / "envs" / "acrobot.py").write_text("G = 9.81\n")  # only the inlined module changes
    assert kernel_cache_dir(pkg) != first
    (pkg / "kernels" / "envs" / "acrobot.py").write_text("G = 9.8\n")
    assert kernel_cache_dir(pkg) == first
    (pkg / "jobs" / "evolve.py").write_text("X = 2\n")  # a job, not a kernel: the compiled kernels stay
    (pkg / "gym" / "task.py").write_text("from plasticrl.engine.simulate import kernel\n\nX = 2\n")  # no kernel reads it
    (pkg / "cli.py").write_text("\n")
    assert kernel_cache_dir(pkg) == first
    (pkg / "gym" / "agent.py").write_text("from numba import njit\n\n\n@njit\ndef step():\n    return 0\n")  # a new kernel
    assert kernel_cache_dir(pkg) != first


def test_every_jitted_function_lives_in_the_kernel_sources_and_they_import_nothing_else():
    """The cache key covers what a kernel is compiled from: each module with an ``@njit`` is a kernel source, and a
    kernel source imports from the package only other kernel sources (deferred imports included)."""
    import ast

    from plasticrl.runtime.kernel_cache import PACKAGE_DIR, kernel_files

    keyed = set(kernel_files(PACKAGE_DIR))
    found = set()
    for path in PACKAGE_DIR.rglob("*.py"):
        tree = ast.parse(path.read_text())
        jitted = any(isinstance(d, (ast.Name, ast.Attribute, ast.Call)) and "njit" in ast.unparse(d)
                     for node in ast.walk(tree) if isinstance(node, ast.FunctionDef) for d in node.decorator_list)
        if jitted:
            found.add(path.relative_to(PACKAGE_DIR).as_posix())
            assert path in keyed, path
    assert {"kernels/rng.py", "kernels/policy.py", "engine/simulate.py", "sarsa/tiles.py"} <= found
    names = {".".join(p.relative_to(PACKAGE_DIR.parent).with_suffix("").parts).removesuffix(".__init__"): p
             for p in PACKAGE_DIR.rglob("*.py")}
    for path in keyed:
        for node in ast.walk(ast.parse(path.read_text())):
            # plasticrl.config gives Python code its compose() (a task built from its YAML) and its setting readers
            # (the deep policy's settings): no kernel calls them
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("plasticrl") and \
                    not (node.module == "plasticrl.config" and {a.name for a in node.names} <= {"compose", "setting", "flag"}):
                mod = node.module
                while mod not in names and "." in mod:
                    mod = mod.rpartition(".")[0]
                target = names.get(mod)
                assert target is None or target in keyed or target.name == "__init__.py" and target.parent == PACKAGE_DIR, \
                    f"{path.relative_to(PACKAGE_DIR)} imports {node.module}"


PROBE = textwrap.dedent('''
    import numba, plasticrl
    from numba import njit
    from plasticrl.kernels.rule import squash
    from user_mod import twice
    twice(1.0); squash(1.0)
    print(repr(numba.config.CACHE_DIR))
    print(squash._cache._cache_path)
    print(twice._cache._cache_path)
    print(plasticrl.kernel_cache_dir())
''')


def _probe(tmp_path, env):
    (tmp_path / "user_mod.py").write_text("from numba import njit\n\n@njit(cache=True)\ndef twice(x):\n    return 2 * x\n")
    (tmp_path / "probe.py").write_text(PROBE)
    out = subprocess.run([sys.executable, "probe.py"], cwd=tmp_path, env=env, capture_output=True, text=True, check=True)
    return out.stdout.split("\n")


def test_our_kernels_go_to_the_hashed_folder_and_a_users_stay_where_numba_puts_them(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    config_dir, ours, users, hashed = _probe(tmp_path, env)[:4]
    assert config_dir == "''"  # numba's configuration is untouched
    assert ours.startswith(hashed) and hashed.startswith(str(tmp_path / "xdg" / "plasticrl" / "numba"))
    assert users == str(tmp_path / "__pycache__")  # numba's own in-tree cache for the user's function


def test_the_users_numba_cache_dir_wins(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "mine"), XDG_CACHE_HOME=str(tmp_path / "xdg"))
    config_dir, ours, users, _ = _probe(tmp_path, env)[:4]
    assert config_dir == repr(str(tmp_path / "mine"))
    assert ours.startswith(str(tmp_path / "mine")) and users.startswith(str(tmp_path / "mine"))
