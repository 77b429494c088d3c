"""Strength of a parallel bond and the decision to break it (Potyondy & Cundall 2004).

Kept apart from the elastic law: :mod:`bpmpipe.dem.bond_law` says how the bond loads,
this module says when it fails.
"""

import math

from numba import njit

from bpmpipe.dem.constants import BREAK_SHEAR, BREAK_TENSION, PAIR_FASTMATH


# sigma = F_n / A + beta |M_b| R / I (tension positive), tau = |F_s| / A + beta |M_t| R / J
# (Potyondy & Cundall 2004, eq. 6, with the moment-contribution factor beta of PFC 5+).
# Called with 1 / A and R / I (R / J = R / (2 I)) so the hot loop divides once per bond.
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def bond_stresses(fn, fsx, fsy, fsz, mt, mbx, mby, mbz, inv_area, r_over_i, beta):
    """Maximum tensile and shear stress at the bond periphery, and the normal stress."""
    sigma_n = fn * inv_area
    mb = math.sqrt(mbx * mbx + mby * mby + mbz * mbz)
    fs = math.sqrt(fsx * fsx + fsy * fsy + fsz * fsz)
    sigma = sigma_n + beta * mb * r_over_i
    tau = fs * inv_area + beta * abs(mt) * 0.5 * r_over_i
    return sigma, tau, sigma_n


# tension if sigma >= sigma_c, else shear if tau >= c - sigma_n tan(phi)
# (PFC linearpbond; docs/design.md §3: compression, sigma_n < 0, raises the shear strength).
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def break_mode(sigma, tau, sigma_n, tensile_strength, cohesion, tan_friction):
    """0 if the bond holds, else :data:`BREAK_TENSION` or :data:`BREAK_SHEAR`."""
    if sigma >= tensile_strength:
        return BREAK_TENSION
    if tau >= cohesion - sigma_n * tan_friction:
        return BREAK_SHEAR
    return 0
