"""A slow, plain-Python reference of one force evaluation, written from docs/design.md §3
(not from the kernels): contact frame, relative motion of the two material points at the
contact point, linear contact with Coulomb limit, linear parallel bond with its
strength, and the resultant forces and moments about each centre.

A bond is total (hyperelastic) in the positions and in each end's rotation since
bonding (quaternions ``orient_i`` / ``orient_j``, turned first by the exact rotation
exp(omega dt) of this step, scipy's): its material points sit at arms R + g0 / 2 along the
bonding normal turned with each sphere; delta = their separation, delta_s its part normal
to n, theta = the rotation vector of R_B R_A^T.  F_n = k_n A (gap - g0),
F_s = -k_s A delta_s, M_t = -k_s J theta . n, M_b = -k_n I theta_b; the shear force acts
on the centres as F_s (1 - delta . n / d) and its moments have the material arms (the
gradient of the springs' energy).  The linear contact of a bonded pair takes as its
tangential increment the displacement, over the last step, of the contact material
point of B relative to A's: the centres moved by v dt and each sphere turned by omega dt.
An unbonded contact's increment is the relative velocity of the contact point times dt.

History vectors are carried into the new contact plane by removing their normal
component and restoring their magnitude, and then turned about n by the pair's mean
spin ``(w_A + w_B) . n dt / 2`` with an exact (Rodrigues) rotation; the kernels use a
first-order turn, which differs by ``(spin)^3 / 3`` — far below the 1e-10 tolerance for
the spins of the test (``spin`` < 1e-5).
"""

import math

import numpy as np
from scipy.spatial.transform import Rotation

from bpmpipe.dem.constants import BOND_BROKEN, BOND_INTACT, BREAK_SHEAR, BREAK_TENSION


def carry(v, n, spin):
    mag = math.sqrt(float(v @ v))
    if mag == 0.0:
        return np.zeros(3)
    p = v - (v @ n) * n
    pm = math.sqrt(float(p @ p))
    if pm == 0.0:
        return np.zeros(3)
    p = p * (mag / pm)
    return p * math.cos(spin) + np.cross(n, p) * math.sin(spin)


def frame(a, b, pos, vel, angvel, radius, dt):
    d = pos[b] - pos[a]
    dist = math.sqrt(float(d @ d))
    n = d / dist
    gap = dist - radius[a] - radius[b]
    xc = pos[a] + (radius[a] + 0.5 * gap) * n            # middle of the gap/overlap
    va = vel[a] + np.cross(angvel[a], xc - pos[a])
    vb = vel[b] + np.cross(angvel[b], xc - pos[b])
    du = (vb - va) * dt
    du_n = float(du @ n)
    du_s = du - du_n * n
    dth = (angvel[b] - angvel[a]) * dt
    dth_t = float(dth @ n)
    dth_b = dth - dth_t * n
    spin = 0.5 * dt * float((angvel[a] + angvel[b]) @ n)
    return n, gap, xc, du_n, du_s, dth_t, dth_b, spin


def bond_shear_increment(a, b, pos, vel, angvel, radius, dt, n):
    """Tangential relative displacement of the two material points at a bond's contact
    over the last step."""
    old = (pos[b] - vel[b] * dt) - (pos[a] - vel[a] * dt)
    length = math.sqrt(float(old @ old))
    u = old / length
    old_gap = length - radius[a] - radius[b]
    arm_a = radius[a] + 0.5 * old_gap
    arm_b = radius[b] + 0.5 * old_gap
    turn_a = Rotation.from_rotvec(angvel[a] * dt).apply(u) - u
    turn_b = Rotation.from_rotvec(angvel[b] * dt).apply(u) - u
    du = (vel[b] * dt - arm_b * turn_b) - (vel[a] * dt + arm_a * turn_a)
    return du - float(du @ n) * n


def linear_contact(overlap, kn, ks, mu, history, du_s):
    """Normal force magnitude (compression positive) and shear force on B."""
    fn = kn * overlap
    fs = history - ks * du_s
    mag = math.sqrt(float(fs @ fs))
    if mag > mu * fn:
        fs = fs * (mu * fn / mag)
    return fn, fs


def reference_step(snap, laws, dt):
    """Forces, torques and updated histories of one evaluation of ``snap``.

    ``snap`` holds copies of: pos, vel, angvel, radius, gid; bond arrays bi, bj, state,
    fn, fs, mt, mb, contact_fs, tensile, cohesion, crack_gap, rest_gap, rest_normal,
    orient_i, orient_j (before this evaluation's turn); and ``history``, a dict
    {(gid_a, gid_b): shear force} of the unbonded contacts' stored shear forces.
    Unbonded contacts are found by brute force over all pairs.
    """
    pos, vel, angvel, radius, gid = (snap[k] for k in ("pos", "vel", "angvel", "radius",
                                                        "gid"))
    n_p = len(radius)
    force = np.zeros((n_p, 3))
    torque = np.zeros((n_p, 3))
    out = {k: snap[k].copy() for k in ("state", "fn", "fs", "mt", "mb", "contact_fs",
                                        "orient_i", "orient_j")}
    out["contact_history"] = {}
    breaks = []

    def apply(a, b, f, xc):
        force[b] += f
        force[a] -= f
        torque[b] += np.cross(xc - pos[b], f)
        torque[a] += np.cross(xc - pos[a], -f)

    def contact_stiffness(a, b):
        r = min(radius[a], radius[b])
        kn = laws.contact_modulus * math.pi * r * r / (radius[a] + radius[b])
        return kn, kn / laws.contact_ratio

    bonded = set()
    for k in range(len(snap["bi"])):
        a, b = int(snap["bi"][k]), int(snap["bj"][k])
        bonded.add((min(a, b), max(a, b)))
        n, gap, xc, du_n, du_s, dth_t, dth_b, spin = frame(a, b, pos, vel, angvel, radius,
                                                           dt)
        du_s = bond_shear_increment(a, b, pos, vel, angvel, radius, dt, n)
        dist = float(np.linalg.norm(pos[b] - pos[a]))
        f = np.zeros(3)
        if out["state"][k] == BOND_INTACT:
            ra, rb = radius[a], radius[b]
            rbar = laws.radius_multiplier * min(ra, rb)
            area = math.pi * rbar**2
            inertia = math.pi * rbar**4 / 4.0
            polar = math.pi * rbar**4 / 2.0
            knb = laws.bond_modulus / (ra + rb)
            ksb = knb / laws.bond_ratio
            fn = knb * area * (gap - snap["rest_gap"][k])
            ends = []
            for end, name in ((a, "orient_i"), (b, "orient_j")):
                w, x, y, z = snap[name][k]
                turned = Rotation.from_rotvec(angvel[end] * dt) * Rotation.from_quat([x, y, z, w])
                qx, qy, qz, qw = turned.as_quat()
                out[name][k] = np.array([qw, qx, qy, qz]) * math.copysign(1.0, qw * w + qx * x
                                                                          + qy * y + qz * z)
                ends.append(turned)
            g0 = snap["rest_gap"][k]
            arm_a = (ra + 0.5 * g0) * ends[0].apply(snap["rest_normal"][k])
            arm_b = (rb + 0.5 * g0) * ends[1].apply(snap["rest_normal"][k])
            delta = (pos[b] - pos[a]) - arm_a - arm_b
            delta_n = float(delta @ n)
            fs = -ksb * area * (delta - delta_n * n)
            theta = (ends[1] * ends[0].inv()).as_rotvec()
            theta_t = float(theta @ n)
            mt = -ksb * polar * theta_t
            mb = -knb * inertia * (theta - theta_t * n)
            beta = laws.moment_factor
            sigma = fn / area + beta * np.linalg.norm(mb) * rbar / inertia
            tau = np.linalg.norm(fs) / area + beta * abs(mt) * rbar / polar
            sigma_n = fn / area
            if sigma >= snap["tensile"][k]:
                mode = BREAK_TENSION
            elif tau >= snap["cohesion"][k] - sigma_n * laws.tan_friction:
                mode = BREAK_SHEAR
            else:
                mode = 0
            if mode:
                out["state"][k] = BOND_BROKEN
                out["fn"][k], out["mt"][k] = 0.0, 0.0
                out["fs"][k], out["mb"][k] = 0.0, 0.0
                breaks.append((k, mode))
            else:
                out["fn"][k], out["fs"][k], out["mt"][k], out["mb"][k] = fn, fs, mt, mb
                on_b = fs * (1.0 - delta_n / dist) - fn * n   # tension pulls B towards A
                force[b] += on_b
                force[a] -= on_b
                torque[b] += np.cross(-arm_b, fs) + mt * n + mb
                torque[a] += np.cross(arm_a, -fs) - mt * n - mb
        overlap = -gap - snap["crack_gap"][k]
        if overlap > 0.0:
            kn, ks = contact_stiffness(a, b)
            fc, fcs = linear_contact(overlap, kn, ks, laws.friction,
                                     carry(snap["contact_fs"][k], n, spin), du_s)
            out["contact_fs"][k] = fcs
            f = f + fc * n + fcs
        else:
            out["contact_fs"][k] = 0.0
        apply(a, b, f, xc)

    for a in range(n_p):
        for b in range(n_p):
            if gid[a] >= gid[b] or (min(a, b), max(a, b)) in bonded:
                continue
            n, gap, xc, du_n, du_s, dth_t, dth_b, spin = frame(a, b, pos, vel, angvel,
                                                               radius, dt)
            if gap >= 0.0:
                continue
            kn, ks = contact_stiffness(a, b)
            key = (int(gid[a]), int(gid[b]))
            hist = carry(snap["history"].get(key, np.zeros(3)), n, spin)
            fc, fcs = linear_contact(-gap, kn, ks, laws.friction, hist, du_s)
            out["contact_history"][key] = fcs
            apply(a, b, fc * n + fcs, xc)
    return force, torque, out, breaks
