"""Which physical effects the diagnosis can tell apart, and with which tests: read from
their signatures alone, before any lab data.

Effect A at level a changes the features by its signature's mean change Δ_A(a).
Effect B mimics that best at the level η* in [0, B's largest measured level] that
minimises the norm

    miss_B(A, a) = min over η of || (Δ_A(a) − Δ_B(η)) / s ||,
    s² = σ² + var Δ_A(a) + var Δ_B(η)        (per feature, diagonal),

σ being the diagnosis' noise of a lab-minus-model difference of means
(:func:`bpmpipe.gap.benchmark.diagnostic_noise`: the model's seed scatter times
(1 / replicates + 1 / seeds), plus the model-form term of the numerical artefacts) and
the variances the signatures' own.  A set of tests *tells A and B apart* when the miss
reaches :data:`~bpmpipe.gap.thresholds.DETECTION_NORM` (4 noise sds, the synthetic
benchmark's detectable change) both ways: B cannot mimic A at A's largest measured
level, nor A mimic B at B's.  The largest levels are each effect's strongest evidence;
since a miss is at most the norm of the mimicked change itself, every pair becomes
harder to tell apart towards η = 0.

The features are those the attribution can use (:func:`bpmpipe.gap.benchmark.
attributable`: not functions of others, determined by both signatures; not the
calibration's targets, which re-tuning holds) that the tests of the set measure.  The
sets tried are those that hold the UCS test (every lab data set has it: it is the
calibration's), fewest tests first.  More tests can only raise a miss (a sum over more
features, at every level), so the first set that tells a pair apart names the test that
would separate them.
"""

from itertools import combinations

import numpy as np

from bpmpipe.gap.thresholds import DETECTION_NORM

#: points of the level grid a mimic's level is searched on (η = 0 included)
MIMIC_GRID = 200


def feature_test(name):
    """The test label a feature belongs to (``ucs``, ``bts``, ``triaxial_10MPa``)."""
    return name.split(":")[0]


def test_sets(features):
    """Every set of the tests measuring ``features`` that holds ``ucs``, fewest first
    (then in name order)."""
    others = sorted({feature_test(n) for n in features} - {"ucs"})
    sets = [("ucs",) + extra for k in range(len(others) + 1)
            for extra in combinations(others, k)]
    return sorted(sets, key=lambda s: (len(s), s))


def mimic(target, level, imitator, noise, features):
    """How well ``imitator`` mimics ``target`` at ``level`` over ``features``.

    Parameters
    ----------
    target, imitator : bpmpipe.effects.signature.Signature
    level : float
        A level of ``target`` within its measured range.
    noise : dict
        Feature -> the diagnosis' sd of a lab-minus-model difference.
    features : sequence of str
        Held by both signatures, with a finite positive noise.

    Returns
    -------
    dict
        ``eta`` (the imitator's best level) and ``miss`` (the norm left at it).
    """
    ta = [target.features.index(n) for n in features]
    ti = [imitator.features.index(n) for n in features]
    sigma2 = np.array([noise[n] for n in features]) ** 2
    change, cov = target.at(level)
    wanted, wanted_var = change[ta], np.diag(cov)[ta]
    best = (np.inf, 0.0)
    for eta in np.linspace(0.0, imitator.max_level, MIMIC_GRID + 1):
        made, made_cov = imitator.at(eta)
        scale = sigma2 + wanted_var + np.diag(made_cov)[ti]
        miss = float(np.sqrt(np.sum((wanted - made[ti]) ** 2 / scale)))
        if miss < best[0]:
            best = (miss, float(eta))
    return {"eta": best[1], "miss": best[0]}


def signature_noise(physical, artefacts, replicates):
    """Feature -> the diagnosis' sd of a lab-minus-model difference, from the base runs
    each physical signature holds (their per-seed values at η = 0: the signatures share
    the base model and seeds, so the first that holds a feature gives it), with
    ``replicates`` lab specimens per test and the ``artefacts``' model-form term
    (:func:`bpmpipe.gap.benchmark.diagnostic_noise`)."""
    from bpmpipe.gap.benchmark import diagnostic_noise

    noise = {}
    for signature in physical:
        names = [n for n in signature.features if n not in noise]
        base = signature.attrs["values"][0][:, [signature.features.index(n) for n in names]]
        noise.update(diagnostic_noise(base, names, replicates, artefacts))
    return noise


def separability(signatures, noise):
    """Per pair of physical effects, whether each set of tests tells them apart.

    Parameters
    ----------
    signatures : list of Signature
        The physical effects' signatures.
    noise : dict
        Feature -> the diagnosis' sd of a lab-minus-model difference.

    Returns
    -------
    list of dict
        Per pair (``effects``): ``by_tests``, per set of tests (``tests``, ``features``:
        how many, ``miss_first``: the second's best mimic of the first at its largest
        level, with ``eta_second``, ``miss_second`` and ``eta_first`` the other way,
        ``told_apart``), and ``told_apart_by``: the first set that tells them apart
        (None: none of the measured tests does).
    """
    from bpmpipe.gap.benchmark import attributable
    from bpmpipe.gap.diagnose import TARGET_FEATURES

    pairs = []
    for first, second in combinations(sorted(signatures, key=lambda s: s.effect), 2):
        usable = [n for n in attributable([first, second], first.features)
                  if n not in TARGET_FEATURES
                  and np.isfinite(noise.get(n, np.nan)) and noise[n] > 0]
        rows = []
        for tests in test_sets(usable):
            names = [n for n in usable if feature_test(n) in tests]
            one = mimic(first, first.max_level, second, noise, names)
            other = mimic(second, second.max_level, first, noise, names)
            rows.append({"tests": list(tests), "features": len(names),
                         "miss_first": one["miss"], "eta_second": one["eta"],
                         "miss_second": other["miss"], "eta_first": other["eta"],
                         "told_apart": bool(min(one["miss"], other["miss"])
                                            >= DETECTION_NORM)})
        apart = [r["tests"] for r in rows if r["told_apart"]]
        pairs.append({"effects": [first.effect, second.effect],
                      "levels": [first.max_level, second.max_level], "by_tests": rows,
                      "told_apart_by": apart[0] if apart else None})
    return pairs
