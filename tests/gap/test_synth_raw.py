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


def test_a_run_too_short_for_a_lab_curve_is_a_specimen_the_lab_lost(monkeypatch):
    """A Brazilian disc that broke at its first sample (a 2-sample curve: found at the
    campaign's own resolution on benchmark seed 13, where the lab file it gave stopped
    its case) is lost like a failed run, and the answer key says which and why."""
    from types import SimpleNamespace

    from bpmpipe.gap import synth
    from bpmpipe.lab.labdata import MIN_ROWS

    def disc(samples):
        t = np.linspace(0.0, 1e-3, samples)
        return xr.Dataset({"curve_load": ("t", 1e4 * np.sin(np.pi * t / 1e-3 * 0.9)),
                           "curve_time": ("t", t), "curve_displacement": ("t", 1e-3 * t)})

    runs = {1: disc(40), 2: disc(MIN_ROWS - 1), 3: disc(40)}
    store = SimpleNamespace(
        run_path=lambda test, params: params["specimen.seed"],
        specimen=lambda params: SimpleNamespace(attrs={"diameter": 0.05, "height": 0.025}))
    monkeypatch.setattr(synth, "read_run", lambda seed: runs[seed])
    specimens, lost = synth._specimens(store, {}, [1, 2, 3], [VirtualTest("bts")], 5,
                                       False, None)
    assert [s.id for s in specimens] == ["bts-01", "bts-03"]
    assert lost == [{"specimen": "bts-02",
                     "reason": f"a curve of {MIN_ROWS - 1} samples; a lab curve needs "
                               f"{MIN_ROWS}"}]
