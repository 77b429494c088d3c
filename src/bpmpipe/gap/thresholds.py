"""Levels, bootstrap sizes and tolerances of the gap diagnosis, in one place."""

from scipy.stats import chi2

#: family-wise level of the per-feature discrepancies (Holm) and level of every test of
#: the attribution (the gap test, goodness of fit, improvement by a pair, telling two
#: effects apart)
ALPHA = 0.05
#: coverage of the interval reported for an effect's level eta
INTERVAL_LEVEL = 0.90
#: profile-likelihood cut-off: the chi-square(1) quantile at INTERVAL_LEVEL (Wilks; at
#: the bounds 0 and the largest measured level the interval is truncated there)
PROFILE_CUTOFF = float(chi2.ppf(INTERVAL_LEVEL, 1))
#: parametric-bootstrap draws of each null distribution; (draws + 1) * ALPHA is an
#: integer, so a bootstrap p-value (1 + exceedances) / (draws + 1) can equal ALPHA
BOOTSTRAP_DRAWS = 199
#: outer iterations of a fit: the signature's own covariance is re-evaluated at the
#: fitted level, and the level re-fitted, until it moves less than FIT_TOLERANCE times
#: the largest measured level
FIT_ITERATIONS = 8
FIT_TOLERANCE = 1e-6
#: coordinate-descent sweeps of a pair fit (each an exact 1-D fit of one level)
PAIR_SWEEPS = 20
#: points of the profile grid over one level of a pair (the other level profiled out)
PAIR_PROFILE_POINTS = 81
#: a change is detectable when its norm, in units of the diagnosis' noise (diagonal),
#: reaches this: it sets the synthetic benchmark's smallest drawn levels
#: (:mod:`bpmpipe.gap.synthetic`, where the true change is known) and when two effects'
#: signatures are told apart (:mod:`bpmpipe.gap.separability`)
DETECTION_NORM = 4.0
#: the DEM benchmark's smallest drawn level of an effect is where the gap test finds its
#: measured signature with this probability (:func:`bpmpipe.gap.benchmark.
#: detection_thresholds`)
DETECTION_POWER = 0.8
#: |z| at which the gap map's colour saturates
Z_SATURATION = 4.0
