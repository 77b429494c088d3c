"""Response surfaces of a campaign: fit, tables, model files, figures, sensitivity.

Each response the dataset's tests measure (:func:`bpmpipe.campaign.layout.campaign_responses`:
UCS, E and nu from the UCS test; BTS and the triaxial peak sigma1 when the design runs
have a Brazilian or triaxial test; sigma_ci / UCS when it is a target) is fitted with
:func:`bpmpipe.rsm.fit_response_surface`, the packing seed of each run as a random
effect (:mod:`bpmpipe.rsm.packing`), to the runs that are done and have a finite
value of it; failed runs and runs without the response are left out and listed in the
fit summary.  The fit is deterministic, so the sensitivity stage refits from the same
dataset with the same options instead of reading back a serialised fit.
"""

import json

import numpy as np
import pandas as pd

from bpmpipe.campaign.collect import (
    STATUS_DONE,
    dataset_factors,
    dataset_levels,
    dataset_tests,
)
from bpmpipe.campaign.layout import (
    BASE_TEST,
    DERIVED_RESPONSES,
    FIT_FIGURES,
    SENSITIVITY_FIGURES,
    TEST_OF,
    campaign_responses,
    dataset_variable,
    derived_value,
    response_variable,
)
from bpmpipe.data.atomic import atomic_path, write_text_atomic
from bpmpipe.data.jsonable import plain
from bpmpipe.doe.coding import CODED_PREFIX
from bpmpipe.errors import InputError
from bpmpipe.rsm import (
    critical_t,
    factor_importance,
    fit_response_surface,
    plots,
    standardized_effects,
    write_fit_tables,
    write_model,
)

#: what the seed paper (Chehrehgani et al., Particuology) found to govern each response
SEED_PAPER_FINDINGS = {
    "young": ("bond.effective_modulus",),
    "ucs": ("bond.tensile_strength", "bond.cohesion"),
}

#: significance level of the sensitivity statements (two-sided t-test of a term)
SIGNIFICANCE = 0.05


def response_values(dataset, response):
    """The values of one response over every run of a campaign dataset (a derived one
    computed from its parts, :func:`bpmpipe.campaign.layout.derived_value`).

    Raises
    ------
    InputError
        If the dataset lacks a variable the response needs.
    """
    derived = response in DERIVED_RESPONSES
    if derived:
        test, *parts = DERIVED_RESPONSES[response]
        names = {part: dataset_variable(test, part) for part in parts}
    else:
        names = {response: response_variable(response)}
    missing = [name for name in names.values() if name not in dataset]
    if missing:
        raise InputError(f"fit of {response}", ", ".join(missing),
                         "a campaign dataset holding it (collect the runs again)")
    columns = {part: dataset[name].to_numpy().astype(float) for part, name in names.items()}
    return derived_value(response, columns) if derived else columns[response]


def response_data(dataset, response):
    """Coded settings and values of one response over the runs that can be fitted.

    Returns
    -------
    coded : pandas.DataFrame
        One column per factor (design order), index the run ids used.
    values : numpy.ndarray
    excluded : list[dict]
        ``{"run": id, "reason": text}`` for every run left out.
    """
    factors = dataset_factors(dataset)
    test = TEST_OF[response]
    which = "" if test == BASE_TEST else f"{test} "
    values = response_values(dataset, response)
    status = dataset[dataset_variable(test, "status")].to_numpy().astype(str)
    messages = dataset[dataset_variable(test, "failure_message")].to_numpy().astype(str)
    runs = dataset["run"].to_numpy().astype(str)
    keep = (status == STATUS_DONE) & np.isfinite(values)
    excluded = []
    for run, ok, state, message, value in zip(runs, keep, status, messages, values,
                                              strict=True):
        if not ok:
            reason = (f"{which}run failed: {message}" if state != STATUS_DONE
                      else f"{response_variable(response)} is {value}")
            excluded.append({"run": str(run), "reason": reason})
    coded = pd.DataFrame({name: dataset[CODED_PREFIX + name].to_numpy().astype(float)[keep]
                          for name in factors}, index=pd.Index(runs[keep], name="run"))
    return coded, values[keep], excluded


def fit_campaign(dataset, *, transforms, eliminate=True, p_to_remove=0.05, derived=()):
    """Fit every response a campaign dataset's tests measure.

    Parameters
    ----------
    dataset : xarray.Dataset
        From :func:`bpmpipe.campaign.collect.collect_runs`.
    transforms : Mapping[str, str]
        Response name -> ``none``, ``log`` or ``boxcox`` (missing: ``none``).
    eliminate : bool
        Hierarchical backward elimination of terms.
    p_to_remove : float
        Elimination threshold.
    derived : Iterable[str]
        Derived responses to fit too (:data:`bpmpipe.campaign.layout.DERIVED_RESPONSES`;
        a campaign fits one when it is a target).

    Returns
    -------
    dict[str, tuple[SurfaceFit, list[dict]]]
        Response name -> (fit, runs left out with the reason).

    Raises
    ------
    InputError
        Naming the response if it cannot be fitted (e.g. too few runs left).
    """
    levels = dataset_levels(dataset)
    seed_of = dict(zip(dataset["run"].to_numpy().astype(str),
                       dataset["seed"].to_numpy().astype(np.int64), strict=True))
    fits = {}
    for response in campaign_responses(dataset_tests(dataset), targets=tuple(derived)):
        coded, values, excluded = response_data(dataset, response)
        seeds = np.array([seed_of[run] for run in coded.index], dtype=np.int64)
        try:
            fit = fit_response_surface(
                coded, values, name=response, factor_ranges=levels,
                transform=transforms.get(response, "none"), eliminate=eliminate,
                p_to_remove=p_to_remove, seeds=seeds)
        except InputError as error:
            raise InputError(f"fit of {response}: {error.parameter}", error.value,
                             f"{error.allowed} ({len(excluded)} runs left out: "
                             + ", ".join(e["run"] for e in excluded) + ")") from None
        fits[response] = (fit, excluded)
    return fits


def write_fit_outputs(fits, layout):
    """Tables, model files, fit figures and the summary of :func:`fit_campaign`.

    Parameters
    ----------
    fits : dict
        From :func:`fit_campaign`.
    layout : CampaignLayout
    """
    summary = {}
    for response, (fit, excluded) in fits.items():
        write_fit_tables(fit, layout.fit_dir, prefix=response)
        with atomic_path(layout.fit_table(response, "diagnostics")) as tmp:
            fit.diagnostics.to_csv(tmp)
        write_model(fit.model, layout.model(response))
        draw = {"predicted_vs_actual": plots.predicted_vs_actual_plot,
                "residuals": plots.residual_plots}
        for figure in FIT_FIGURES:
            draw[figure](fit, layout.fit_figure(response, figure))
        summary[response] = {
            "variable": response_variable(response),
            "transform": fit.model.transform.to_dict(),
            "terms": fit.model.term_labels,
            "eliminated": list(fit.eliminated),
            "excluded_runs": excluded,
            "statistics": plain(fit.statistics),
        }
    write_text_atomic(layout.fit_summary, json.dumps(summary, indent=2) + "\n")
    return summary


def write_sensitivity_outputs(fits, layout):
    """Pareto, main-effect, interaction and contour figures, effect tables, findings.

    The summary states, per response, the factors in order of importance (largest |t|
    of any term containing the factor), which are significant, and whether the seed
    paper's finding (:data:`SEED_PAPER_FINDINGS`) holds: the factors it names are the
    most important ones.
    """
    summary = {}
    for response, (fit, _excluded) in fits.items():
        draw = {"pareto": plots.pareto_chart, "main_effects": plots.main_effects_plot,
                "interactions": plots.interaction_plot, "contour": plots.contour_plot}
        for figure in SENSITIVITY_FIGURES:
            draw[figure](fit, layout.sensitivity_figure(response, figure))
        with atomic_path(layout.effects_table(response)) as tmp:
            standardized_effects(fit).to_csv(tmp)
        summary[response] = sensitivity_finding(fit)
    write_text_atomic(layout.sensitivity_summary, json.dumps(summary, indent=2) + "\n")
    return summary


def sensitivity_finding(fit):
    """Factor importance of one fit and the check of the seed paper's finding."""
    importance = factor_importance(fit).sort_values(ascending=False, kind="stable")
    threshold = critical_t(fit, SIGNIFICANCE)
    ranked = [{"factor": name, "abs_t": float(value), "significant": bool(value > threshold)}
              for name, value in importance.items()]
    finding = {"ranked_factors": ranked, "critical_t": threshold,
               "significance": SIGNIFICANCE}
    expected = SEED_PAPER_FINDINGS.get(fit.model.response)
    if expected and all(name in importance.index for name in expected):
        leaders = list(importance.index[:len(expected)])
        holds = set(leaders) == set(expected)
        finding["seed_paper"] = {
            "expected_governing": list(expected),
            "found_governing": leaders,
            "holds": holds,
            "statement": (
                f"{fit.model.response} is governed by {' and '.join(leaders)} "
                f"(|t| {', '.join(f'{importance[n]:.3g}' for n in leaders)}; next: "
                + (f"{importance.index[len(expected)]} {importance.iloc[len(expected)]:.3g}"
                   if len(importance) > len(expected) else "none")
                + ("); agrees with" if holds else "); differs from")
                + " the seed paper (" + " and ".join(expected) + ")"
            ),
        }
    return finding
