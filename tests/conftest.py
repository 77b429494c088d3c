"""Shared fixtures: small and default specimens, made once per test session."""

import pytest

from bpmpipe import params
from bpmpipe.specimen.genesis import make_specimen

#: modules collected first, in this order (the rest keep theirs).  `make test` runs
#: pytest-xdist's loadscope with --no-loadscope-reorder, which hands modules out in
#: collection order (its default hands out the modules with most tests first, and the two
#: CI campaigns of test_workflow, about 13 min in a module of two tests, started last and
#: ran alone at the end).  Longest first (Graham 1969): one worker starts test_workflow,
#: the other test_ucs.  A worker is given the next module whenever 2 or fewer of its tests
#: are pending, so the worker with test_workflow's two tests is given one at once, which
#: waits behind the campaigns: a short module of more than one test, test_time_loop (AST
#: checks), takes that place, and the long ones after it go to the other worker.
FIRST = ("campaign/test_workflow.py", "lab/test_ucs.py", "test_time_loop.py",
         "parallel/test_mpi.py", "gap/test_gap_benchmark.py")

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
    """Move the modules of :data:`FIRST` to the front, in that order."""
    order = {f"tests/{name}": k for k, name in enumerate(FIRST)}

    def rank(item):
        return order.get(item.path.relative_to(config.rootpath).as_posix(), len(FIRST))

    items.sort(key=rank)
