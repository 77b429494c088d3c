"""Shared set-ups of the DEM verification tests: default laws, two-particle models and
the closed-form constants of docs/design.md §3, written out by hand (not imported from src).

Conventions used by every test
------------------------------
The model evaluates forces with ``v(t - dt/2)`` and then moves the particles
(leapfrog).  A bond is total in the positions and in each sphere's rotation since
bonding, and both are those the step starts from, so after ``m.step(n)`` a bond's loads
are those of ``n - 1`` moves and turns (the spin an evaluation sees counts as the turn
of the step before it, none at the first evaluation after bonding).  An unbonded
contact's shear history instead sums the ``n`` increments ``v dt``, i.e. the
displacement up to ``particles.pos`` after the call.
"""

import math
from types import SimpleNamespace

import numpy as np

from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.model import Laws, Model
from bpmpipe.dem.state import Particles

#: grain radius, density and moduli of the verification set-ups (SI)
R = 1.0e-3
DENSITY = 2650.0
MODULUS = 1.0e9
RATIO = 2.5
#: a strength no test reaches
STRONG = 1.0e30


def make_laws(**overrides):
    """Laws with damping 0 and the defaults above; keyword arguments override."""
    base = {
        "bond_modulus": MODULUS, "bond_ratio": RATIO, "radius_multiplier": 1.0,
        "moment_factor": 1.0, "tan_friction": math.tan(math.radians(30.0)),
        "contact_modulus": MODULUS, "contact_ratio": RATIO, "friction": 0.5,
        "damping": 0.0,
    }
    base.update(overrides)
    return Laws(**base)


def bond_constants(laws, ra, rb):
    """Section and stiffness of a parallel bond, from docs/design.md §3."""
    rbar = laws.radius_multiplier * min(ra, rb)
    knb = laws.bond_modulus / (ra + rb)
    return SimpleNamespace(
        rbar=rbar,
        area=math.pi * rbar**2,
        inertia=math.pi * rbar**4 / 4.0,
        polar=math.pi * rbar**4 / 2.0,
        knb=knb,
        ksb=knb / laws.bond_ratio,
    )


def contact_stiffness(laws, ra, rb):
    """k_n = E* pi r^2 / L with r = min(R_A, R_B), L = R_A + R_B; k_s = k_n / kappa*."""
    kn = laws.contact_modulus * math.pi * min(ra, rb) ** 2 / (ra + rb)
    return kn, kn / laws.contact_ratio


def sphere_mass(r):
    return DENSITY * 4.0 / 3.0 * math.pi * r**3


def bonded_pair(gap=0.0, radii=(R, R), tensile=STRONG, cohesion=STRONG, dt=1.0e-7,
                driven=True, laws=None):
    """Two spheres on the x axis, ``gap`` apart, joined by one bond with zero force.

    Particle 0 (gid 0, the pair's ``i``) sits at the origin, particle 1 (``j``) at
    ``x = R_A + R_B + gap``; both are driven (prescribed motion) unless ``driven`` is
    False.
    """
    ra, rb = radii
    p = Particles.from_spheres([[0.0, 0.0, 0.0], [ra + rb + gap, 0.0, 0.0]], [ra, rb],
                               DENSITY)
    if driven:
        p.driven[:] = 1
    b = BondedPairs.install([0], [1], p.pos, p.radius, p.gid, tensile_strength=tensile,
                            cohesion=cohesion)
    return Model(p, b, laws if laws is not None else make_laws(), dt=dt)


def unbonded(pos, radii, dt, laws=None, walls=None, driven=False):
    """Free (or driven) spheres without bonds."""
    p = Particles.from_spheres(pos, radii, DENSITY)
    if driven:
        p.driven[:] = 1
    b = BondedPairs.install([], [], p.pos, p.radius, p.gid, tensile_strength=1.0, cohesion=1.0)
    return Model(p, b, laws if laws is not None else make_laws(), walls=walls, dt=dt)


def gap_of(model, a=0, b=1):
    p = model.particles
    return float(np.linalg.norm(p.pos[b] - p.pos[a]) - p.radius[a] - p.radius[b])


def first_step_at_or_above(ratio):
    """Smallest whole number of steps n with n >= ratio, refusing a ratio so close to
    an integer that round-off could decide the step (the test would be ambiguous)."""
    frac = ratio - math.floor(ratio)
    assert 0.05 < frac < 0.95, f"ambiguous test design: {ratio} steps is nearly whole"
    return math.ceil(ratio)
