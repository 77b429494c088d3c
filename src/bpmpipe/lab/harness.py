"""What every virtual test shares before and after its loading stage: the model built
from a specimen and the run's parameters, the result it returns and the bookkeeping
responses it reports."""

import time
from dataclasses import dataclass

from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.model import Laws, Model
from bpmpipe.dem.state import Particles
from bpmpipe.errors import InputError


@dataclass
class TestResult:
    """Curves, responses and the model at the end of a virtual test."""

    curves: dict
    responses: dict
    model: Model


def run_record(specimen, model, start):
    """The bookkeeping responses every virtual test reports: specimen size, steps, wall
    time since ``start`` (a :func:`time.perf_counter` reading) and time step."""
    return {
        "particles": int(specimen.count),
        "bonds": int(len(specimen.bond_a)),
        "steps": int(model.step_count),
        "wall_s": time.perf_counter() - start,
        "timestep_s": float(model.dt),
    }


def build_model(specimen, params, walls=None, domain=None):
    """Particles and bonds of ``specimen`` with the laws of ``params``.

    With an MPI ``domain``, rank 0 starts with the whole specimen and the others empty;
    the model's first rebuild distributes it.

    Raises
    ------
    InputError
        ``test.timestep`` is above the critical time step of the specimen.
    """
    whole = domain is None or domain.rank == 0
    keep = slice(None) if whole else slice(0, 0)
    particles = Particles.from_spheres(specimen.position[keep], specimen.radius[keep],
                                       params["material.density"])
    bonds = BondedPairs.install(specimen.bond_a[keep], specimen.bond_b[keep], particles.gid,
                                params["bond.tensile_strength"], params["bond.cohesion"])
    laws = Laws.from_params(params)
    model = Model(particles, bonds, laws, walls=walls, safety=params["test.timestep_safety"],
                  domain=domain)
    if params["test.timestep"] is not None:
        if params["test.timestep"] > model.critical_dt:
            raise InputError("test.timestep", params["test.timestep"],
                             f"must be <= the critical time step {model.critical_dt:.4g} s")
        model.dt = params["test.timestep"]
    return model
