"""Responses read off a uniaxial stress-strain curve (docs/design.md §5).

Definitions follow the ISRM suggested method for the deformability of rock in uniaxial
compression (Bieniawski & Bernede 1979, ISRM SM): the tangent Young's modulus is the
slope of a straight line fitted to the axial stress - axial strain curve over 40-60 % of
the peak stress on the pre-peak branch; Poisson's ratio is minus the ratio of the slopes
of the lateral and axial strain against stress over the same window; the secant modulus
is stress / strain at 50 % of the peak.
"""

import numpy as np

from bpmpipe.errors import SimulationError

WINDOW = (0.4, 0.6)
MIN_WINDOW_POINTS = 3


def ucs_responses(axial_strain, lateral_strain, axial_stress):
    """UCS, tangent and secant E, Poisson's ratio and strain at peak.

    Parameters
    ----------
    axial_strain, lateral_strain, axial_stress : array_like
        The curve, compression positive (lateral expansion is negative strain).

    Returns
    -------
    dict
        ``ucs_pa``, ``young_pa``, ``young_secant_pa``, ``poisson``, ``strain_at_peak``.

    Raises
    ------
    SimulationError
        If the pre-peak branch has fewer than three samples in the 40-60 % window.
    """
    eps = np.asarray(axial_strain, float)
    lat = np.asarray(lateral_strain, float)
    sig = np.asarray(axial_stress, float)
    peak = int(np.argmax(sig))
    ucs = float(sig[peak])
    pre = slice(0, peak + 1)
    window = (sig[pre] >= WINDOW[0] * ucs) & (sig[pre] <= WINDOW[1] * ucs)
    if np.count_nonzero(window) < MIN_WINDOW_POINTS:
        raise SimulationError(
            f"only {np.count_nonzero(window)} samples between 40 % and 60 % of the peak: "
            "sample the curve more often (test.sample_every) or load more slowly")
    s = sig[pre][window]
    young = float(np.polyfit(eps[pre][window], s, 1)[0])
    # nu = -(d eps_lat / d sigma) / (d eps_ax / d sigma)
    poisson = float(np.polyfit(s, lat[pre][window], 1)[0] / np.polyfit(s, eps[pre][window], 1)[0])
    half = 0.5 * ucs
    k = int(np.argmax(sig[pre] >= half))
    if k == 0:
        eps_half = eps[0]
    else:
        eps_half = np.interp(half, [sig[k - 1], sig[k]], [eps[k - 1], eps[k]])
    return {
        "ucs_pa": ucs,
        "young_pa": young,
        "young_secant_pa": float(half / eps_half) if eps_half > 0 else float("nan"),
        "poisson": -poisson,
        "strain_at_peak": float(eps[peak]),
    }
