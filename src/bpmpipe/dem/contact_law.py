"""Linear contact model (PFC's ``linear``): normal spring in compression, incremental
shear spring with a Coulomb limit.

References
----------
Cundall, P.A. & Strack, O.D.L. (1979). A discrete numerical model for granular
assemblies. Geotechnique 29(1), 47-65.
Itasca (2019). PFC 6.0 documentation, "Linear Model".
"""

import math

from numba import njit

from bpmpipe.dem.constants import PAIR_FASTMATH


# k_n = E* * pi * r^2 / L, r = min(R_A, R_B), L = R_A + R_B  (Itasca, linear model,
# deformability method; docs/design.md §3). For a wall, r = L = R of the ball.
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def normal_stiffness(modulus, ra, rb, inv_length):
    """Normal stiffness of a ball-ball contact from its effective modulus, given
    1 / L = 1 / (R_A + R_B)."""
    r = min(ra, rb)
    return modulus * math.pi * r * r * inv_length


@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def wall_normal_stiffness(modulus, r):
    """Normal stiffness of a ball-wall contact: r = L = ball radius."""
    return modulus * math.pi * r


# F_n = k_n * overlap (compression only); F_s <- F_s - k_s * du_s, |F_s| <= mu * F_n
# (Cundall & Strack 1979, eqs. 4-7).
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def linear_contact(overlap, kn, ks, mu, fsx, fsy, fsz, dux, duy, duz):
    """Normal and shear force of a linear contact.

    Parameters
    ----------
    overlap : float
        Overlap (-gap) in m; the contact is active only where it is positive.
    kn, ks : float
        Normal and shear stiffness, N/m.
    mu : float
        Friction coefficient.
    fsx, fsy, fsz : float
        Shear force carried from the last step, already rotated into the current
        contact plane, N.
    dux, duy, duz : float
        Shear displacement increment of B relative to A this step, m.

    Returns
    -------
    fn, fsx, fsy, fsz : float
        Normal force (compression positive, pushes B away from A) and the new shear
        force on B.  Zero where the contact is open (history is reset).
    """
    if overlap <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    fn = kn * overlap
    fsx -= ks * dux
    fsy -= ks * duy
    fsz -= ks * duz
    fs2 = fsx * fsx + fsy * fsy + fsz * fsz
    limit = mu * fn
    if fs2 > limit * limit:
        scale = limit / math.sqrt(fs2)
        fsx *= scale
        fsy *= scale
        fsz *= scale
    return fn, fsx, fsy, fsz
