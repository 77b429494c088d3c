"""The numba cache follows the kernels' source: a changed module gets a fresh cache."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

from bpmpipe.dem import numba_cache


def test_the_fingerprint_changes_with_any_kernel_module_and_only_with_them(tmp_path):
    package = tmp_path / "bpmpipe"
    shutil.copytree(numba_cache.PACKAGE, package,
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    before = numba_cache.source_fingerprint(package)
    assert before == numba_cache.source_fingerprint(numba_cache.PACKAGE)
    (package / "cli" / "main.py").write_text("# not a kernel module\n")
    assert numba_cache.source_fingerprint(package) == before
    orientation = package / "dem" / "orientation.py"
    orientation.write_text(orientation.read_text() + "\n# a one-line change\n")
    assert numba_cache.source_fingerprint(package) != before


def test_kernels_are_cached_under_the_fingerprint_folder(tmp_path):
    probe = ("import numba.core.config as c, bpmpipe.dem.pair_kernels; "
             "print(c.CACHE_DIR)")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         env=env, check=True, timeout=120).stdout.strip()
    assert Path(out) == tmp_path / numba_cache.source_fingerprint()
    assert numba_cache.cache_folder({"XDG_CACHE_HOME": "/x"}).startswith("/x/bpmpipe/numba/")
