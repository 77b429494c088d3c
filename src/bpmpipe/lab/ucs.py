"""Virtual uniaxial compression test (docs/design.md §5).

Stages: the vessel of genesis is gone, so the bonded specimen first relaxes freely
with the run's own bond and contact stiffness; two frictionless (by default) platens
are then placed on its ends and moved towards each other at a constant strain per
step until the stress has fallen below a fraction of the peak.
"""

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from bpmpipe.dem.model import Model
from bpmpipe.dem.walls import PlanarWalls
from bpmpipe.lab.comparable import for_test
from bpmpipe.lab.curves import rows_to_curves
from bpmpipe.lab.driver import Checkpoint, Restart, run_loading
from bpmpipe.lab.features import curve_features
from bpmpipe.lab.harness import (
    TestResult,
    build_model,
    platen_speed,
    run_record,
    set_timestep,
)
from bpmpipe.lab.measure import ucs_responses
from bpmpipe.lab.ramp import ramp_state, restore_ramp, start_platens
from bpmpipe.lab.stopping import PeakFraction
from bpmpipe.specimen.genesis import Specimen

#: lateral strain is measured on balls whose outer surface lies within this many
#: largest radii of the specimen surface, in the middle half of its height
LATERAL_SHELL = 1.0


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


class UcsLoading:
    """The loading stage of a UCS test (see :mod:`bpmpipe.lab.driver`): the platens
    close at a constant speed; a row is the axial strain from the platen separation, the
    lateral strain of the gauge, the axial stress over the initial cross-section and the
    break counts."""

    test = "ucs"
    stop_rule = PeakFraction
    columns = ("step", "time", "axial_strain", "lateral_strain", "axial_stress",
               "breaks_tension", "breaks_shear")

    def __init__(self, height0, area0, gauge, ramp=None):
        self.height0 = height0
        self.area0 = area0
        self.gauge = gauge
        self.ramp = ramp

    @classmethod
    def start(cls, model, specimen, params):
        """Place the platens on the relaxed specimen and set up the measurement."""
        bottom, top = model.extent(2)
        height0 = top - bottom
        model.walls = PlanarWalls.create(
            [[0.0, 0.0, bottom], [0.0, 0.0, top]], [[0, 0, 1], [0, 0, -1]],
            np.zeros((2, 3)), params["test.platen_friction"], model.particles.count)
        model.rebuild()
        set_timestep(model, params)  # with the platens' contacts
        ramp = start_platens(model, params, height0, platen_speed(params, height0, model.dt))
        gauge = LateralGauge.place(model, bottom, top, 0.5 * specimen.attrs["diameter"])
        return cls(height0, math.pi * (0.5 * specimen.attrs["diameter"]) ** 2, gauge, ramp)

    def sample(self, model):
        w = model.walls
        height = float(w.point[1, 2] - w.point[0, 2])
        strain = (self.height0 - height) / self.height0
        force = model.wall_forces()
        stress = 0.5 * (force[0, 2] - force[1, 2]) / self.area0
        tension, shear = model.break_counts()
        return (model.step_count, model.time, strain, self.gauge.strain(model), stress,
                tension, shear)

    @staticmethod
    def watched(row):
        return row[4], row[2], row[5] + row[6]

    @staticmethod
    def status(row, watch):
        step, _, strain, _, stress, tension, shear = row
        return (f"ucs: step {step}  strain {strain:.3e}  stress {stress / 1e6:.2f} MPa  "
                f"peak {watch.peak / 1e6:.2f} MPa  breaks {tension}T/{shear}S")

    def state(self):
        g = self.gauge
        return {"height0": self.height0, "area0": self.area0, "gauge_gid": g.gid,
                "gauge_rho0": g.rho0, "gauge_centre_x": g.centre[0],
                "gauge_centre_y": g.centre[1], "gauge_radius": g.radius,
                **ramp_state(self.ramp)}

    @classmethod
    def restore(cls, model, state):
        """The loading of a restart file, its platen ramp (if one is still on) added to
        ``model``."""
        gauge = LateralGauge(state["gauge_gid"], state["gauge_rho0"],
                             (state["gauge_centre_x"], state["gauge_centre_y"]),
                             state["gauge_radius"])
        return cls(state["height0"], state["area0"], gauge, restore_ramp(model, state))


def comparable_responses(curves, responses):
    """The comparable curve features (:mod:`bpmpipe.lab.comparable`) of a UCS test's
    curves that ``responses`` (from :func:`bpmpipe.lab.measure.ucs_responses`) does not
    already hold, so that lab and model curves are compared on the same list."""
    features = curve_features(curves["axial_strain"], curves["axial_stress"],
                              curves["lateral_strain"])
    return {f.name: features[f.name] for f in for_test("ucs")
            if f.name not in responses and f.name != "peak_pa"}


def run_ucs(specimen: Specimen, params: dict, progress: Callable[[str], None] | None = None,
            domain=None, restart: str | os.PathLike | None = None,
            resume: Restart | None = None,
            observer: Callable[[Model], None] | None = None) -> TestResult:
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
    resume : bpmpipe.lab.driver.Restart, optional
        Continue from a restart file (:func:`bpmpipe.lab.driver.load_restart`).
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
        loading = UcsLoading.start(model, specimen, params)
        state = None
    else:
        model, state = resume.model, resume.progress
        loading = UcsLoading.restore(model, resume.loading_state)
    checkpoint = (Checkpoint(restart, params["test.restart_every"], specimen, params)
                  if restart is not None else None)
    rows = run_loading(model, loading, params, progress, observer, checkpoint, state)

    curves = rows_to_curves(rows, UcsLoading.columns)
    responses = ucs_responses(curves["axial_strain"], curves["lateral_strain"],
                              curves["axial_stress"])
    responses.update(comparable_responses(curves, responses))
    tension, shear = model.break_counts()
    responses.update({
        "breaks_tension": int(tension),
        "breaks_shear": int(shear),
        **run_record(specimen, model, start),
    })
    return TestResult(curves, responses, model)
