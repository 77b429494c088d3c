"""Particle state: plain arrays, one row per particle, global ids for bookkeeping."""

from dataclasses import dataclass

import numpy as np


@dataclass
class Particles:
    """Spheres: kinematics, geometry, inertia and forces (SI units).

    ``driven`` marks particles whose velocity and spin are prescribed (platen layers,
    verification tests): they move but are not accelerated by forces.  ``gid`` is the
    global id that orders every pair and survives any reordering or migration.
    """

    pos: np.ndarray
    vel: np.ndarray
    angvel: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    gid: np.ndarray
    driven: np.ndarray

    @classmethod
    def from_spheres(cls, pos, radius, density, gid=None):
        """Particles at rest from centres (n, 3) and radii (n,), solid spheres."""
        pos = np.ascontiguousarray(pos, dtype=np.float64)
        radius = np.ascontiguousarray(radius, dtype=np.float64)
        n = len(radius)
        if pos.shape != (n, 3):
            raise ValueError(f"positions must have shape ({n}, 3), got {pos.shape}")
        mass = density * (4.0 / 3.0) * np.pi * radius**3
        return cls(
            pos=pos.copy(),
            vel=np.zeros((n, 3)),
            angvel=np.zeros((n, 3)),
            force=np.zeros((n, 3)),
            torque=np.zeros((n, 3)),
            radius=radius.copy(),
            mass=mass,
            inertia=0.4 * mass * radius**2,
            gid=np.arange(n, dtype=np.int64) if gid is None else np.asarray(gid, np.int64),
            driven=np.zeros(n, dtype=np.uint8),
        )

    @property
    def count(self):
        return len(self.radius)
