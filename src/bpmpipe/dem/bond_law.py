"""Linear parallel bond (Potyondy & Cundall 2004; PFC's ``linearpbond``): the elastic
law.  Strength and breaking live in :mod:`bpmpipe.dem.breakage`.

References
----------
Potyondy, D.O. & Cundall, P.A. (2004). A bonded-particle model for rock. Int. J. Rock
Mech. Min. Sci. 41, 1329-1364, eqs. 2-6.
"""

import math

from numba import njit

from bpmpipe.dem.constants import PAIR_FASTMATH


# R_bar = lambda_bar * min(R_A, R_B); A = pi R^2, I = pi R^4 / 4, J = pi R^4 / 2
# (Potyondy & Cundall 2004, eq. 3).
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def bond_section(radius_multiplier, ra, rb):
    """Bond radius, area, moment of inertia and polar moment of inertia."""
    rbar = radius_multiplier * min(ra, rb)
    r2 = rbar * rbar
    area = math.pi * r2
    inertia = 0.25 * math.pi * r2 * r2
    return rbar, area, inertia, 2.0 * inertia


@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def bond_section_inverse(rbar):
    """1 / A and R_bar / I (= 2 R_bar / J) from one division, for the stress check."""
    inv = 1.0 / rbar
    inv_area = inv * inv * (1.0 / math.pi)
    return inv_area, 4.0 * inv_area * inv


# k_n_bar = E_bar / L (stiffness per unit area), k_s_bar = k_n_bar / kappa_bar
# (Itasca, linear parallel bond model, deformability method).
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def bond_stiffness(modulus, inv_stiffness_ratio, inv_length):
    """Normal and shear stiffness per unit area of a bond, Pa/m, from 1 / kappa_bar and
    1 / L = 1 / (R_A + R_B) (reciprocals, so the hot loop shares one division)."""
    knb = modulus * inv_length
    return knb, knb * inv_stiffness_ratio


# F_n = k_n A (g - g_0): the bond's normal force from its stretch since installation
# (Potyondy & Cundall 2004, eq. 5 in total form).  PFC sums dF_n = k_n A du_n with
# du_n = v_rel . n dt; under a rigid rotation of the pair that sum drifts by
# |d| (1 - cos d_theta) per step, so a spinning bonded pair shrinks; the total form is
# exactly objective (the gap does not change under rigid motion).
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def bond_normal_force(knb, area, stretch):
    """Normal force of a bond, tension positive, from its stretch g - g_0 (m)."""
    return knb * area * stretch


# F_s = -k_s A delta_s, M_t = -k_s J theta_t, M_b = -k_n I theta_b: Potyondy & Cundall
# (2004), eq. 5, summed over the bond's history, i.e. in total form (twist with k_s J as
# docs/design.md §3 notes): delta_s is the shear part of the displacement of B's bonded
# material point relative to A's, theta the rotation of B relative to A since bonding.
# A linear function of the total state, so the springs store the energy
# |F_s|^2 / (2 k_s A) + M_t^2 / (2 k_s J) + |M_b|^2 / (2 k_n I) whatever the path.
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def bond_shear_and_moments(ksb, knb, inertia, polar, area, dsx, dsy, dsz, theta_t,
                           tbx, tby, tbz):
    """Shear force, twisting moment (about n) and bending moment of a bond on B (A gets
    the opposite) from its total shear displacement ``ds``, twist ``theta_t`` and
    bending rotation ``tb`` (in the contact plane)."""
    ksa = -ksb * area
    kni = -knb * inertia
    return (ksa * dsx, ksa * dsy, ksa * dsz, -ksb * polar * theta_t,
            kni * tbx, kni * tby, kni * tbz)
