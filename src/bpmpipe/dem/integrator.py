"""Time integration: central differences (leapfrog, as PFC) with local damping.

v(t + dt/2) = v(t - dt/2) + dt (F + F_d) / m,   x(t + dt) = x(t) + dt v(t + dt/2),
and the same for the spin with the moment and the moment of inertia of a solid sphere.
Local non-viscous damping F_d = -alpha |F| sign(v) per component
(Cundall 1987; Potyondy & Cundall 2004, eq. 1; Itasca PFC "local damping").
"""

from numba import njit


@njit(cache=True, inline="always")
def _damped(f, v, alpha):
    if alpha == 0.0 or v == 0.0:
        return f
    if v > 0.0:
        return f - alpha * abs(f)
    return f + alpha * abs(f)


@njit(cache=True)
def leapfrog(pos, vel, angvel, force, torque, mass, inertia, radius, driven, dt, alpha):
    """Advance every particle one step; driven particles keep their velocity and spin.

    Returns the largest squared speed of any surface point, max(|v|, |w| R)^2, after the
    update (NaN if any is NaN): it bounds the travel since the last neighbour-list build
    and feeds the blow-up guard, which so sees a spin instability as well as a
    translational one.
    """
    vmax2 = 0.0
    for p in range(pos.shape[0]):
        if driven[p] == 0:
            inv_m = dt / mass[p]
            inv_i = dt / inertia[p]
            for c in range(3):
                vel[p, c] += _damped(force[p, c], vel[p, c], alpha) * inv_m
                angvel[p, c] += _damped(torque[p, c], angvel[p, c], alpha) * inv_i
        v2 = vel[p, 0] * vel[p, 0] + vel[p, 1] * vel[p, 1] + vel[p, 2] * vel[p, 2]
        w2 = (angvel[p, 0] * angvel[p, 0] + angvel[p, 1] * angvel[p, 1]
              + angvel[p, 2] * angvel[p, 2]) * radius[p] * radius[p]
        # a NaN sticks (every comparison with it is false), so no later finite speed
        # can hide it from the guard
        if v2 > vmax2 or v2 != v2:
            vmax2 = v2
        if w2 > vmax2 or w2 != w2:
            vmax2 = w2
        for c in range(3):
            pos[p, c] += vel[p, c] * dt
    return vmax2


@njit(cache=True)
def clear(force, torque):
    """Zero the force and moment accumulators."""
    for p in range(force.shape[0]):
        for c in range(3):
            force[p, c] = 0.0
            torque[p, c] = 0.0

