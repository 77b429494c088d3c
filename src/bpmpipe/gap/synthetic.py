"""Synthetic signature libraries and cases with a known answer, to test and score the
attribution without running the DEM.

A case is built the way real data arise: a model with per-seed covariance Sigma
(correlated features of unequal scales) run on a few seeds; lab replicates of the same
rock, made by a model that differs from the diagnosing one by a model-form offset
(drawn from the numerical artefact's signature, as a different resolution would), plus
the hidden effect(s) at a hidden level.  Each effect's signature is "measured" as the
signature runs do: a mildly non-linear true change, observed at its levels on paired
seeds whose differences scatter with a fraction of Sigma.
"""

from dataclasses import dataclass

import numpy as np

from bpmpipe.effects.registry import NUMERICAL, PHYSICAL
from bpmpipe.effects.signature import Signature
from bpmpipe.errors import InputError
from bpmpipe.gap.residual import normal_draws
from bpmpipe.gap.thresholds import DETECTION_NORM

#: fifteen independent comparable features of a UCS test with lateral strain and a BTS
FEATURES = ("peak_pa", "strain_at_peak", "young_pa", "poisson", "toe_fraction",
            "tangent_profile_10", "tangent_profile_20", "tangent_profile_30",
            "tangent_profile_70", "tangent_profile_90", "rounding", "sigma_ci_pa",
            "sigma_cd_pa", "post_peak_modulus_pa", "bts_pa")
#: measured levels of every synthetic signature, as fractions of its largest level
LEVEL_FRACTIONS = (0.5, 1.0)
#: the common part of the effects' directions: pairwise cosines about its square
COMMON = 0.7
#: sd of the paired-seed differences / seed sd, at the largest level
PAIRED_SCATTER = 0.3
#: curvature of the true change: g(x) = x (1 + c x) / (1 + c), x = eta / largest level
CURVATURE = 0.2
#: Mahalanobis norm of an effect at its largest level, in units of the residual's noise
FULL_NORM = 10.0


@dataclass
class Library:
    """A synthetic world: features, model noise, lab noise and true effects."""

    features: tuple
    scale: np.ndarray
    seed_cov: np.ndarray
    seeds: int
    lab_sd: np.ndarray
    replicates: int
    directions: dict
    max_level: dict
    signatures: list
    artefact: Signature

    def true_change(self, effect, eta):
        """The true (noise-free) change of ``effect`` at level ``eta``."""
        x = eta / self.max_level[effect]
        return self.directions[effect] * x * (1.0 + CURVATURE * x) / (1.0 + CURVATURE)

    def noise_sd(self):
        """The sd of each residual: lab mean and model mean."""
        return np.sqrt(self.lab_sd**2 / self.replicates + np.diag(self.seed_cov) / self.seeds)

    def detection_level(self, effect):
        """The level at which the effect's standardized norm is DETECTION_NORM."""
        x = DETECTION_NORM / FULL_NORM
        return self.max_level[effect] * x


def _correlation(rng, f):
    loadings = rng.normal(size=(f, 3)) * 0.6
    cov = loadings @ loadings.T + np.eye(f)
    d = np.sqrt(np.diag(cov))
    return cov / np.outer(d, d)


def _direction(rng, common, f):
    specific = rng.normal(size=f)
    v = COMMON * common + np.sqrt(1.0 - COMMON**2) * specific
    return v / np.linalg.norm(v)


def _measure(rng, name, kind, change_of, max_level, seed_cov, seeds, base):
    """A Signature measured on paired seeds at LEVEL_FRACTIONS of ``max_level``."""
    levels = np.array(LEVEL_FRACTIONS) * max_level
    f = len(base)
    change, cov = [], []
    for level in levels:
        scatter = PAIRED_SCATTER**2 * (level / max_level) * seed_cov
        diffs = change_of(level) + normal_draws(rng, scatter, seeds)
        change.append(diffs.mean(axis=0))
        cov.append(np.cov(diffs, rowvar=False) / seeds)
    return Signature(name, kind, FEATURES[:f], levels, np.array(change), np.array(cov),
                     base, seeds)


def library(seed, effects=5, features=15, seeds=5, replicates=3):
    """A synthetic library of ``effects`` physical effects over ``features`` features.

    Parameters
    ----------
    seed : int
    effects, features, seeds, replicates : int
        Effects, features (at most 15), model seeds (also the signature runs' paired
        seeds) and lab replicates.

    Returns
    -------
    Library
    """
    if not 1 <= features <= len(FEATURES):
        raise InputError("features", features, f"1 to {len(FEATURES)}")
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.uniform(-3, 8, features)
    sd = scale * rng.uniform(0.03, 0.1, features)
    seed_cov = _correlation(rng, features) * np.outer(sd, sd)
    lab_sd = sd * rng.uniform(0.7, 1.5, features)
    noise = np.sqrt(lab_sd**2 / replicates + sd**2 / seeds)
    common = rng.normal(size=features)
    names = [f"effect_{k}" for k in range(effects)]
    directions = {n: FULL_NORM * noise * _direction(rng, common, features) for n in names}
    max_level = {n: float(rng.choice([0.5, 1.0, 2.0])) for n in names}
    lib = Library(FEATURES[:features], scale, seed_cov, seeds, lab_sd, replicates,
                  directions, max_level, [], None)
    lib.signatures = [_measure(rng, n, PHYSICAL, lambda eta, n=n: lib.true_change(n, eta),
                               max_level[n], seed_cov, seeds, scale) for n in names]
    artefact_direction = 0.5 * noise * rng.normal(size=features)
    lib.artefact = _measure(rng, "resolution", NUMERICAL,
                            lambda eta: artefact_direction * eta, 1.0, 0.1 * seed_cov,
                            seeds, scale)
    return lib


def case(lib, rng, effects=None, out_of_library=None, mismatch=True):
    """Lab table and model seeds of one case.

    Parameters
    ----------
    lib : Library
    rng : numpy.random.Generator
    effects : dict, optional
        Effect name -> true level (none: a control).
    out_of_library : ndarray (F,), optional
        A true change no signature of the library has.
    mismatch : bool
        Make the lab data with a model that differs from the diagnosing one by a
        model-form offset (False: the diagnosing model itself, as at its own resolution).

    Returns
    -------
    lab : dict
        Feature -> {mean, sd, n}.
    model : ndarray (seeds, F)
        The diagnosing model's features on its seeds.
    """
    f = len(lib.features)
    truth = lib.scale.copy()
    for name, eta in (effects or {}).items():
        truth = truth + lib.true_change(name, eta)
    if out_of_library is not None:
        truth = truth + out_of_library
    form = np.abs(lib.artefact.change[-1]) * rng.standard_normal(f) * mismatch
    replicates = truth + form + rng.standard_normal((lib.replicates, f)) * lib.lab_sd
    lab = {n: {"mean": float(replicates[:, i].mean()), "sd": float(replicates[:, i].std(ddof=1)),
               "n": lib.replicates} for i, n in enumerate(lib.features)}
    model = lib.scale + normal_draws(rng, lib.seed_cov, lib.seeds)
    return lab, model


def out_of_library_change(lib, rng, norm):
    """A true change in a direction the library's effects do not span well, of
    standardized norm ``norm``: the part of a random direction orthogonal to all the
    effects' directions (in units of the residual's noise)."""
    noise = lib.noise_sd()
    basis = np.array([lib.directions[s.effect] / noise for s in lib.signatures]).T
    v = rng.normal(size=len(lib.features))
    q, _ = np.linalg.qr(basis)
    v = v - q @ (q.T @ v)
    return norm * noise * v / np.linalg.norm(v)


def benchmark(seed, singles=30, pairs=10, controls=10, outside=10, draws=99,
              replicates=3, seeds=5, mismatch=True):
    """Score the diagnosis (:func:`~bpmpipe.gap.where.discrepancy`, then
    :func:`~bpmpipe.gap.attribute.attribute`) on synthetic cases drawn from ``seed``.

    ``mismatch`` as in :func:`case`.  Levels are drawn uniformly between each effect's
    detection threshold and its largest level, never at a measured level;
    out-of-library changes have a standardized norm uniform in [DETECTION_NORM,
    FULL_NORM].

    Returns
    -------
    dict
        :func:`bpmpipe.gap.score.score` of the cases, with ``wall_s`` and the setting.
    """
    from time import perf_counter

    from bpmpipe.gap.attribute import attribute
    from bpmpipe.gap.score import score
    from bpmpipe.gap.where import discrepancy

    start = perf_counter()
    lib = library(seed, seeds=seeds, replicates=replicates)
    rng = np.random.default_rng(seed + 1)
    names = [s.effect for s in lib.signatures]

    def level(name):
        lo, hi = lib.detection_level(name), lib.max_level[name]
        eta = rng.uniform(lo, hi)
        return eta if not np.any(np.isclose(eta, np.array(LEVEL_FRACTIONS) * hi)) else level(name)

    plans = ([({n: level(n)}, None) for n in rng.choice(names, singles)]
             + [({a: level(a), b: level(b)}, None)
                for a, b in (rng.choice(names, 2, replace=False) for _ in range(pairs))]
             + [({}, None)] * controls + [({}, "outside")] * outside)
    cases = []
    for k, (effects, kind) in enumerate(plans):
        extra = (out_of_library_change(lib, rng, rng.uniform(DETECTION_NORM, FULL_NORM))
                 if kind else None)
        lab, model = case(lib, rng, effects, extra, mismatch)
        gap = discrepancy(lab, lib.features, model, [lib.artefact])
        result = attribute(gap.residual, lib.signatures, seed=seed + k, draws=draws)
        cases.append({"truth": {"effects": {str(n): float(v) for n, v in effects.items()},
                                "in_library": kind is None},
                      "result": result.to_json()})
    scored = score(cases)
    scored.update({"wall_s": perf_counter() - start, "seed": seed, "draws": draws,
                   "replicates": replicates, "seeds": seeds, "mismatch": mismatch,
                   "effects": len(names), "features": len(lib.features)})
    return scored
