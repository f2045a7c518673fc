"""The numba cache folder follows the package's source, so an edit in one module never meets a stale kernel."""

import os
import subprocess
import sys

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


def test_numba_uses_it_unless_the_user_chose_a_folder(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    code = "import plasticrl, numba; print(numba.config.CACHE_DIR); print(plasticrl.kernel_cache_dir())"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout.split()
    assert out[0] == out[1] and out[0].startswith(str(tmp_path / "plasticrl" / "numba"))
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout.split()
    assert out[0] == str(tmp_path / "mine")
