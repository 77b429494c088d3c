"""Virtual uniaxial compression test (DESIGN §5).

Stages: the vessel of genesis is gone, so the bonded specimen first relaxes freely
with the run's own bond and contact stiffness; two frictionless (by default) platens
are then placed on its ends and moved towards each other at a constant strain per
step until the stress has fallen below a fraction of the peak.
"""

import math
import time
from dataclasses import dataclass

import numpy as np

from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.model import Laws, Model
from bpmpipe.dem.state import Particles
from bpmpipe.dem.walls import PlanarWalls
from bpmpipe.errors import InputError
from bpmpipe.lab.curves import rows_to_curves
from bpmpipe.lab.measure import ucs_responses

#: lateral strain is measured on balls whose outer surface lies within this many
#: largest radii of the specimen surface, in the middle half of its height
LATERAL_SHELL = 1.0


#: what each sampled row of the loading stage holds
CURVE_COLUMNS = ("step", "time", "axial_strain", "lateral_strain", "axial_stress",
                 "breaks_tension", "breaks_shear")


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


@dataclass
class TestResult:
    """Curves, responses and the model at the end of a virtual test."""

    curves: dict
    responses: dict
    model: Model


def build_model(specimen, params, walls=None, domain=None):
    """Particles and bonds of ``specimen`` with the laws of ``params``.

    With an MPI ``domain``, rank 0 starts with the whole specimen and the others empty;
    the model's first rebuild distributes it.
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


@dataclass
class LateralGauge:
    """Balls on the lateral surface in the middle half of the height (by global id),
    whose mean radial displacement / the specimen radius is the lateral strain
    (compression positive, so expansion is negative)."""

    gid: np.ndarray
    rho0: np.ndarray
    centre: tuple
    radius: float

    @classmethod
    def place(cls, model, bottom, top, outer_radius):
        p, k = model.particles, model.n_owned
        r_max = model.domain.max(float(p.radius[:k].max()) if k else 0.0)
        xy_sum = [model.domain.gather(p.pos[:k, c]) for c in (0, 1)]
        centre = (math.fsum(xy_sum[0]) / len(xy_sum[0]), math.fsum(xy_sum[1]) / len(xy_sum[1]))
        rho = np.hypot(p.pos[:k, 0] - centre[0], p.pos[:k, 1] - centre[1])
        z = p.pos[:k, 2]
        quarter = 0.25 * (top - bottom)
        chosen = ((z > bottom + quarter) & (z < top - quarter)
                  & (rho + p.radius[:k] > outer_radius - LATERAL_SHELL * r_max))
        gid = np.sort(model.domain.gather(p.gid[:k][chosen]))
        _, rho0 = model.owned_values(gid, np.hypot(p.pos[:, 0] - centre[0],
                                                   p.pos[:, 1] - centre[1]))
        _, surface = model.owned_values(gid, np.hypot(p.pos[:, 0] - centre[0],
                                                      p.pos[:, 1] - centre[1]) + p.radius)
        return cls(gid, rho0, centre, math.fsum(surface) / len(surface))

    def strain(self, model):
        p = model.particles
        _, rho = model.owned_values(self.gid, np.hypot(p.pos[:, 0] - self.centre[0],
                                                       p.pos[:, 1] - self.centre[1]))
        return -math.fsum(rho - self.rho0) / len(rho) / self.radius


@dataclass
class LoadingState:
    """Where the loading stage of a UCS test stands (what a restart file needs besides
    the model)."""

    height0: float
    area0: float
    gauge: LateralGauge
    rows: list
    peak: float
    load_steps: int


def _start_loading(model, specimen, params):
    """Place the platens on the relaxed specimen and set up the measurement."""
    bottom, top = model.extent(2)
    height0 = top - bottom
    speed = 0.5 * params["test.strain_per_step"] * height0 / model.dt
    model.walls = PlanarWalls.create(
        [[0.0, 0.0, bottom], [0.0, 0.0, top]], [[0, 0, 1], [0, 0, -1]],
        [[0.0, 0.0, speed], [0.0, 0.0, -speed]], params["test.platen_friction"],
        model.particles.count)
    model.rebuild()
    gauge = LateralGauge.place(model, bottom, top, 0.5 * specimen.attrs["diameter"])
    return LoadingState(height0, math.pi * (0.5 * specimen.attrs["diameter"]) ** 2, gauge,
                        [], 0.0, 0)


def run_ucs(specimen, params, progress=None, domain=None, restart=None, resume=None,
            observer=None):
    """Run a virtual UCS test.

    Parameters
    ----------
    specimen : bpmpipe.specimen.genesis.Specimen
    params : dict
        Resolved parameters (:func:`bpmpipe.params.resolve`).
    progress : callable, optional
        Receives a status line every ``test.progress_every`` steps.
    domain : bpmpipe.parallel.domain.MpiDomain, optional
        Run domain-decomposed; every rank returns the same curves and responses.
    restart : str or Path, optional
        Write a restart file here every ``test.restart_every`` loading steps.
    resume : tuple (model, LoadingState), optional
        Continue from a restart (see :func:`bpmpipe.lab.restart.load_restart`).
    observer : callable, optional
        Called as ``observer(model)`` on every rank after every sample of the loading
        (e.g. a :class:`bpmpipe.viz.vtk.VtkSeries`).

    Returns
    -------
    TestResult
    """
    start = time.perf_counter()
    if resume is None:
        model = build_model(specimen, params, domain=domain)
        model.step(params["test.relax_steps"])
        state = _start_loading(model, specimen, params)
    else:
        model, state = resume

    every = params["test.sample_every"]
    restart_every = params["test.restart_every"]
    stop_fraction = params["test.stop_fraction"]
    max_strain = params["test.max_strain"]
    report_every = params["test.progress_every"]
    while True:
        model.step(every)
        state.load_steps += every
        w = model.walls
        height = float(w.point[1, 2] - w.point[0, 2])
        strain = (state.height0 - height) / state.height0
        force = model.wall_forces()
        stress = 0.5 * (force[0, 2] - force[1, 2]) / state.area0
        lateral = state.gauge.strain(model)
        tension, shear = model.break_counts()
        state.rows.append((model.step_count, model.time, strain, lateral, stress, tension,
                           shear))
        state.peak = max(state.peak, stress)
        if observer is not None:
            observer(model)
        if progress and report_every and state.load_steps % report_every < every:
            progress(f"ucs: step {model.step_count}  strain {strain:.3e}  stress "
                     f"{stress / 1e6:.2f} MPa  peak {state.peak / 1e6:.2f} MPa  breaks "
                     f"{tension}T/{shear}S")
        if state.peak > 0.0 and stress < stop_fraction * state.peak:
            break
        if strain >= max_strain:
            break
        if restart is not None and restart_every and state.load_steps % restart_every < every:
            from bpmpipe.lab.restart import save_restart

            # a rebuild first, so the resumed run starts from exactly this state
            model.rebuild()
            save_restart(restart, model, state, specimen, params)

    curves = rows_to_curves(state.rows, CURVE_COLUMNS)
    responses = ucs_responses(curves["axial_strain"], curves["lateral_strain"],
                              curves["axial_stress"])
    tension, shear = model.break_counts()
    responses.update({
        "breaks_tension": int(tension),
        "breaks_shear": int(shear),
        **run_record(specimen, model, start),
    })
    return TestResult(curves, responses, model)
