"""TOST: known answers, its size and power by simulation, and the seeds a validation needs."""

import numpy as np
import pytest
from scipy import stats

from bpmpipe.errors import InputError
from bpmpipe.rsm.equivalence import pooled_variance, replicates_for_power, tost, tost_power

#: simulated validations per case: the size estimate's sd is sqrt(.05 .95 / 40000) = 0.0011
N_SIMULATIONS = 40_000

#: the default campaign's UCS (issue #13): fresh-seed sd 6.5 MPa on 5 df, target 200 MPa,
#: tolerance 5 %
UCS = {"sd": 6.5, "prior_df": 5.0, "target": 200.0, "margin": 10.0}


def simulate(n, difference, rng, sd, prior_df, target, margin, alpha=0.05):
    """Vectorised TOST decisions (the formula of bpmpipe.rsm.equivalence)."""
    values = target + difference + rng.normal(0.0, sd, (N_SIMULATIONS, n))
    prior = sd**2 * rng.chisquare(prior_df, N_SIMULATIONS) / prior_df
    own = values.var(axis=1, ddof=1) if n > 1 else np.zeros(N_SIMULATIONS)
    df = prior_df + n - 1
    pooled = (prior_df * prior + (n - 1) * own) / df
    se = np.sqrt(pooled / n)
    mean = values.mean(axis=1)
    critical = stats.t.ppf(1 - alpha, df)
    return ((mean - target + margin) / se > critical) & ((mean - target - margin) / se
                                                         < -critical)


def test_tost_matches_one_case_by_hand():
    values = [198.0, 205.0, 201.0]
    result = tost(values, 200.0, 10.0, prior_variance=36.0, prior_df=5.0)
    own_ss = np.sum((np.array(values) - np.mean(values)) ** 2)
    variance = (own_ss + 5 * 36.0) / 7
    se = np.sqrt(variance / 3)
    assert result["df"] == 7 and result["sd"] == pytest.approx(np.sqrt(variance))
    assert result["t_lower"] == pytest.approx((np.mean(values) - 190.0) / se)
    assert result["p"] == pytest.approx(stats.t.cdf((np.mean(values) - 210.0) / se, 7))
    half = stats.t.ppf(0.95, 7) * se
    assert result["interval"] == pytest.approx([np.mean(values) - half, np.mean(values) + half])
    assert result["equivalent"] == (result["interval"][0] > 190 and result["interval"][1] < 210)


@pytest.mark.parametrize("n", [3, 6])
@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_tost_has_its_nominal_size_at_the_margin(n, side):
    rng = np.random.default_rng(int(10 * n + side))
    decisions = simulate(n, side * UCS["margin"], rng, **UCS)
    # at the margin the TOST rejects H0 with probability alpha (less only when the other
    # one-sided test can fail too, which is rare at these se / margin)
    assert 0.045 <= decisions.mean() <= 0.052
    one = tost(np.full(n, UCS["target"] + side * UCS["margin"]), UCS["target"], UCS["margin"],
               prior_variance=UCS["sd"] ** 2, prior_df=UCS["prior_df"])
    assert not one["equivalent"]   # a mean on the margin is never declared equivalent


@pytest.mark.parametrize("n", [2, 4, 6, 9])
def test_power_formula_against_simulation(n):
    rng = np.random.default_rng(n)
    simulated = simulate(n, 0.0, rng, **UCS).mean()
    predicted = tost_power(n, UCS["margin"], UCS["sd"], prior_df=UCS["prior_df"])
    assert predicted == pytest.approx(simulated, abs=0.01)


def test_replicates_for_power_is_the_least_n_with_80_percent():
    n = replicates_for_power(UCS["margin"], UCS["sd"], prior_df=UCS["prior_df"])
    power = [tost_power(k, UCS["margin"], UCS["sd"], prior_df=UCS["prior_df"])
             for k in (n - 1, n)]
    assert power[0] < 0.8 <= power[1]
    # the old acceptance used 3 seeds: far from 80 % power at this scatter
    assert tost_power(3, UCS["margin"], UCS["sd"], prior_df=UCS["prior_df"]) < 0.8


def test_pooled_variance_needs_some_degree_of_freedom():
    with pytest.raises(InputError, match="values"):
        pooled_variance([1.0])
    assert pooled_variance([1.0], 4.0, 3) == (4.0, 3.0)


@pytest.mark.parametrize("kwargs, parameter", [({"margin": 0.0}, "margin"),
                                               ({"alpha": 0.5}, "alpha")])
def test_bad_settings_named(kwargs, parameter):
    arguments = {"margin": 1.0, "alpha": 0.05} | kwargs
    with pytest.raises(InputError, match=parameter):
        tost([1.0, 2.0], 1.5, arguments["margin"], alpha=arguments["alpha"])
