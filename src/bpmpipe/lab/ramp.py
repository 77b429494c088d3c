"""The platens brought up to their loading speed from rest (``test.ramp_transits``).

A platen that starts at full speed sends an impact wave into the specimen: the stress
behind the front of an elastic bar struck at speed v is rho c_p v (Kolsky 1963, *Stress
Waves in Solids*), of the order of the P-wave modulus times the strain per
transit.  The first samples of a virtual test carry it: about 3 % of the peak on 2e-5
of strain, five times the elastic slope (docs/lab-data.md).  A machine record of such a
curve has a kink that a real specimen does not have, and the importer's change-point
fit seats it 2.6 rows early.  Ramping the platens' speed from rest over a few P-wave
transits removes the impact: the wave's front then rises over several transits, so it
has reflected many times before it is large, and the specimen is loaded quasi-
statically from its first sample.

The speed follows a half cosine,

    v(t) = v_load * (1 - cos(pi * t / T)) / 2  for 0 <= t < T,   v_load after,

T = ``test.ramp_transits`` * t_p, t_p = height / c_p the P-wave transit time of
:func:`bpmpipe.lab.harness.platen_speed`: the acceleration is zero at both ends, so the
ramp itself sends no step into the specimen.  While the platens speed up the strain
grows by v_load * T / height (half of what full speed would give in T).

``test.ramp_transits = 0`` (the default) keeps the platens at full speed from the first
step, bit for bit the runs the golden tests pin.
"""

import math

import numpy as np

from bpmpipe.dem.hooks import Boundary


def transit_time(params, length):
    """The P-wave transit time t_p = length / c_p of :func:`~bpmpipe.lab.harness.platen_speed`
    (s), c_p = sqrt(bond.effective_modulus / material.density)."""
    return length * math.sqrt(params["material.density"] / params["bond.effective_modulus"])


def ramp_fraction(elapsed, duration):
    """The fraction (1 - cos(pi t / T)) / 2 of the loading speed at ``elapsed`` time into a
    ramp of ``duration`` (1 at and after its end; a ramp of duration 0 is at 1)."""
    if duration <= 0.0 or elapsed >= duration:
        return 1.0
    return 0.5 * (1.0 - math.cos(math.pi * max(elapsed, 0.0) / duration))


class PlatenRamp(Boundary):
    """Sets the platens' velocities to ``velocity`` (W, 3) times :func:`ramp_fraction` of
    the time since ``start`` each step, until the ramp ends.

    The model counts the walls' travel for its neighbour-list trigger at the speed they
    had when a call of :meth:`~bpmpipe.dem.model.Model.step` began; while this ramp
    speeds them up within a call, :meth:`after_integrate` reports the walls' travel at
    their current speed as well, and does so for ``tail_steps`` more steps after the
    ramp ended (the rest of that call), so no contact is missed.
    """

    def __init__(self, velocity, start, duration, tail_steps):
        self.velocity = np.array(velocity, dtype=float)
        self.start = float(start)
        self.duration = float(duration)
        self.tail = float(tail_steps)
        self.speed = float(np.sqrt((self.velocity ** 2).sum(axis=1)).max())

    @property
    def done(self):
        """Whether the ramp and its tail are over: the walls are at full speed and their
        travel is counted by the model again."""
        return self.tail <= 0.0

    def forces(self, model):
        if self.done:
            return
        fraction = ramp_fraction(model.time - self.start, self.duration)
        model.walls.velocity[:] = fraction * self.velocity
        if fraction >= 1.0:
            self.tail -= 1.0

    def after_integrate(self, model):
        return 0.0 if self.done else self.speed * model.dt

    def state(self):
        return {"velocity": self.velocity, "start": self.start,
                "duration": self.duration, "tail": self.tail, "speed": self.speed}


def start_platens(model, params, height, speed):
    """Set the two platens (walls 0 and 1, normals +z and -z) closing at ``speed`` each:
    at once, or from rest over ``test.ramp_transits`` P-wave transits of ``height``
    through a :class:`PlatenRamp` added to ``model`` (returned; None without a ramp)."""
    velocity = np.array([[0.0, 0.0, speed], [0.0, 0.0, -speed]])
    transits = params["test.ramp_transits"]
    if transits <= 0.0:
        model.walls.velocity[:] = velocity
        return None
    model.walls.velocity[:] = 0.0
    ramp = PlatenRamp(velocity, model.time, transits * transit_time(params, height),
                      params["test.sample_every"])
    model.add_boundary(ramp)
    return ramp


def ramp_state(ramp):
    """A loading state's entries (``ramp_<name>``) for a ramp still on; none otherwise."""
    if ramp is None or ramp.done:
        return {}
    return {f"ramp_{name}": value for name, value in ramp.state().items()}


def restore_ramp(model, state):
    """The ramp of a loading state written with :func:`ramp_state`, added to ``model``;
    None when the state holds none (no ramp, or one that had ended)."""
    if "ramp_start" not in state:
        return None
    ramp = PlatenRamp(np.zeros((2, 3)), 0.0, 0.0, 0.0)
    ramp.restore({k[len("ramp_"):]: v for k, v in state.items() if k.startswith("ramp_")})
    model.add_boundary(ramp)
    return ramp
