"""Shared fixtures: small and default specimens, made once per test session."""

import pytest

from bpmpipe import params
from bpmpipe.specimen.genesis import make_specimen

#: the modules that take longest (`make test`'s --durations), collected first and longest
#: first.  `make test` runs pytest-xdist's loadscope with --no-loadscope-reorder, which
#: hands out modules in collection order, so one worker starts the two CI campaigns of
#: test_workflow (about 13 min) at once while the other shares out the rest; by default
#: loadscope hands out the modules with most tests first, and the campaigns' module, with
#: two, started last and ran alone at the end (longest processing time first, Graham 1969)
LONGEST_FIRST = ("campaign/test_workflow.py", "lab/test_ucs.py", "parallel/test_mpi.py",
                 "gap/test_gap_benchmark.py")

#: a small specimen for scaling and determinism checks (about 600 balls)
SMALL = [("specimen.resolution", 7), ("specimen.seed", 11)]


@pytest.fixture(scope="session")
def small_params():
    return params.resolve(SMALL)


@pytest.fixture(scope="session")
def small_specimen(small_params):
    return make_specimen(small_params)


@pytest.fixture(scope="session")
def default_params():
    return params.resolve()


@pytest.fixture(scope="session")
def default_specimen(default_params):
    return make_specimen(default_params)


def pytest_collection_modifyitems(config, items):
    """Move the modules of :data:`LONGEST_FIRST` to the front, in that order (the rest
    keep theirs)."""
    def rank(item):
        path = item.path.as_posix()
        return next((k for k, name in enumerate(LONGEST_FIRST) if path.endswith(name)),
                    len(LONGEST_FIRST))
    items.sort(key=rank)
