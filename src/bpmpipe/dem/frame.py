"""Keeping history vectors in the contact plane as the contact turns.

The shear forces of the linear contacts are incremental (bonds are total,
:mod:`bpmpipe.dem.orientation`): each step they are first carried
into the new contact plane (the normal has turned) and turned with the pair's mean
spin about the normal, then incremented.  The carried vector is the projection onto the
new plane, turned by the spin, and scaled back to its old length exactly, so carrying
is a rotation (the length never drifts), as in the granular models of LAMMPS (pair
gran/hooke/history) and PFC's incremental update.
"""

import math

from numba import njit

from bpmpipe.dem.constants import HISTORY_LOST_FRACTION, PAIR_FASTMATH


@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def carry_into_plane(vx, vy, vz, nx, ny, nz, spin):
    """Project a plane vector onto the new plane (normal n), turn it by ``spin`` radians
    about n, and restore its magnitude.

    A vector whose part in the new plane is at most :data:`HISTORY_LOST_FRACTION` of
    its length (the plane turned by more than ~85 degrees in one step, or a vector of
    round-off lying along n) has no direction left in the plane: it is dropped, never
    inflated.
    """
    v2 = vx * vx + vy * vy + vz * vz
    if v2 == 0.0:
        return 0.0, 0.0, 0.0
    dot = vx * nx + vy * ny + vz * nz
    px = vx - dot * nx
    py = vy - dot * ny
    pz = vz - dot * nz
    p2 = px * px + py * py + pz * pz
    if not p2 > HISTORY_LOST_FRACTION * HISTORY_LOST_FRACTION * v2:
        return 0.0, 0.0, 0.0
    # p + spin * (n x p)
    qx = px + spin * (ny * pz - nz * py)
    qy = py + spin * (nz * px - nx * pz)
    qz = pz + spin * (nx * py - ny * px)
    scale = math.sqrt(v2 / (qx * qx + qy * qy + qz * qz))
    return qx * scale, qy * scale, qz * scale
