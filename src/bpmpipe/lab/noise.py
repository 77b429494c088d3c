"""The measurement noise of a sampled signal, estimated from the signal itself.

A lab record is a smooth curve plus the independent noise of its transducers.  The
second difference x[k+1] - 2 x[k] + x[k-1] of such a record removes the smooth part
(its curvature over three samples of a few thousand is far below the noise) and leaves
a combination of three noise samples of variance 6 sigma^2: the difference-based
variance estimator of Gasser, Sroka & Jennen-Steinmetz (1986, Biometrika 73, 625-633).
Its median absolute deviation divided by 0.6745 (the MAD of a unit normal; Hampel 1974,
J. Am. Stat. Assoc. 69, 383-393) makes it robust against the few second differences
where the curve bends sharply (the seating point, the peak, a load step).
"""

import numpy as np

#: the MAD of a standard normal variable; MAD / this estimates its sd (Hampel 1974)
NORMAL_MAD = 0.6744897501960817
#: variance of a second difference of unit white noise: 1 + 4 + 1
SECOND_DIFFERENCE_VARIANCE = 6.0
#: fewer samples than this give no noise estimate (too few second differences)
MIN_NOISE_SAMPLES = 8


def noise_level(signal):
    """Standard deviation of the noise of ``signal`` (same unit), or 0.0 for a record
    too short to tell (fewer than :data:`MIN_NOISE_SAMPLES`).

    sigma = MAD(second differences) / 0.6745 / sqrt(6) (Gasser et al. 1986; Hampel
    1974).  A noise-free smooth curve gives (close to) zero.
    """
    x = np.asarray(signal, float)
    if len(x) < MIN_NOISE_SAMPLES:
        return 0.0
    second = np.diff(x, 2)
    mad = float(np.median(np.abs(second - np.median(second))))
    return mad / NORMAL_MAD / np.sqrt(SECOND_DIFFERENCE_VARIANCE)
