"""One numba cache per version of the compiled source.

numba keys a cached kernel by its own file (path and modification time) only, so a
kernel that inlines a function or a constant of another module keeps its old machine
code when only that module changes: measured when `pair_kernels.py` kept the previous
quaternion arithmetic of `orientation.py` from a warm cache, and the golden values
"did not change".  So the cache of a given source lives in its own folder,
``<NUMBA_CACHE_DIR>/<fingerprint>``, the fingerprint a hash of every source file that
holds or feeds a kernel (:data:`KERNEL_PACKAGES`): any change there starts a fresh
cache, and the same source (every MPI rank, every Snakemake job) shares one.  Without
``NUMBA_CACHE_DIR`` the base is the user's cache folder (``$XDG_CACHE_HOME`` or
``~/.cache``)/bpmpipe/numba, instead of numba's ``__pycache__`` beside the sources.
Old folders are not pruned (``make clean`` removes the project's ``.numba_cache``).
"""

import hashlib
import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]
#: the sub-packages whose modules define numba kernels or what the kernels inline
KERNEL_PACKAGES = ("dem", "specimen", "parallel")
#: hex digits of the fingerprint (a folder name; 64 bits leave no practical collision)
FINGERPRINT_DIGITS = 16


def source_fingerprint(package=PACKAGE):
    """Hash of the kernel packages' source files under ``package`` (names and bytes)."""
    digest = hashlib.sha256()
    for name in KERNEL_PACKAGES:
        for path in sorted((Path(package) / name).glob("*.py")):
            digest.update(path.relative_to(package).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:FINGERPRINT_DIGITS]


def cache_folder(environ=os.environ, package=PACKAGE):
    """The numba cache folder of this source: ``<base>/<fingerprint>``."""
    base = environ.get("NUMBA_CACHE_DIR") or os.path.join(
        environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
        "bpmpipe", "numba")
    return os.path.join(base, source_fingerprint(package))


def use_source_cache():
    """Point numba's cache at :func:`cache_folder` (before any kernel is decorated)."""
    from numba.core import config

    config.CACHE_DIR = cache_folder()
