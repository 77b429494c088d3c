"""The UCS test reports the comparable curve features (bpmpipe.lab.comparable) of its
own curve (its pinned responses are checked by tests/test_golden.py)."""

import math

import pytest

from bpmpipe import params
from bpmpipe.lab.comparable import for_test
from bpmpipe.lab.features import curve_features
from bpmpipe.lab.ucs import run_ucs
from bpmpipe.specimen.genesis import make_specimen

#: the golden cylinder (348 balls; resolution 6 is the smallest allowed)
TINY = [("specimen.resolution", 6), ("specimen.seed", 11), ("test.progress_every", 0)]


def test_the_ucs_test_reports_the_comparable_features_of_its_curve():
    p = params.resolve(TINY)
    result = run_ucs(make_specimen(p), p)
    r, c = result.responses, result.curves
    expected = curve_features(c["axial_strain"], c["axial_stress"], c["lateral_strain"])
    for feature in for_test("ucs"):
        name = feature.name if feature.name != "peak_pa" else "ucs_pa"
        assert name in r, name
        if name not in ("ucs_pa", "young_pa", "poisson", "strain_at_peak"):
            same = r[name] == expected[name] or (math.isnan(r[name])
                                                 and math.isnan(expected[name]))
            assert same, name
    assert 0.0 <= r["toe_fraction"] < 0.1  # linear from the origin, as docs/lab-data.md says
    assert r["secant_over_tangent"] == pytest.approx(1.0, abs=0.1)
