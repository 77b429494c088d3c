"""Restart with flat joints: a UCS test stopped part-way and resumed from its restart file
(which holds every joint's element states and slips) ends with the curves and element
breaks of the uninterrupted run, bit for bit; a triaxial test's restart keeps the breaks
of its consolidation, which its stop rule does not count (bpmpipe.lab.stopping)."""

import numpy as np
from test_restart import FAST, assert_same

from bpmpipe import params
from bpmpipe.lab.driver import load_restart
from bpmpipe.lab.triaxial import run_triaxial
from bpmpipe.lab.ucs import run_ucs
from bpmpipe.specimen.genesis import make_specimen

FLAT_JOINT = [("bond.model", "flat_joint"), ("bond.fj_fraction", 0.7),
              ("bond.fj_slit_fraction", 0.2), ("bond.fj_tensile_strength", 3e7),
              ("specimen.resolution", 6), ("specimen.seed", 3)]


def test_resumed_flat_joint_run_equals_uninterrupted_run(tmp_path):
    p = params.resolve(FAST + FLAT_JOINT)
    specimen = make_specimen(p)
    uninterrupted = run_ucs(specimen, p)
    assert len(uninterrupted.model.breaks) > 20
    stop_at = 0.6 * float(uninterrupted.curves["axial_strain"][-1])
    path = tmp_path / "restart.nc"
    stopped = run_ucs(specimen, {**p, "test.max_strain": stop_at, "test.restart_every": 500},
                      restart=path)
    assert len(stopped.model.breaks) > 0           # some elements had broken already
    assert (stopped.model.bonds.element_slip != 0.0).any()
    resume = load_restart(path, p, "ucs")
    resumed = run_ucs(resume.specimen, resume.params, resume=resume)
    assert_same(uninterrupted, resumed)
    np.testing.assert_array_equal(resumed.model.bonds.element_state,
                                  uninterrupted.model.bonds.element_state)


def test_a_triaxial_restart_keeps_the_breaks_before_the_loading(tmp_path):
    # weak elements bonded across gaps of up to 0.6 mean radii: the consolidation to
    # 10 MPa breaks thousands of them (4555 here) before the platens start to close
    p = params.resolve(FAST + [("bond.model", "flat_joint"), ("specimen.install_gap_ratio", 0.6),
                               ("specimen.resolution", 6), ("specimen.seed", 3),
                               ("test.confining_stress", 1e7)])
    path = tmp_path / "restart.nc"
    run_triaxial(make_specimen(p), {**p, "test.max_strain": 2e-4, "test.restart_every": 100},
                 restart=path)
    resume = load_restart(path, p, "triaxial")
    first = resume.progress.rows[0]           # the consolidated state, before any step
    before = int(first[8] + first[9])
    assert before > 1000
    assert resume.progress.watch.broken_before == before
