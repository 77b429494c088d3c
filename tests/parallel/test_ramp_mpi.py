"""The platen ramp under MPI: every rank sets the platens' speed from the model's time,
so the ramped UCS test on 2 ranks gives the serial curves and breaks bit for bit."""

import numpy as np
import pytest
from test_mpi import run_case

pytestmark = pytest.mark.mpi


def test_ramped_ucs_on_two_ranks_equals_serial(specimen_file, tmp_path):
    serial = run_case("ucs_ramped", specimen_file, tmp_path / "serial.npz")
    par = run_case("ucs_ramped", specimen_file, tmp_path / "par.npz", 2)
    # the ramp is on: the platens' early travel is not that of a full-speed start
    at_once = run_case("ucs", specimen_file, tmp_path / "at_once.npz")
    assert serial["curve_axial_strain"][0] < 0.5 * at_once["curve_axial_strain"][0]
    assert serial.keys() == par.keys()
    for key, values in serial.items():
        np.testing.assert_array_equal(par[key], values, err_msg=key)
