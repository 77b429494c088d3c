"""Restart of every virtual test: a run stopped part-way (here by ``test.max_strain``,
as a killed job stops at its last restart) and resumed from its restart file ends with
the curves and break records of the uninterrupted run, bit for bit.  (The UCS test is
also resumed on 2 and 3 ranks in tests/parallel/test_restart_and_failures.py, the
Brazilian test in tests/parallel/test_lab_under_mpi.py.)"""

import numpy as np
import pytest

from bpmpipe import params
from bpmpipe.errors import FileInputError
from bpmpipe.lab.bts import run_bts
from bpmpipe.lab.driver import load_restart
from bpmpipe.lab.triaxial import run_triaxial
from bpmpipe.lab.ucs import run_ucs
from bpmpipe.specimen.genesis import make_specimen

FAST = [("test.strain_per_step", 4e-7), ("test.sample_every", 10),
        ("test.progress_every", 0), ("test.relax_steps", 1000)]
CASES = {
    "ucs": (run_ucs, [("specimen.resolution", 6), ("specimen.seed", 3)]),
    "bts": (run_bts, [("specimen.shape", "disc"), ("specimen.resolution", 8),
                      ("specimen.seed", 3)]),
    "triaxial": (run_triaxial, [("specimen.resolution", 6), ("specimen.seed", 3),
                                ("test.confining_stress", 5e6)]),
}


def assert_same(a, b):
    assert a.curves.keys() == b.curves.keys()
    for name in a.curves:
        np.testing.assert_array_equal(b.curves[name], a.curves[name], err_msg=name)
    breaks_a, breaks_b = a.model.gathered_breaks(), b.model.gathered_breaks()
    for name in breaks_a:
        np.testing.assert_array_equal(breaks_b[name], breaks_a[name], err_msg=name)


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    run, settings = CASES[request.param]
    p = params.resolve(FAST + settings)
    specimen = make_specimen(p)
    return request.param, run, p, specimen, run(specimen, p)


def test_resumed_run_equals_uninterrupted_run(case, tmp_path):
    test, run, p, specimen, uninterrupted = case
    strain = "diametral_strain" if test == "bts" else "axial_strain"
    stop_at = 0.6 * float(uninterrupted.curves[strain][-1])
    path = tmp_path / "restart.nc"
    stopped = run(specimen, {**p, "test.max_strain": stop_at, "test.restart_every": 500},
                  restart=path)
    assert len(stopped.curves["step"]) < len(uninterrupted.curves["step"])
    resume = load_restart(path, p, test)
    assert resume.progress.load_steps >= 500
    resumed = run(resume.specimen, resume.params, resume=resume)
    assert_same(uninterrupted, resumed)
    assert resumed.responses["steps"] == uninterrupted.responses["steps"]


def test_a_restart_of_another_test_or_with_other_parameters_is_refused(case, tmp_path):
    test, run, p, specimen, uninterrupted = case
    strain = "diametral_strain" if test == "bts" else "axial_strain"
    path = tmp_path / "restart.nc"
    run(specimen, {**p, "test.max_strain": 0.3 * float(uninterrupted.curves[strain][-1]),
                   "test.restart_every": 200}, restart=path)
    other = "bts" if test != "bts" else "ucs"
    with pytest.raises(FileInputError, match=f"a restart of the {test} test"):
        load_restart(path, p, other)
    with pytest.raises(FileInputError, match="bond.cohesion"):
        load_restart(path, {**p, "bond.cohesion": 2 * p["bond.cohesion"]}, test)
