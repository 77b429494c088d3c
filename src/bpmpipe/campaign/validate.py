"""Validation of the calibrated parameters: fresh runs at the optimum against the prediction.

``validation.json`` holds, per response the campaign fits (``ucs``, ``young``,
``poisson``; ``bts`` and ``sigma1`` when its design runs have a Brazilian or triaxial
test, which each validation seed then has too; ``ci_ratio`` when it is a target):

``target``
    The lab value (None for a response without a target).
``predicted``, ``interval``
    The response surface's prediction at the pick and its prediction interval
    ``[pi_lower, pi_upper]`` (coverage ``level``).
``observed``
    Value per validation seed (only runs that are done), and their ``mean``.
``relative_error``
    Of the mean to the target (``mean / target - 1``); ``relative_error_to_predicted``
    of the mean to the prediction.
``inside_interval``
    Per seed, whether the observation lies in the prediction interval;
    ``mean_inside_interval`` the same for the mean.
``tolerance``, ``within_tolerance``
    The bound on |relative_error| from the config, and whether the point estimate is
    inside it (shown; the acceptance is ``equivalent``).
``equivalence``, ``equivalent``
    The acceptance: TOST of |mean - target| < tolerance x target
    (:func:`bpmpipe.rsm.equivalence.tost`) with the fresh-seed variance of the surface
    (s_0 on df_0, :func:`bpmpipe.rsm.packing.fresh_seed_scatter`) pooled with the
    validation seeds', at level ``alpha`` per side; ``equivalent`` is its verdict.
``mean_interval``, ``mean_inside_mean_interval``
    The prediction interval for the mean of as many fresh seeds as were observed, and
    whether the observed mean lies in it: y0 +/- t(df_0) sqrt(s_0^2 / n + x0' C x0), C
    the coefficient covariance (Montgomery, Peck & Vining 2012, section 3.5, with the
    new error's variance s_0^2 / n).  None with a transformed surface.
``observed_sd``, ``observed_mean_ci``, ``target_inside_observed_ci``
    Sample standard deviation of the seeds, the t confidence interval of their mean
    (coverage ``level``, n - 1 degrees of freedom; needs two seeds), and whether the
    target lies in it: if it does, these seeds cannot tell the model's mean from the
    target, whatever ``within_tolerance`` says.
``replicates_for_power``
    Fewest fresh seeds whose TOST declares equivalence with probability ``power`` when
    the model's mean is on target (:func:`bpmpipe.rsm.equivalence.replicates_for_power`).

``refit``
    The surface's terms refitted with the packing model on the design runs plus the
    validation runs: ``runs``, ``predicted`` and ``interval`` at the pick (one fresh
    seed), ``seed_sd``, ``within_seed_sd``, ``fresh_seed_df``.  None without the
    dataset.

Failed validation runs are listed under ``failed_runs`` with the reason.  When the
targets were not reachable there are no validation runs; ``validated`` is false and
``reason`` says why.
"""

import math
from pathlib import Path

import numpy as np
from scipy import stats

from bpmpipe.campaign.collect import STATUS_DONE
from bpmpipe.campaign.fit import response_data
from bpmpipe.campaign.layout import (
    BASE_TEST,
    DERIVED_RESPONSES,
    RESPONSES,
    TEST_OF,
    derived_value,
)
from bpmpipe.campaign.optimize import planned_extreme_runs, read_optimum
from bpmpipe.data.runfile import read_run, run_parameters
from bpmpipe.errors import InputError
from bpmpipe.rsm.equivalence import DEFAULT_ALPHA, DEFAULT_POWER, replicates_for_power, tost
from bpmpipe.rsm.packing import fit_with_packings, fresh_seed_scatter
from bpmpipe.rsm.terms import model_matrix

#: relative tolerance of the check that a validation run was made at the pick
PARAMETER_RTOL = 1e-9


def validation_summary(optimum_path, runs, tolerances, models=None, *, alpha=DEFAULT_ALPHA,
                       power=DEFAULT_POWER, extreme_runs=(), dataset=None):
    """Compare the validation runs with the prediction at the optimum.

    Parameters
    ----------
    optimum_path : str
        ``optimum.json``.
    runs : Mapping[int, str or Sequence[tuple[str, str]]]
        Validation seed -> its UCS run file, or (test, run file) of each of its tests
        (the UCS test and the campaign's other tests); a file of another test than the
        one it is given as is refused.
    tolerances : Mapping[str, float]
        Response name -> acceptance bound on |mean / target - 1|.
    models : Mapping[str, ResponseSurface], optional
        The fitted surfaces, for the interval of the mean, the pooled seed variance of
        the equivalence test and the seeds its power needs.
    alpha : float
        Level of each one-sided test of the TOST.
    power : float
        Power the number of seeds is sized for (``replicates_for_power``).
    extreme_runs : Sequence[str]
        Run files of the family's two extremes, in the order of
        :func:`bpmpipe.campaign.optimize.planned_extreme_runs`.
    dataset : xarray.Dataset, optional
        The campaign dataset: the surfaces are refitted with the validation runs added
        (``refit`` per response; needs ``models``).

    Returns
    -------
    dict
        The content of ``validation.json`` (see the module docstring).

    Raises
    ------
    InputError
        If a run file was made at settings other than the pick (a stale file), or is of
        another test than the one it is given as.
    """
    optimum = read_optimum(optimum_path)
    if not optimum["reachable"]:
        return {"validated": False, "reason": optimum["message"], "widen": optimum["widen"],
                "pick": optimum["pick"], "responses": {}}
    pick = optimum["pick"]["natural"]
    fitted = [response for response in RESPONSES if response in optimum["predictions"]]
    observed = {response: {} for response in fitted}
    failed = []
    for seed, files in sorted(runs.items()):
        for test, path in ([(BASE_TEST, files)] if isinstance(files, str | Path) else files):
            ds = read_run(path)
            params = run_parameters(ds)
            made_by = str(ds.attrs.get("test", BASE_TEST))
            if made_by != test:
                raise InputError(f"{test} validation run on seed {seed}", path,
                                 f"a run file of the {test} test; it is of the {made_by} test")
            for name, value in pick.items():
                if not math.isclose(float(params[name]), float(value),
                                    rel_tol=PARAMETER_RTOL):
                    raise InputError(f"validation run on seed {seed}", path,
                                     f"a run at the pick; it has {name} = {params[name]!r}, "
                                     f"the pick {value!r} (a stale file: delete it and rerun)")
            if ds.attrs.get("status", STATUS_DONE) != STATUS_DONE:
                failed.append({"seed": int(seed), "test": test,
                               "exit_code": int(ds.attrs.get("exit_code", -1)),
                               "reason": str(ds.attrs.get("failure_message", ""))})
                continue
            for response, value in _measured(ds, test, observed).items():
                observed[response][int(seed)] = value

    responses = {}
    for response in fitted:
        prediction = optimum["predictions"][response]
        target = optimum["targets"].get(response)
        values = observed[response]
        mean = float(np.mean(list(values.values()))) if values else None
        low, high = prediction["pi_lower"], prediction["pi_upper"]
        tolerance = tolerances.get(response)
        relative_error = None if mean is None or target is None else mean / target - 1.0
        responses[response] = {
            **_scatter_checks(models.get(response) if models else None, optimum, values,
                              target, tolerance, alpha, power),
            "refit": (None if dataset is None or not models or not values else
                      _refit(dataset, models[response], optimum, values)),
            "target": target,
            "predicted": prediction["mean"],
            "interval": [low, high],
            "level": optimum["level"],
            "observed": {str(seed): value for seed, value in values.items()},
            "mean": mean,
            "relative_error": relative_error,
            "relative_error_to_predicted": (None if mean is None
                                            else mean / prediction["mean"] - 1.0),
            "inside_interval": {str(seed): bool(low <= value <= high)
                                for seed, value in values.items()},
            "mean_inside_interval": None if mean is None else bool(low <= mean <= high),
            "tolerance": tolerance,
            "within_tolerance": (None if relative_error is None or tolerance is None
                                 else bool(abs(relative_error) <= tolerance)),
        }
    return {"validated": True, "pick": optimum["pick"], "seeds": sorted(int(s) for s in runs),
            "failed_runs": failed, "responses": responses,
            "plan": optimum.get("validation_plan"),
            "extremes": _extremes(optimum_path, optimum, extreme_runs, observed)}


def _refit(dataset, surface, optimum, values):
    """The surface's terms refitted with the validation runs added (packing model).

    Each validation run is one more run at the pick on a packing of its own, so it adds
    to the seed-to-seed information of the centre runs: the refit gives the prediction
    at the pick, its fresh-seed interval and the variance components with them.
    """
    coded, observed, _excluded = response_data(dataset, surface.response)
    seed_of = dict(zip(dataset["run"].to_numpy().astype(str),
                       dataset["seed"].to_numpy().astype(np.int64), strict=True))
    seeds = [seed_of[run] for run in coded.index] + [int(seed) for seed in values]
    pick = np.array([[optimum["pick"]["coded"][name] for name in surface.factors]])
    x = np.vstack([coded[list(surface.factors)].to_numpy(dtype=float),
                   np.repeat(pick, len(values), axis=0)])
    z = surface.transform.forward(np.concatenate([observed, list(values.values())]))
    packed = fit_with_packings(model_matrix(x, surface.terms), z, np.array(seeds))
    mean, half = packed.interval(model_matrix(pick, surface.terms), optimum["level"])
    centre, width = float(mean[0, 0]), float(half[0, 0])
    inverse = surface.transform.inverse
    return {"runs": len(seeds), "predicted": float(inverse(np.array([centre]))[0]),
            "interval": [float(inverse(np.array([centre - width]))[0]),
                         float(inverse(np.array([centre + width]))[0])],
            "seed_sd": float(np.sqrt(packed.seed_variance[0])),
            "within_seed_sd": float(np.sqrt(packed.within_variance[0])),
            "fresh_seed_df": float(packed.fresh_df[0])}


def _extremes(optimum_path, optimum, extreme_runs, pick_observed):
    """Observed responses of the family's two extremes beside the pick's, seed by seed.

    ``difference_to_pick`` is the mean over the shared seeds of (extreme - pick): paired
    on the packing, so the packing scatter cancels and what is left is what the free
    factors change.
    """
    planned = planned_extreme_runs(optimum_path)
    if len(planned) != len(extreme_runs):
        raise InputError("extreme runs", list(extreme_runs),
                         f"{len(planned)} files, one per (end, seed) of the plan: {planned}")
    members = {member["end"]: member for member in optimum.get("extremes", [])}
    out = {end: {"varied": member["varied"], "natural": member["natural"],
                 "predicted": member["predicted"],
                 "observed": {response: {} for response in pick_observed}}
           for end, member in members.items() if any(e == end for e, _ in planned)}
    for (end, seed), path in zip(planned, extreme_runs, strict=True):
        ds = read_run(path)
        params = run_parameters(ds)
        for name, value in members[end]["natural"].items():
            if not math.isclose(float(params[name]), float(value), rel_tol=PARAMETER_RTOL):
                raise InputError(f"extreme run {end} on seed {seed}", path,
                                 f"a run at that member; it has {name} = {params[name]!r}, "
                                 f"the member {value!r} (a stale file: delete it and rerun)")
        if ds.attrs.get("status", STATUS_DONE) != STATUS_DONE:
            continue
        for response, value in _measured(ds, BASE_TEST, pick_observed).items():
            out[end]["observed"][response][str(seed)] = value
    for entry in out.values():
        entry["mean"], entry["difference_to_pick"] = {}, {}
        for response, values in entry["observed"].items():
            entry["mean"][response] = float(np.mean(list(values.values()))) if values else None
            shared = [int(s) for s in values if int(s) in pick_observed[response]]
            entry["difference_to_pick"][response] = (
                float(np.mean([values[str(s)] - pick_observed[response][s] for s in shared]))
                if shared else None)
    return out


def _measured(ds, test, responses):
    """The finite values in run file ``ds`` (of ``test``) of those of ``responses`` that
    test measures, a derived response computed from its parts."""
    variables = {name: float(ds[name]) for name in ds.data_vars
                 if ds[name].ndim == 0 and np.issubdtype(ds[name].dtype, np.number)}
    measured = {}
    for response in responses:
        if TEST_OF[response] != test:
            continue
        value = (float(derived_value(response, variables)) if response in DERIVED_RESPONSES
                 else variables.get(RESPONSES[response], math.nan))
        if math.isfinite(value):
            measured[response] = value
    return measured


def _scatter_checks(surface, optimum, values, target, tolerance, alpha, power):
    """The checks that account for packing scatter (see the module docstring)."""
    level = optimum["level"]
    quantile = 0.5 + 0.5 * level
    observed = np.array(list(values.values()), dtype=float)
    n = len(observed)
    out = {"mean_interval": None, "mean_inside_mean_interval": None, "observed_sd": None,
           "observed_mean_ci": None, "target_inside_observed_ci": None,
           "replicates_for_power": None, "equivalence": None, "equivalent": None}
    if n >= 2:
        sd = float(observed.std(ddof=1))
        half = float(stats.t.ppf(quantile, n - 1)) * sd / math.sqrt(n)
        mean = float(observed.mean())
        out |= {"observed_sd": sd, "observed_mean_ci": [mean - half, mean + half]}
        if target is not None:
            out["target_inside_observed_ci"] = bool(mean - half <= target <= mean + half)
    scatter, df = fresh_seed_scatter(surface)
    if target is not None and tolerance and n >= 1 and (scatter is not None or n >= 2):
        out["equivalence"] = tost(observed, target, tolerance * abs(target),
                                  prior_variance=None if scatter is None else scatter**2,
                                  prior_df=df, alpha=alpha)
        out["equivalent"] = out["equivalence"]["equivalent"]
    if scatter is None:
        return out
    t = float(stats.t.ppf(quantile, df))
    coded = np.array([[optimum["pick"]["coded"][name] for name in surface.factors]])
    rows = model_matrix(coded, surface.terms)
    centre = float(rows[0] @ surface.coefficients)
    fit_variance = float(rows[0] @ surface.covariance @ rows[0])
    if n >= 1:
        half = t * math.sqrt(scatter**2 / n + fit_variance)
        out["mean_interval"] = [centre - half, centre + half]
        out["mean_inside_mean_interval"] = bool(abs(observed.mean() - centre) <= half)
    if target is not None and tolerance:
        out["replicates_for_power"] = replicates_for_power(
            tolerance * abs(target), scatter, prior_df=df, power=power, alpha=alpha)
    return out
