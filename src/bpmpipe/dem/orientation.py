"""Orientations as unit quaternions: each bond end's rotation since the bond formed.

A bonded pair's shear and bending are total (path-independent) functions of where its
two spheres are and how far each has turned since bonding (docs/design.md §3,
"hyperelastic bond").  Each bond keeps, per end, the unit quaternion q of that sphere's
rotation since bonding, turned every step by the sphere's step rotation
exp(omega dt) (omega the spatial spin of the half step that moved it), so q is the
product of the sphere's step rotations: the orientation a per-particle quaternion
would hold, kept where it is used and carried by the bond lists across ranks.

Quaternions are (w, x, y, z); the rotation of v by q is q v q*.
References: Kuipers, J.B. (1999). Quaternions and rotation sequences, §5 (product,
rotation operator) and §7 (exponential and logarithm).  LAMMPS's ``bond_style
bpm/rotational`` (after Wang, Y. (2009), Acta Geotech. 4, 117-127) keeps the same total
state, from per-particle quaternions.
"""

import math

from numba import njit

from bpmpipe.dem.constants import PAIR_FASTMATH

#: below this sin(|theta|/2) the rotation vector's atan comes from its series to t^6 (a
#: relative error of t^8 / 9 < 1.2e-17, below rounding); atan2 cost 12 % of the whole
#: benchmark step (A/B, docs/performance.md)
ATAN_SERIES_LIMIT = 1.0e-2


# (a b) = (a_w b_w - a.b, a_w b + b_w a + a x b)  (Kuipers 1999, eq. 5.3)
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def quaternion_product(aw, ax, ay, az, bw, bx, by, bz):
    """The product a b (first b, then a)."""
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + bw * ax + ay * bz - az * by,
            aw * by + bw * ay + az * bx - ax * bz,
            aw * bz + bw * az + ax * by - ay * bx)


# 1 / sqrt(n2) = (3 - n2) / 2 + O((n2 - 1)^2): one Newton step from 1, exact to
# rounding for a product of unit quaternions (n2 - 1 ~ 1e-16); 6 % of the benchmark
# step cheaper than a square root and a division (A/B, docs/performance.md)
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def turned(ew, ex, ey, ez, qw, qx, qy, qz):
    """e q, renormalised (round-off would otherwise drift its norm over 1e5 steps)."""
    w, x, y, z = quaternion_product(ew, ex, ey, ez, qw, qx, qy, qz)
    inv = 1.5 - 0.5 * (w * w + x * x + y * y + z * z)
    return w * inv, x * inv, y * inv, z * inv


# q v q* = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z) (Kuipers 1999, eq. 5.13)
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def rotated(qw, qx, qy, qz, vx, vy, vz):
    """The vector v turned by the unit quaternion q."""
    cx = qy * vz - qz * vy
    cy = qz * vx - qx * vz
    cz = qx * vy - qy * vx
    return (vx + 2.0 * (qw * cx + qy * cz - qz * cy),
            vy + 2.0 * (qw * cy + qz * cx - qx * cz),
            vz + 2.0 * (qw * cz + qx * cy - qy * cx))


# log q = theta: q = (cos(|theta|/2), sin(|theta|/2) theta/|theta|), |theta| <= pi
# (Kuipers 1999, §7.5); q and -q are the same rotation, so w < 0 is flipped.
@njit(cache=True, inline="always", fastmath=PAIR_FASTMATH)
def rotation_vector(qw, qx, qy, qz):
    """The rotation vector theta (rad) of the unit quaternion q."""
    if qw < 0.0:
        qw, qx, qy, qz = -qw, -qx, -qy, -qz
    s = math.sqrt(qx * qx + qy * qy + qz * qz)
    if s < ATAN_SERIES_LIMIT:
        # 2 atan(t) / s = (2 / w)(1 - t^2/3 + t^4/5 - t^6/7), t = s / w
        inv_w = 1.0 / qw
        t2 = s * s * inv_w * inv_w
        factor = 2.0 * inv_w * (1.0 - t2 * (1.0 / 3.0 - t2 * (0.2 - t2 * (1.0 / 7.0))))
    else:
        factor = 2.0 * math.atan2(s, qw) / s
    return qx * factor, qy * factor, qz * factor


# exp(t / 2) = (cos(|t|/2), sin(|t|/2) t/|t|) for the step rotation t = omega dt
# (Kuipers 1999, §7.4): the exact rotation at the constant spin of a leapfrog half step.
@njit(cache=True, fastmath=PAIR_FASTMATH)
def step_rotations(angvel, dt, out):
    """Write each particle's rotation this step, exp(omega dt), as a unit quaternion
    (rows of ``out``, (n, 4))."""
    for p in range(angvel.shape[0]):
        tx = angvel[p, 0] * dt
        ty = angvel[p, 1] * dt
        tz = angvel[p, 2] * dt
        t = math.sqrt(tx * tx + ty * ty + tz * tz)
        if t == 0.0:
            out[p, 0] = 1.0
            out[p, 1] = 0.0
            out[p, 2] = 0.0
            out[p, 3] = 0.0
        else:
            s = math.sin(0.5 * t) / t
            out[p, 0] = math.cos(0.5 * t)
            out[p, 1] = s * tx
            out[p, 2] = s * ty
            out[p, 3] = s * tz
