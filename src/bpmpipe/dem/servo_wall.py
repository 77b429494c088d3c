"""The servo-controlled confining wall of the triaxial test and how it joins a model's
time loop: a frictionless rigid cylinder round the specimen whose radius follows the
PFC servo law so that the radial stress on it stays at sigma_3.

Why a rigid confining cylinder and not a membrane of boundary particles: it is the
lateral boundary of PFC's triaxial test (Potyondy & Cundall 2004, section 3.3), so
results are comparable with published calibrations; its force sum is exact and cheap
(one O(N) pass, no boundary-particle bookkeeping as cracks open); and the servo on it
is the standard, well-damped PFC servo.  Its cost: the boundary stays a cylinder, so a
bulge or a shear band cannot push the lateral surface out locally, which stiffens the
post-peak response at high confinement a little.  Being frictionless, it passes no
shear, as a rubber jacket.

The wall is a boundary of the model (:mod:`bpmpipe.dem.hooks`): each step, after the
pair laws, it pushes the balls it touches, measures its radial stress and moves by the
servo law; the model's own step loop does the rest.  So is :class:`PlatenServo`, which
servoes the two planar platens during consolidation.

Domain decomposition: every total a servo acts on (the cylinder's radial force and
contact stiffness, the platens' forces and stiffnesses) is the exactly rounded sum over
the owned balls of every rank (``domain.exact_sum``, one exchange per servo and step),
so each rank moves the walls by the same bits as a serial run does.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from bpmpipe.dem.contact_law import wall_normal_stiffness
from bpmpipe.dem.exact_sum import MAX_COMPONENTS, grow_expansion
from bpmpipe.dem.hooks import Boundary
from bpmpipe.dem.walls import cylinder_wall_pass


@njit(cache=True)
def planar_wall_stiffness(point, normal, candidates, pos, radius, contact_modulus,
                          partials, counts):
    """Normal stiffness (N/m) of the candidate balls overlapping each planar wall (on a
    rank: its owned balls, the only candidates), as the expansion ``partials[w,
    :counts[w]]`` of wall w (:mod:`bpmpipe.dem.exact_sum`; rows with room for
    ``MAX_COMPONENTS``) for the domain's exact sum."""
    for w in range(point.shape[0]):
        n = 0
        for p in range(pos.shape[0]):
            if candidates[w, p] == 0:
                continue
            overlap = radius[p] - ((pos[p, 0] - point[w, 0]) * normal[w, 0]
                                   + (pos[p, 1] - point[w, 1]) * normal[w, 1]
                                   + (pos[p, 2] - point[w, 2]) * normal[w, 2])
            if overlap > 0.0:
                n = grow_expansion(partials[w], n,
                                   wall_normal_stiffness(contact_modulus, radius[p]))
        counts[w] = n


# Servo law of PFC (Itasca, PFC 4.0 "Theory and Background", servo-control of walls;
# Potyondy & Cundall 2004, section 3.1): the wall moves at u = G (sigma - sigma_req) with
# G = alpha A / (k_n N_c dt), so that in one step the wall corrects the fraction alpha
# of the stress error through the stiffness k_n N_c of its contacts.
def servo_speed(stress, target, area, stiffness, dt, gain, max_speed):
    """Wall speed (m/s, positive = away from the specimen) that drives ``stress`` to
    ``target``; with no contact the wall approaches at ``max_speed``."""
    if stiffness <= 0.0:
        return -max_speed if target > 0.0 else 0.0
    speed = gain * area * (stress - target) / (stiffness * dt)
    return max(-max_speed, min(max_speed, speed))


#: integral action of the confining servo: its time constant in steps
INTEGRAL_STEPS = 100


@dataclass
class ServoCylinder(Boundary):
    """A frictionless cylindrical wall round the specimen, about the vertical axis
    through ``centre``, servo-controlled to the radial stress ``target`` over the height
    between the model's two planar walls (the platens).

    Attributes
    ----------
    centre : (2,) axis position (m)
    radius : wall radius (m)
    target : radial stress to hold (Pa, compression positive)
    gain : servo relaxation factor alpha in (0, 1]
    max_speed : cap on the wall's radial speed (m/s)
    speed : radial speed of the last update (m/s, outward positive)
    force : total radial force of the last pass (N, outward positive), exactly rounded
        over every rank's balls
    stiffness : summed normal stiffness of the last pass (N/m), likewise
    integral : the servo's integral term (m/s)
    """

    centre: np.ndarray
    radius: float
    target: float
    gain: float
    max_speed: float
    speed: float = 0.0
    force: float = 0.0
    stiffness: float = 0.0
    integral: float = 0.0
    #: scratch: this rank's expansions of the force and the stiffness
    _partials: np.ndarray = field(default_factory=lambda: np.empty((2, MAX_COMPONENTS)),
                                  init=False, repr=False, compare=False)

    def stress(self, height):
        """Mean radial stress on the wall over ``height`` (Pa)."""
        return self.force / (2.0 * math.pi * self.radius * height)

    def touching(self, pos, radius, skin):
        """uint8 flags of the balls within ``skin`` of the wall."""
        rho = np.hypot(pos[:, 0] - self.centre[0], pos[:, 1] - self.centre[1])
        return (rho + radius > self.radius - skin).astype(np.uint8)

    def forces(self, model):
        """Contact forces on the balls, then the servo update and one step of motion
        (the radius moves here, where the stress it answers is measured, so the platen
        servo acting after it in the same step sees the new cross-section).

        The speed is PFC's proportional servo (:func:`servo_speed`) plus an integral
        term that accumulates it over :data:`INTEGRAL_STEPS` steps (a PI controller,
        Astrom & Hagglund 1995, ch. 3).  A proportional servo alone lags a specimen that
        dilates at a steady rate v by an error v k_n N_c dt / (alpha A), which at the
        collapse of a specimen under low confinement exceeds 3 % of sigma_3; the
        integral removes that steady lag.  It is held while the servo is at its speed
        cap or out of contact (anti-windup).
        """
        p, w, scratch = model.particles, model.walls, self._partials
        nf, nk = cylinder_wall_pass(self.centre[0], self.centre[1], self.radius, p.pos,
                                    p.radius, p.force, model.laws.contact_modulus,
                                    model.n_owned, scratch[0], scratch[1])
        self.force, self.stiffness = model.domain.exact_sum([scratch[0, :nf],
                                                             scratch[1, :nk]])
        height = float(w.point[1, 2] - w.point[0, 2])
        proportional = servo_speed(self.stress(height), self.target,
                                   2.0 * math.pi * self.radius * height, self.stiffness,
                                   model.dt, self.gain, self.max_speed)
        if self.stiffness > 0.0 and abs(proportional) < self.max_speed:
            self.integral += proportional / INTEGRAL_STEPS
        else:
            self.integral = 0.0
        self.speed = max(-self.max_speed, min(self.max_speed, proportional + self.integral))
        self.radius += self.speed * model.dt

    def timestep_contacts(self, model):
        """Every ball within two largest radii (of the whole specimen) of the wall: it
        may touch the wall with the stiffness of a platen contact before the next
        estimate."""
        p, k = model.particles, model.n_owned
        r_max = model.domain.max(float(p.radius[:k].max()) if k else 0.0)
        return self.touching(p.pos, p.radius, 2.0 * r_max)

    def state(self):
        return {"centre": self.centre, "radius": self.radius, "target": self.target,
                "gain": self.gain, "max_speed": self.max_speed, "speed": self.speed,
                "force": self.force, "stiffness": self.stiffness,
                "integral": self.integral}


class PlatenServo(Boundary):
    """Servo on both planar platens towards the same axial stress ``target`` over the
    cross-section of ``cylinder`` (isotropic consolidation); it sets the platens'
    velocities, which the model's step then applies.

    Each platen's force is summed from the same per-ball parts as
    :meth:`~bpmpipe.dem.model.Model.wall_forces` (so it has its bits) and its contact
    stiffness with it, all exactly rounded over every rank in one exchange.
    ``force`` (W, 3) and ``stiffness`` (W,) are those of the last step.
    """

    def __init__(self, cylinder, target, gain, max_speed):
        self.cylinder = cylinder
        self.target = target
        self.gain = gain
        self.max_speed = max_speed
        self.force = np.zeros((2, 3))
        self.stiffness = np.zeros(2)
        self._partials = np.empty((2, MAX_COMPONENTS))
        self._counts = np.zeros(2, dtype=np.int64)

    def forces(self, model):
        w, p, k = model.walls, model.particles, model.n_owned
        planar_wall_stiffness(w.point, w.normal, w.candidates, p.pos, p.radius,
                              model.laws.contact_modulus, self._partials, self._counts)
        rows = []
        for i in range(2):
            touching = np.flatnonzero(w.normal_force[i, :k] > 0.0)
            parts = w.normal_force[i, touching, None] * w.normal[i] + w.shear[i, touching]
            rows += [parts[:, 0], parts[:, 1], parts[:, 2],
                     self._partials[i, :self._counts[i]]]
        sums = model.domain.exact_sum(rows)
        area = math.pi * self.cylinder.radius**2
        for i in range(2):
            self.force[i] = sums[4 * i:4 * i + 3]
            self.stiffness[i] = sums[4 * i + 3]
            stress = float(self.force[i] @ w.normal[i]) / area
            speed = servo_speed(stress, self.target, area, self.stiffness[i], model.dt,
                                self.gain, self.max_speed)
            w.velocity[i] = -speed * w.normal[i]
