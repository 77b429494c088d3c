"""The UCS test reports the comparable curve features (bpmpipe.lab.comparable) of its
own curve (its pinned responses are checked by tests/test_golden.py)."""

import math

import numpy as np
import pytest

from bpmpipe import params
from bpmpipe.lab.comparable import for_test
from bpmpipe.lab.features import curve_features
from bpmpipe.lab.measure import ucs_responses
from bpmpipe.lab.synthetic import RecordSpec, shape_truth, specimen_strain
from bpmpipe.lab.ucs import comparable_responses

#: the golden cylinder (348 balls; resolution 6 is the smallest allowed)
TINY = [("specimen.resolution", 6), ("specimen.seed", 11), ("test.progress_every", 0)]


def check_reported(responses, curves):
    expected = curve_features(curves["axial_strain"], curves["axial_stress"],
                              curves["lateral_strain"])
    for feature in for_test("ucs"):
        name = feature.name if feature.name != "peak_pa" else "ucs_pa"
        assert name in responses, name
        if name not in ("ucs_pa", "young_pa", "poisson", "strain_at_peak"):
            got, want = responses[name], expected[name]
            assert got == want or (math.isnan(got) and math.isnan(want)), name


def test_comparable_responses_of_a_known_curve():
    spec = RecordSpec()
    s = np.linspace(0.0, 1.0, 400)
    eps = specimen_strain(spec, s)
    curves = {"axial_strain": eps, "axial_stress": s * spec.peak, "lateral_strain": -0.25 * eps}
    responses = ucs_responses(eps, curves["lateral_strain"], curves["axial_stress"])
    responses.update(comparable_responses(curves, responses))
    check_reported(responses, curves)
    assert responses["toe_fraction"] == pytest.approx(shape_truth(spec)["toe_fraction"],
                                                      rel=0.025)


@pytest.mark.slow
def test_the_ucs_test_reports_the_comparable_features_of_its_curve():
    from bpmpipe.lab.ucs import run_ucs
    from bpmpipe.specimen.genesis import make_specimen

    p = params.resolve(TINY)
    result = run_ucs(make_specimen(p), p)
    check_reported(result.responses, result.curves)
    assert 0.0 <= result.responses["toe_fraction"] < 0.1  # linear from the origin
