"""The one extension point of the time loop: boundaries.

A *boundary* is anything that acts on the particles each step besides the pair laws and
the model's planar walls: the genesis vessel, the triaxial test's servo-controlled
confining cylinder, the servo on the platens during consolidation, and later a platen
with friction, a confining membrane or an effect that needs a per-step action.
:class:`~bpmpipe.dem.model.Model` keeps an ordered list of them
(:meth:`~bpmpipe.dem.model.Model.add_boundary`) and calls, in every step::

    ghosts -> pair laws and planar walls -> boundary.forces(model), in list order
           -> integrate -> planar walls move -> boundary.after_integrate(model)
           -> blow-up guard -> neighbour-list trigger

and, whenever the model estimates its critical time step,
``boundary.timestep_contacts(model)``.  A boundary never replaces a method or writes a
private attribute of the model: what it changes (forces, radii, wall velocities, the
model's laws) it changes through the model's public arrays, and what the neighbour list
must know about (growing radii) it reports through the travel it returns.

Restart: ``state()`` returns the boundary's own variables as a dict of floats or arrays
and ``restore(state)`` sets them again, so a test that owns the boundary can write and
resume it bit for bit.
"""

import numpy as np


class Boundary:
    """A per-step action on the particles; the methods here do nothing.

    Subclasses override what they need.  ``forces`` runs after the pair laws and planar
    walls have filled ``model.particles.force`` and ``.torque`` for this step;
    ``after_integrate`` after the particles and planar walls have moved.
    """

    def forces(self, model):
        """Add this boundary's forces and moments (or update its own state) this step."""

    def after_integrate(self, model):
        """Act after the particles moved; return the largest distance (m) that any
        particle surface moved relative to its neighbours through this action (e.g. a
        radius growth), which the neighbour-list trigger adds to the particle travel."""
        return 0.0

    def timestep_contacts(self, model):
        """uint8 flags (one per particle of the rank) of the particles this boundary may
        touch with the stiffness of a wall contact, counted by the critical time-step
        estimate; None when the boundary adds no stiffness to count."""
        return None

    def state(self):
        """This boundary's variables for a restart file (dict of floats or arrays)."""
        return {}

    def restore(self, state):
        """Set the variables written by :meth:`state`."""
        for name, value in state.items():
            setattr(self, name, value.copy() if isinstance(value, np.ndarray)
                    else float(value))
