"""Which factors the calibration targets identify: feasible ranges over the solution set.

With fewer targets than factors the settings that hit every target form a family (a
manifold), and "the" pick is one member chosen by a rule.  The solution set here is

    S = { x in the search box : |yhat_r(x) - yhat_r(x*)| <= tol_r for every target r },

x* the pick and tol_r = tolerance x |T_r|: the settings whose predictions of the
targeted responses are those of the pick (the targets themselves when they are hit, the
same compromise when they are not).  For each factor its feasible range over S is found
by two constrained optimisations, min and max of x_i subject to the 2 x (targets)
inequalities, by SLSQP (Kraft 1988, DFVLR-FB 88-28) from the pick and from the other
family members (the set need not be convex).  A factor whose range spans at least
:data:`NOT_IDENTIFIED_SPAN` of the box is *not identified by these targets*: the lab
data leave it free, and its value in the pick is the choice of the rule.

The two *extremes* of the family are the members at the ends of the range of the least
identified factor (widest range); validating them beside the pick shows how much the
free factors matter to what was not targeted.
"""

from dataclasses import dataclass

import numpy as np
from scipy import optimize

#: share of the box width above which a feasible range "spans the design": a factor the
#: targets do not constrain reaches both bounds (span 1.0, found on the synthetic
#: surfaces of tests/rsm/test_identify.py); 0.9 also counts a free factor whose
#: manifold ends in a corner of the box a little short of a bound
NOT_IDENTIFIED_SPAN = 0.9

#: SLSQP settings of the range searches
RANGE_OPTIONS = {"ftol": 1e-10, "maxiter": 300}

#: slack of the constraints when a search's end point is accepted (relative to tol_r)
CONSTRAINT_SLACK = 1e-6


@dataclass(frozen=True, eq=False)
class SolutionSet:
    """Feasible ranges of the factors over the solution set, and its two extremes.

    Attributes
    ----------
    ranges : dict[str, tuple[float, float]]
        Factor -> (lowest, highest) coded value in S.
    identified : dict[str, bool]
        Factor -> False when its range spans :data:`NOT_IDENTIFIED_SPAN` of the box.
    extremes : list[numpy.ndarray]
        Coded settings at the low and high end of the widest range.
    freest : str
        The factor whose range is widest (the extremes vary it most).
    """

    ranges: dict
    identified: dict
    extremes: list
    freest: str


def solution_set(predict, pick, tolerances, coded_bound, factors, starts=()):
    """Feasible range of every factor over the solution set (module docstring).

    Parameters
    ----------
    predict : callable
        x (k,) -> predicted targeted responses (r,).
    pick : numpy.ndarray, shape (k,)
        The chosen settings x*.
    tolerances : numpy.ndarray, shape (r,)
        tol_r > 0 per targeted response.
    coded_bound : float
        Half-width of the search box.
    factors : Sequence[str]
    starts : Iterable[numpy.ndarray]
        Other members of S to start the searches from.

    Returns
    -------
    SolutionSet
    """
    reference = predict(pick)

    def slack(x):
        difference = predict(x) - reference
        return np.concatenate([tolerances - difference, tolerances + difference])

    def inside(x):
        return bool(np.all(slack(x) >= -CONSTRAINT_SLACK * np.concatenate([tolerances] * 2)))

    bounds = [(-coded_bound, coded_bound)] * len(factors)
    origins = [np.asarray(pick, dtype=float)] + [np.asarray(s, dtype=float) for s in starts]
    ranges, ends = {}, {}
    for i, name in enumerate(factors):
        found = {}
        for sign, end in ((1.0, "low"), (-1.0, "high")):
            best = origins[0]
            for origin in origins:
                result = optimize.minimize(lambda x, s=sign, j=i: s * x[j], origin,
                                           method="SLSQP", bounds=bounds,
                                           constraints=[{"type": "ineq", "fun": slack}],
                                           options=RANGE_OPTIONS)
                x = np.clip(result.x, -coded_bound, coded_bound)
                if inside(x) and sign * x[i] < sign * best[i]:
                    best = x
            found[end] = best
        ranges[name] = (float(found["low"][i]), float(found["high"][i]))
        ends[name] = (found["low"], found["high"])
    width = 2.0 * coded_bound
    identified = {name: (high - low) < NOT_IDENTIFIED_SPAN * width
                  for name, (low, high) in ranges.items()}
    freest = max(factors, key=lambda name: ranges[name][1] - ranges[name][0])
    return SolutionSet(ranges=ranges, identified=identified, extremes=list(ends[freest]),
                       freest=freest)
