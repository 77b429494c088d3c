"""Factor settings that make the response surfaces hit lab targets.

Objective: weighted least squares on the residuals scaled by the lab scatter,

    f(x) = sum_r w_r * ((yhat_r(x) - T_r) / s_r)**2,

yhat_r the point prediction of response r (natural scale) at coded settings x, T_r its
target and s_r its lab standard deviation (``target_sd``; |T_r| where none is given,
i.e. the relative error) (Myers, Montgomery & Anderson-Cook, *Response Surface
Methodology*, 4th ed., 2016, chapter 6, multiple responses), minimised with L-BFGS-B
from many starts: the design centre plus a seeded Latin hypercube (McKay, Beckman & Conover 1979,
Technometrics 21:239) filling the search box.

Search box.  The default box is the factorial cube [-1, 1]**k, not the axial box
[-alpha, alpha]**k: along the axes the axial runs support the fit up to alpha, but the
corners of the axial box are far from every run and a quadratic fitted to a CCD is
unsupported there.  Pass ``coded_bound=alpha`` to search the axial box anyway.  The
optimiser never leaves the box: it does not extrapolate.

With more factors than targets the solutions form a family (a manifold of settings that
hit every target).  The multistart optima that hit all targets within ``tolerance``
(largest absolute relative error) are the family, deduplicated by coded distance.  One
member is then chosen by ``rule``:

``"closest-to-centre"`` (default)
    the least coded norm |x| among settings that hit all targets;
``"min-<factor>"`` / ``"max-<factor>"``
    the least / greatest coded value of that factor among those settings.

The choice is polished by SLSQP (Kraft 1988, DFVLR-FB 88-28): minimise the rule's
criterion subject to yhat_r(x) = T_r and the box, started from the best family
members; the polished point replaces the best member if it hits the targets.

If no start gets every relative error within ``tolerance`` the pick is the least f (a
compromise).  It is accepted (``reachable``) when it misses no target by more than that
target's lab sd; otherwise the targets are in *conflict* and every target's residual is
reported (``conflict``), never only the weighted sum.  Whatever the case, the solution
set around the pick gives each factor's feasible range and says which factors the
targets leave free (:mod:`bpmpipe.rsm.identify`).

If the targets are neither hit nor within their lab sd, they are not reachable inside
the box.  The result says so (``reachable=False``), gives the
predictions at the best point found, and lists the factors to widen: those on a bound
of the box at the best point where moving outwards would still lower f.
"""

import math
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np
import pandas as pd
from scipy import optimize
from scipy.stats import qmc

from bpmpipe.doe.coding import coded_column, to_natural
from bpmpipe.errors import InputError
from bpmpipe.rsm.identify import solution_set
from bpmpipe.rsm.model import DEFAULT_LEVEL, as_surface

#: default largest absolute relative error that counts as hitting a target
DEFAULT_TOLERANCE = 1e-3

#: default half-width of the coded search box (the factorial cube)
DEFAULT_CODED_BOUND = 1.0

#: default number of optimiser starts (the centre and a Latin hypercube)
DEFAULT_STARTS = 32

#: default rule choosing one member of the family of solutions
DEFAULT_RULE = "closest-to-centre"

#: coded distance below which two optima count as the same family member
FAMILY_MIN_DISTANCE = 0.05

#: number of best family members the SLSQP polish starts from
POLISH_STARTS = 8

#: coded distance from a bound within which a factor sits on it
ON_BOUND = 1e-6

#: coded step of the one-sided difference that tests whether to widen a bound
SLOPE_STEP = 1e-6

#: least objective decrease per coded unit outwards that makes a bound worth widening
SLOPE_TOLERANCE = 1e-8

#: L-BFGS-B settings: tight, because a target hit is an objective near 0
LBFGSB_OPTIONS = {"ftol": 1e-15, "gtol": 1e-12, "maxiter": 2000}

#: SLSQP settings of the polish
SLSQP_OPTIONS = {"ftol": 1e-12, "maxiter": 500}


@dataclass(frozen=True)
class Widening:
    """A factor range that blocks the targets: which end to move, and the advice text."""

    factor: str
    bound: str
    advice: str


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """Result of :func:`calibrate`.

    Attributes
    ----------
    reachable : bool
        True if the chosen settings hit every target within ``tolerance``, or (with a
        lab sd for every target) miss none by more than its sd.
    exact : bool
        True if they hit every target within ``tolerance``.
    conflict : list[dict]
        Empty, or when some target is missed by more than its lab sd: one entry per
        target (``response``, ``target``, ``predicted``, ``residual``, ``in_sd``,
        ``relative_error``, ``conflicting``), so that no miss hides in the weighted sum.
    feasible : pandas.DataFrame
        Index ``factor``; ``coded_low``, ``coded_high`` (and ``low``, ``high`` natural,
        when ranges are known), ``identified``: each factor's range over the solution
        set (:mod:`bpmpipe.rsm.identify`).
    extremes : list[dict]
        The two members of the solution set at the ends of the least identified factor's
        range: ``varied``, ``end``, ``coded``, ``natural``, ``predicted``.
    target_sd : dict
        The lab standard deviations given.
    rule : str
        The rule used to choose among the family.
    coded : dict[str, float]
        Chosen coded settings (the best point found when not reachable).
    natural : dict[str, float] or None
        The same in natural units, if the models carry factor ranges.
    predictions : pandas.DataFrame
        Index ``response`` (every model); columns ``target`` (NaN if none),
        ``mean``, ``pi_lower``, ``pi_upper``, ``relative_error``.
    family : pandas.DataFrame
        Distinct settings that hit every target, by increasing coded norm; columns
        ``coded.<factor>``, ``<factor>`` (natural, if ranges are known),
        ``predicted.<response>``, ``objective``, ``max_relative_error``,
        ``coded_norm``.  Empty when not reachable.
    widen : tuple[Widening, ...]
        Factor ranges to widen; empty when reachable.
    max_relative_error : float
        Largest absolute relative error of the targets at ``coded``.
    coded_bound : float
    tolerance : float
    level : float
        Coverage of the prediction intervals.
    """

    reachable: bool
    exact: bool
    conflict: list
    feasible: pd.DataFrame
    extremes: list
    target_sd: dict
    rule: str
    coded: dict
    natural: dict | None
    predictions: pd.DataFrame
    family: pd.DataFrame
    widen: tuple
    max_relative_error: float
    coded_bound: float
    tolerance: float
    level: float

    def to_dict(self):
        """JSON-serialisable summary (NaN targets written as None)."""
        predictions = self.predictions.astype(object).where(self.predictions.notna(), None)
        feasible = self.feasible.reset_index().to_dict(orient="records")
        return {
            "reachable": self.reachable,
            "exact": self.exact,
            "conflict": self.conflict,
            "feasible": feasible,
            "extremes": self.extremes,
            "target_sd": self.target_sd,
            "rule": self.rule,
            "coded": self.coded,
            "natural": self.natural,
            "predictions": predictions.to_dict(orient="index"),
            "family": self.family.to_dict(orient="records"),
            "widen": [vars(w) for w in self.widen],
            "max_relative_error": self.max_relative_error,
            "coded_bound": self.coded_bound,
            "tolerance": self.tolerance,
            "level": self.level,
        }


def calibrate(
    models,
    targets,
    *,
    weights=None,
    target_sd=None,
    coded_bound=DEFAULT_CODED_BOUND,
    rule=DEFAULT_RULE,
    n_starts=DEFAULT_STARTS,
    seed=0,
    tolerance=DEFAULT_TOLERANCE,
    level=DEFAULT_LEVEL,
):
    """Find coded factor settings whose predicted responses hit the targets.

    Parameters
    ----------
    models : Mapping[str, ResponseSurface or dict]
        Response name -> fitted surface (or its model-file dict).  All must share the
        same factors; responses without a target are predicted but not optimised.
    targets : Mapping[str, float]
        Response name -> target value (natural units, non-zero).
    weights : Mapping[str, float], optional
        Response name -> weight w_r > 0 of its squared scaled residual (default 1).
        Weights matter only when the targets cannot all be hit.
    target_sd : Mapping[str, float], optional
        Response name -> lab standard deviation s_r > 0 of the target.  The residual of
        a target with one is scaled by it, (yhat_r - T_r) / s_r; without, by |T_r| (the
        relative error).  A target the pick misses by more than s_r is a conflict.
    coded_bound : float
        Half-width b of the search box [-b, b]**k (default 1: the factorial cube; see
        the module docstring).
    rule : str
        ``"closest-to-centre"``, ``"min-<factor>"`` or ``"max-<factor>"``.
    n_starts : int
        Number of optimiser starts (>= 1): the centre, then a Latin hypercube.
    seed : int
        Seed of the Latin hypercube; the result is deterministic given the seed.
    tolerance : float
        Largest absolute relative error that counts as a hit, in (0, 1).
    level : float
        Coverage of the prediction intervals at the chosen settings.

    Returns
    -------
    CalibrationResult
    """
    surfaces = _checked_models(models)
    factors = next(iter(surfaces.values())).factors
    ranges = _factor_ranges(surfaces)
    names, values, scale = _checked_targets(targets, weights, surfaces)
    spread = _checked_spread(target_sd, names, values)
    _check_settings(coded_bound, n_starts, seed, tolerance, level)
    criterion, rule = _rule_criterion(rule, factors)
    targeted = [surfaces[name] for name in names]

    def predict(x):
        return np.array([s.mean(x)[0] for s in targeted])

    def relative_errors(x):
        return predict(x) / values - 1.0

    def objective(x):
        return float(np.sum(scale * ((predict(x) - values) / spread) ** 2))

    bounds = [(-coded_bound, coded_bound)] * len(factors)
    optima = [
        optimize.minimize(objective, start, method="L-BFGS-B", bounds=bounds,
                          options=LBFGSB_OPTIONS).x
        for start in _starts(len(factors), coded_bound, n_starts, seed)
    ]
    optima = [np.clip(x, -coded_bound, coded_bound) for x in optima]
    worst_error = [float(np.max(np.abs(relative_errors(x)))) for x in optima]
    hits = [x for x, error in zip(optima, worst_error, strict=True) if error <= tolerance]

    if hits:
        family = _deduplicate(sorted(hits, key=criterion))
        chosen = _polish(family, criterion, relative_errors, bounds, tolerance)
        widen = ()
    else:
        family = []
        chosen = optima[int(np.argmin([objective(x) for x in optima]))]
    conflict = _conflict(names, predict(chosen), values, target_sd)
    reachable = bool(hits) or (target_sd is not None and not conflict
                               and set(target_sd) >= set(names))
    widen = () if reachable else _bounds_to_widen(chosen, objective, coded_bound, factors,
                                                  ranges)
    solutions = solution_set(predict, chosen, tolerance * np.abs(values), coded_bound,
                             factors, starts=family[:POLISH_STARTS])

    return CalibrationResult(
        reachable=reachable,
        exact=bool(hits),
        conflict=conflict,
        feasible=_feasible_table(solutions, factors, ranges),
        extremes=[_member(x, factors, ranges, names, targeted, solutions.freest, end)
                  for x, end in zip(solutions.extremes, ("low", "high"), strict=True)],
        target_sd=dict(target_sd or {}),
        rule=rule,
        coded=dict(zip(factors, map(float, chosen), strict=True)),
        natural=None if ranges is None else _natural(chosen, factors, ranges),
        predictions=_predictions(surfaces, dict(zip(names, values, strict=True)), chosen,
                                 level),
        family=_family_table(family, factors, ranges, names, targeted, objective,
                             relative_errors),
        widen=widen,
        max_relative_error=float(np.max(np.abs(relative_errors(chosen)))),
        coded_bound=float(coded_bound),
        tolerance=float(tolerance),
        level=float(level),
    )


def _checked_spread(target_sd, names, values):
    """Residual scale per target: its lab sd, else |target| (relative error)."""
    target_sd = {} if target_sd is None else dict(target_sd)
    for name, sd in target_sd.items():
        if name not in names:
            raise InputError(f"target_sd[{name!r}]", sd, "the sd of a targeted response: "
                             + ", ".join(names))
        if not (_is_number(sd) and sd > 0):
            raise InputError(f"target_sd[{name!r}]", sd, "a finite number > 0")
    return np.array([float(target_sd.get(name, abs(value)))
                     for name, value in zip(names, values, strict=True)])


def _conflict(names, predicted, values, target_sd):
    """Every target's residual when one is missed by more than its lab sd, else []."""
    if not target_sd:
        return []
    rows = []
    for name, yhat, target in zip(names, predicted, values, strict=True):
        sd = target_sd.get(name)
        in_sd = None if sd is None else float((yhat - target) / sd)
        rows.append({"response": name, "target": float(target), "predicted": float(yhat),
                     "residual": float(yhat - target), "in_sd": in_sd,
                     "relative_error": float(yhat / target - 1.0),
                     "conflicting": bool(in_sd is not None and abs(in_sd) > 1.0)})
    return rows if any(row["conflicting"] for row in rows) else []


def _feasible_table(solutions, factors, ranges):
    """Feasible range of each factor over the solution set, coded and natural."""
    rows = []
    for name in factors:
        low, high = solutions.ranges[name]
        row = {"factor": name, "coded_low": low, "coded_high": high}
        if ranges is not None:
            row |= {"low": float(to_natural(low, *ranges[name])),
                    "high": float(to_natural(high, *ranges[name]))}
        rows.append(row | {"identified": bool(solutions.identified[name])})
    return pd.DataFrame(rows).set_index("factor")


def _member(x, factors, ranges, names, targeted, varied, end):
    """One extreme member of the solution set, JSON-ready."""
    return {"varied": varied, "end": end,
            "coded": dict(zip(factors, map(float, x), strict=True)),
            "natural": None if ranges is None else _natural(x, factors, ranges),
            "predicted": {n: float(s.mean(x[None, :])[0])
                          for n, s in zip(names, targeted, strict=True)}}


def _checked_models(models):
    """Response name -> ResponseSurface, all over the same factors."""
    if not hasattr(models, "items") or not models:
        raise InputError("models", models, "a non-empty mapping response -> response surface")
    surfaces = {name: as_surface(model) for name, model in models.items()}
    factor_sets = {surface.factors for surface in surfaces.values()}
    if len(factor_sets) != 1:
        raise InputError("models", sorted(factor_sets), "surfaces over the same factors")
    return surfaces


def _checked_targets(targets, weights, surfaces):
    """Names, target values and weights of the targeted responses, as arrays."""
    if not hasattr(targets, "items") or not targets:
        raise InputError("targets", targets, "a non-empty mapping response -> target")
    weights = {} if weights is None else dict(weights)
    names = list(targets)
    for name in names:
        value = targets[name]
        if name not in surfaces:
            raise InputError(f"targets[{name!r}]", value,
                             "a response with a model: one of " + ", ".join(surfaces))
        if not (_is_number(value) and value != 0):
            raise InputError(f"targets[{name!r}]", value, "a finite, non-zero number")
    for name, weight in weights.items():
        if name not in targets:
            raise InputError(f"weights[{name!r}]", weight, "a weight of a targeted response")
        if not (_is_number(weight) and weight > 0):
            raise InputError(f"weights[{name!r}]", weight, "a finite number > 0")
    values = np.array([float(targets[name]) for name in names])
    scale = np.array([float(weights.get(name, 1.0)) for name in names])
    return names, values, scale


def _check_settings(coded_bound, n_starts, seed, tolerance, level):
    """Raise :class:`InputError` for an invalid optimiser setting."""
    if not (_is_number(coded_bound) and coded_bound > 0):
        raise InputError("coded_bound", coded_bound, "a finite number > 0")
    if not (_is_whole(n_starts) and n_starts >= 1):
        raise InputError("n_starts", n_starts, "a whole number >= 1")
    if not (_is_whole(seed) and seed >= 0):
        raise InputError("seed", seed, "a whole number >= 0")
    if not (_is_number(tolerance) and 0 < tolerance < 1):
        raise InputError("tolerance", tolerance, "a number in (0, 1)")
    if not (_is_number(level) and 0 < level < 1):
        raise InputError("level", level, "a number in (0, 1)")


def _is_number(value):
    """True for a finite real number that is not a bool."""
    return isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)


def _is_whole(value):
    """True for an integer that is not a bool."""
    return isinstance(value, Integral) and not isinstance(value, bool)


def _rule_criterion(rule, factors):
    """The function of coded x that ``rule`` minimises, and the rule's canonical name."""
    if rule in ("closest-to-centre", "closest-to-center"):
        return (lambda x: float(np.dot(x, x))), "closest-to-centre"
    direction, _, name = str(rule).partition("-")
    if direction in ("min", "max") and name in factors:
        i = factors.index(name)
        sign = 1.0 if direction == "min" else -1.0
        return (lambda x: sign * float(x[i])), rule
    raise InputError("rule", rule, "closest-to-centre, min-<factor> or max-<factor> with "
                     "<factor> one of " + ", ".join(factors))


def _starts(n_factors, coded_bound, n_starts, seed):
    """The design centre, then n_starts - 1 Latin-hypercube points in the box."""
    sampler = qmc.LatinHypercube(d=n_factors, rng=np.random.default_rng(seed))
    cloud = coded_bound * (2.0 * sampler.random(n_starts - 1) - 1.0)
    return np.vstack([np.zeros((1, n_factors)), cloud])


def _deduplicate(points):
    """Keep each point unless one already kept lies within :data:`FAMILY_MIN_DISTANCE`."""
    kept = []
    for x in points:
        if all(np.linalg.norm(x - y) >= FAMILY_MIN_DISTANCE for y in kept):
            kept.append(x)
    return kept


def _polish(family, criterion, relative_errors, bounds, tolerance):
    """Best point by ``criterion`` among the family and its SLSQP-polished members."""
    low, high = bounds[0]
    candidates = list(family)
    constraint = {"type": "eq", "fun": relative_errors}
    for start in family[:POLISH_STARTS]:
        result = optimize.minimize(criterion, start, method="SLSQP", bounds=bounds,
                                   constraints=[constraint], options=SLSQP_OPTIONS)
        x = np.clip(result.x, low, high)
        if np.max(np.abs(relative_errors(x))) <= tolerance:
            candidates.append(x)
    return min(candidates, key=criterion)


def _bounds_to_widen(x, objective, coded_bound, factors, ranges):
    """Factors on a bound at ``x`` whose outward move would lower the objective.

    The slope is a one-sided difference taken inside the box, so nothing is evaluated
    beyond it.  ``ranges`` (or None) gives the natural value of the bound in the advice.
    """
    widen = []
    here = objective(x)
    for i, name in enumerate(factors):
        step = np.zeros_like(x)
        step[i] = SLOPE_STEP
        if x[i] >= coded_bound - ON_BOUND:
            outward_slope = (here - objective(x - step)) / SLOPE_STEP
            bound, verb = "high", "raise"
        elif x[i] <= -coded_bound + ON_BOUND:
            outward_slope = (here - objective(x + step)) / SLOPE_STEP
            bound, verb = "low", "lower"
        else:
            continue
        if outward_slope < -SLOPE_TOLERANCE:
            advice = f"{verb} the {bound} level of {name}"
            if ranges is not None:
                sign = 1.0 if bound == "high" else -1.0
                value = to_natural(sign * coded_bound, *ranges[name])
                advice += f" (now {value:g} at coded {sign * coded_bound:+g})"
            widen.append(Widening(name, bound, advice))
    return tuple(widen)


def _factor_ranges(surfaces):
    """The factor ranges the models carry (they must agree), or None if any lacks them."""
    found = [s.factor_ranges for s in surfaces.values()]
    if any(r is None for r in found):
        return None
    if any(r != found[0] for r in found[1:]):
        raise InputError("models", "different factor_ranges", "surfaces over the same ranges")
    return found[0]


def _natural(x, factors, ranges):
    """Coded settings in natural units, by factor name."""
    return {name: float(to_natural(x[i], *ranges[name])) for i, name in enumerate(factors)}


def _predictions(surfaces, targets, x, level):
    """Prediction and interval of every response at ``x``, with target and relative error."""
    rows = {}
    for name, surface in surfaces.items():
        predicted = surface.predict(x[None, :], level=level).iloc[0]
        target = targets.get(name, math.nan)
        rows[name] = {"target": target, "mean": predicted["mean"],
                      "pi_lower": predicted["pi_lower"], "pi_upper": predicted["pi_upper"],
                      "relative_error": predicted["mean"] / target - 1.0}
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "response"
    return table


def _family_table(family, factors, ranges, names, targeted, objective, relative_errors):
    """The family of solutions as a table, by increasing coded norm."""
    rows = []
    for x in family:
        row = {coded_column(name): float(x[i]) for i, name in enumerate(factors)}
        if ranges is not None:
            row |= _natural(x, factors, ranges)
        row |= {f"predicted.{n}": float(s.mean(x)[0]) for n, s in zip(names, targeted,
                                                                     strict=True)}
        row |= {"objective": objective(x),
                "max_relative_error": float(np.max(np.abs(relative_errors(x)))),
                "coded_norm": float(np.linalg.norm(x))}
        rows.append(row)
    columns = [coded_column(name) for name in factors] + (list(factors) if ranges else [])
    columns += [f"predicted.{n}" for n in names]
    columns += ["objective", "max_relative_error", "coded_norm"]
    table = pd.DataFrame(rows, columns=columns)
    return table.sort_values("coded_norm", kind="stable", ignore_index=True)
