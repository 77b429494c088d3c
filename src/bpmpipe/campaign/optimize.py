"""The calibration step of a campaign: the optimum of the response surfaces, as a file.

``optimum.json`` is the output of the Snakemake checkpoint ``optimize``: when the
targets are reachable inside the search box, the validation runs are made at its
``pick.natural`` settings; when they are not, no validation run is made, and the file
(and the report) say so, with the nearest reachable predictions and which factor range
to widen, instead of extrapolating.
"""

import json
import math
from pathlib import Path

import pandas as pd

from bpmpipe.campaign.design import axial_distance_of, read_design
from bpmpipe.campaign.layout import BASE_TEST, RESPONSES, campaign_responses
from bpmpipe.data.atomic import atomic_path, write_text_atomic
from bpmpipe.errors import FileInputError, InputError
from bpmpipe.rsm import calibrate, read_model
from bpmpipe.rsm.equivalence import DEFAULT_ALPHA, DEFAULT_POWER, replicates_for_power
from bpmpipe.rsm.packing import fresh_seed_scatter

#: the search boxes: coded half-width 1 (factorial cube) or alpha (axial extremes)
SEARCH_BOXES = ("factorial", "axial")

#: fewest validation seeds of a powered plan: the seeds' own variance needs two
MIN_POWERED_REPLICATES = 2

#: units of the responses, for messages
RESPONSE_UNITS = {"ucs": ("MPa", 1e-6), "young": ("GPa", 1e-9), "poisson": ("", 1.0),
                  "bts": ("MPa", 1e-6), "sigma1": ("MPa", 1e-6)}


def optimize_campaign(model_paths, design_path, *, targets, weights=None, target_sd=None,
                      diagnostic=None, rule="closest-to-centre", search="factorial",
                      tolerance=1e-3, starts=32, seed=0, level=0.95, plan=None):
    """Calibrate: factor settings whose predicted responses hit the targets.

    Parameters
    ----------
    model_paths : Iterable[str]
        The fitted surfaces (``models/<response>.json``), one per response the campaign
        fits (:func:`read_models`), in any order (each file names its response).
    design_path : str
        ``design.csv`` (its axial distance is the bound of the ``axial`` search box).
    targets : Mapping[str, float]
        Response name -> lab value (SI units).
    weights, target_sd : Mapping[str, float], optional
    rule, tolerance, starts, seed, level
        See :func:`bpmpipe.rsm.calibrate`.
    diagnostic : Mapping[str, float], optional
        The lab features not fitted (recorded in the split, for the gap diagnosis).
    plan : Mapping, optional
        Settings of :func:`validation_plan` (``tolerances``, ``replicates``, ``seeds``,
        ``power``, ``alpha``, ``extremes``, ``extreme_replicates``); none: no plan.
    search : {"factorial", "axial"}
        Search box: coded -1..+1, or -alpha..+alpha of the design.

    Returns
    -------
    dict
        The content of ``optimum.json`` (see :func:`optimum_record`).

    Raises
    ------
    InputError
        If the model files are not one per response.
    """
    models = read_models(model_paths)
    coded_bound = 1.0 if search == "factorial" else axial_distance_of(read_design(design_path))
    result = calibrate(models, targets, weights=weights, target_sd=target_sd,
                       coded_bound=coded_bound, rule=rule, n_starts=starts, seed=seed,
                       tolerance=tolerance, level=level)
    record = optimum_record(result, targets=targets, weights=weights or {}, search=search)
    record["split"] = {"targets": dict(targets), "target_sd": dict(target_sd or {}),
                       "diagnostic": dict(diagnostic or {})}
    if plan is not None:
        record["validation_plan"] = validation_plan(models, record, **plan)
    return _finite(record)


def validation_plan(models, record, *, tolerances, replicates, seeds, power=DEFAULT_POWER,
                    alpha=DEFAULT_ALPHA, extremes=True, extreme_replicates=2):
    """How many fresh seeds validate the pick, which, and those of the two extremes.

    Parameters
    ----------
    models : Mapping[str, ResponseSurface]
    record : dict
        The optimum record (its targets, reachability and extremes).
    tolerances : Mapping[str, float]
        Response -> acceptance bound on |mean / target - 1| (the TOST margin / target).
    replicates : int or "power"
        Fixed number of seeds, or the fewest whose TOST reaches ``power`` for every
        target, by :func:`bpmpipe.rsm.equivalence.replicates_for_power` with the
        surface's fresh-seed sd (at least 2, at most ``len(seeds)``).
    seeds : Sequence[int]
        The fresh seeds reserved (:meth:`Campaign.validation_seeds`).
    power, alpha : float
    extremes : bool
        Validate the two extremes of the solution family too.
    extreme_replicates : int
        Seeds of each extreme: the first seeds of the pick's (paired comparison).

    Returns
    -------
    dict
        ``replicates``, ``seeds``, ``needed`` (response -> seeds its TOST needs, None
        when it cannot be computed or exceeds the limit), ``capped`` (the need exceeds
        the seeds reserved), ``power``, ``alpha``, ``extreme_seeds``.
    """
    needed = {}
    for response, target in record["targets"].items():
        tolerance = tolerances.get(response)
        sd, df = fresh_seed_scatter(models.get(response))
        needed[response] = (None if sd is None or not tolerance or sd <= 0 else
                            replicates_for_power(tolerance * abs(target), sd, prior_df=df,
                                                 power=power, alpha=alpha))
    seeds = list(seeds)
    if replicates == "power":
        wanted = [n if n is not None else len(seeds) for n in needed.values()]
        n = min(len(seeds), max([MIN_POWERED_REPLICATES, *wanted]))
    else:
        n = min(len(seeds), int(replicates))
    capped = any(value is None or value > n for value in needed.values())
    chosen = seeds[:n] if record["reachable"] else []
    extreme_seeds = chosen[:extreme_replicates] if extremes and record.get("extremes") else []
    return {"replicates": len(chosen), "seeds": chosen, "needed": needed, "capped": capped,
            "power": power, "alpha": alpha, "extreme_seeds": extreme_seeds}


def planned_seeds(path):
    """Validation seeds of the pick from ``optimum.json`` (none when not reachable)."""
    record = read_optimum(path)
    if not record["reachable"]:
        return []
    return list(record.get("validation_plan", {}).get("seeds", []))


def planned_extreme_runs(path):
    """(end, seed) of every validation run of the two extremes, from ``optimum.json``."""
    record = read_optimum(path)
    seeds = record.get("validation_plan", {}).get("extreme_seeds", []) \
        if record["reachable"] else []
    return [(member["end"], int(seed)) for member in record.get("extremes", [])
            for seed in seeds]


def extreme_settings(path, end):
    """Factor settings of the extreme member ``end`` (``low`` or ``high``)."""
    record = read_optimum(path)
    for member in record.get("extremes", []):
        if member["end"] == end:
            return {name: float(value) for name, value in member["natural"].items()}
    raise FileInputError("optimum", path, f"no extreme member {end!r}")


def read_models(model_paths):
    """The response surfaces in ``model_paths`` by response, in the order of
    :data:`RESPONSES`: one per response, each of a campaign's, and the UCS test's always
    (:class:`InputError` otherwise)."""
    model_paths, models = list(model_paths), {}
    for path in model_paths:
        model = read_model(path)
        if model.response in models:
            raise InputError("models", str(path), f"one file per response; {model.response} "
                                                  "is given twice")
        models[model.response] = model
    required = campaign_responses((BASE_TEST,))
    if not set(required) <= set(models) <= set(RESPONSES):
        raise InputError("models", ", ".join(map(str, model_paths)),
                         "one model file per response: " + ", ".join(required)
                         + ", and those of the other tests the campaign runs ("
                         + ", ".join(sorted(set(RESPONSES) - set(required))) + ")")
    return {response: models[response] for response in RESPONSES if response in models}


def optimum_record(result, *, targets, weights, search):
    """JSON-ready record of a :class:`bpmpipe.rsm.CalibrationResult`.

    Keys: ``reachable``, ``message`` (one paragraph for people), ``rule``, ``search``,
    ``coded_bound``, ``tolerance``, ``level``, ``targets``, ``weights``, ``pick``
    (``coded`` and ``natural`` settings), ``predictions`` (per response: ``target``,
    ``mean``, ``pi_lower``, ``pi_upper``, ``relative_error``), ``max_relative_error``,
    ``family`` (the distinct settings that hit every target), ``widen`` (factor ranges
    that block the targets, with advice).
    """
    summary = result.to_dict()
    widen = [dict(w, config_key=f"factors[{w['factor']}].{w['bound']}") for w in
             summary["widen"]]
    record = {
        "reachable": summary["reachable"],
        "exact": summary["exact"],
        "conflict": summary["conflict"],
        "feasible": summary["feasible"],
        "extremes": summary["extremes"],
        "target_sd": summary["target_sd"],
        "message": _message(result, targets, search),
        "rule": summary["rule"],
        "search": search,
        "coded_bound": summary["coded_bound"],
        "tolerance": summary["tolerance"],
        "level": summary["level"],
        "targets": dict(targets),
        "weights": dict(weights),
        "pick": {"coded": summary["coded"], "natural": summary["natural"]},
        "predictions": summary["predictions"],
        "max_relative_error": summary["max_relative_error"],
        "family": summary["family"],
        "widen": widen,
    }
    return _finite(record)


def _message(result, targets, search):
    """What the calibration found, in words."""
    parts = []
    for response, row in result.predictions.iterrows():
        unit, scale = RESPONSE_UNITS.get(response, ("", 1.0))
        text = f"{response} {row['mean'] * scale:.4g}{' ' + unit if unit else ''}"
        if response in targets:
            text += (f" (target {targets[response] * scale:.4g}, "
                     f"{100 * row['relative_error']:+.2f}%)")
        parts.append(text)
    predicted = "; ".join(parts)
    if result.reachable and not result.exact:
        return (f"no setting inside the {search} search box hits every target; the pick is "
                f"the least-squares compromise in lab sd, which misses none by more than its "
                f"sd: predicted {predicted}")
    if result.reachable:
        return (f"targets reached inside the {search} search box; {len(result.family)} distinct "
                f"solutions, pick by rule {result.rule}: predicted {predicted}")
    advice = "; ".join(w.advice + f" (config: widen factors[{w.factor}] at its {w.bound} end)"
                       for w in result.widen)
    return (f"targets NOT reachable inside the {search} search box (coded +/-"
            f"{result.coded_bound:g}); no extrapolation: the nearest reachable point predicts "
            f"{predicted}. " + (f"To reach them: {advice}." if advice else
                                "No single factor range blocks them; the targets may be "
                                "inconsistent with this model."))


def _finite(value):
    """Replace NaN and inf by None throughout a JSON-ready structure."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_optimum(record, family_path, optimum_path):
    """Write ``family.csv`` and ``optimum.json`` (atomically; the JSON last)."""
    with atomic_path(family_path) as tmp:
        pd.DataFrame(record["family"]).to_csv(tmp, index=False)
    write_text_atomic(optimum_path, json.dumps(record, indent=2, allow_nan=False) + "\n")


def read_optimum(path):
    """Read ``optimum.json``.

    Raises
    ------
    FileInputError
        If the file is missing or not an optimum record.
    """
    try:
        record = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise FileInputError("optimum", path, "no such file (has the optimize step run?)") from None
    except (OSError, ValueError) as error:
        raise FileInputError("optimum", path, f"not JSON ({error})") from None
    if not isinstance(record, dict) or "reachable" not in record or "pick" not in record:
        raise FileInputError("optimum", path, "not an optimum record")
    return record


def validation_settings(path):
    """Factor settings of the validation runs: the natural values of the pick.

    Returns an empty mapping when the targets were not reachable (no validation).
    """
    record = read_optimum(path)
    if not record["reachable"]:
        return {}
    return {name: float(value) for name, value in record["pick"]["natural"].items()}
