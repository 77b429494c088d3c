"""synth-lab's raw machine records: a model curve the importer's plausibility checks
refuse (a load falling by more than 20 % of the peak before it: found on a weak
specimen of the seed-3 CI benchmark, where it stopped the benchmark) is still brought
in, as an engineer would with ``lab import --force``, with its peak kept."""

import numpy as np
import pytest
import xarray as xr

from bpmpipe.effects.runs import VirtualTest
from bpmpipe.gap.synth import _compression_specimen
from bpmpipe.lab.labimport import MAX_PREPEAK_FALL


def test_a_curve_that_falls_before_its_peak_is_imported(tmp_path):
    # the shape of a benchmark case's weak specimen (flaws and flat joints): a start
    # transient of 7 MPa, a fall to 3 MPa, then up to a 16.4 MPa peak and down
    strain = np.linspace(0.0, 0.0035, 141)
    stress = np.interp(strain, [0.0, 2e-4, 1.5e-3, 2.3e-3, 3.5e-3],
                       [6.9e6, 3.1e6, 14.5e6, 16.4e6, 12.4e6])
    assert MAX_PREPEAK_FALL < (6.9e6 - 3.1e6) / 16.4e6
    ds = xr.Dataset({"curve_axial_stress": ("t", stress),
                     "curve_axial_strain": ("t", strain),
                     "curve_lateral_strain": ("t", -0.25 * strain)})
    specimen = _compression_specimen("s1", VirtualTest("ucs"), ds,
                                     {"diameter": 0.05, "height": 0.1},
                                     np.random.default_rng(1), True, tmp_path)
    assert (tmp_path / "s1.raw.csv").exists()
    imported = np.asarray(specimen.curve.columns["axial_stress"])
    assert imported.max() == pytest.approx(16.4e6, rel=0.05)
