"""The numba cache of plasticrl's kernels follows the package's source, and nobody else's cache moves."""

import os
import subprocess
import sys
import textwrap

from plasticrl import kernel_cache_dir


def test_cache_dir_changes_with_any_source_file(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "envs").mkdir(parents=True)
    (pkg / "simulate.py").write_text("def kernel(): pass\n")
    (pkg / "envs" / "acrobot.py").write_text("G = 9.8\n")
    first = kernel_cache_dir(pkg)
    assert kernel_cache_dir(pkg) == first  # deterministic
    (pkg / "envs" / "acrobot.py").write_text("G = 9.81\n")  # only the inlined module changes
    assert kernel_cache_dir(pkg) != first
    (pkg / "envs" / "acrobot.py").write_text("G = 9.8\n")
    assert kernel_cache_dir(pkg) == first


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
