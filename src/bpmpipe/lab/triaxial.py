"""Virtual triaxial compression test (docs/design.md §5).

Stages, as in PFC's triaxial test (Potyondy & Cundall 2004, section 3.3):

1. free relaxation with the run's own stiffness (as the UCS test);
2. isotropic consolidation: two frictionless platens on the ends and a frictionless
   cylindrical wall round the side (:mod:`bpmpipe.dem.servo_wall`) are all
   servo-controlled to the confining stress sigma_3 until the axial and radial stresses
   are within ``test.servo_tolerance`` of it;
3. axial loading: the platens close at the test's loading rate
   (:func:`~bpmpipe.lab.harness.platen_speed` over the consolidated height) while the
   cylinder's servo keeps holding sigma_3, until the deviator has fallen past its peak
   (:class:`~bpmpipe.lab.stopping.PeakWatch`).

Measured during loading, from the start of stage 3: axial strain from the platen
separation, lateral strain from the cylinder radius, sigma_1 = platen force / current
cross-section pi R_wall^2, the radial stress on the cylinder, and the deviator
sigma_1 - sigma_3 from which E, nu and the curve features are read; the stress features
(thresholds, residual strength) are then reported as total axial stress sigma_1, as lab
data give them.
"""

import math
import os
import time
from collections.abc import Callable

import numpy as np

from bpmpipe.dem.model import Model
from bpmpipe.dem.servo_wall import PlatenServo, ServoCylinder
from bpmpipe.dem.walls import PlanarWalls
from bpmpipe.errors import InputError, SimulationError
from bpmpipe.lab.curves import rows_to_curves
from bpmpipe.lab.driver import Checkpoint, Restart, first_progress, run_loading
from bpmpipe.lab.features import curve_features
from bpmpipe.lab.harness import TestResult, build_model, platen_speed, run_record, set_timestep
from bpmpipe.lab.ramp import ramp_state, restore_ramp, start_platens
from bpmpipe.lab.stopping import PeakWatch
from bpmpipe.specimen.genesis import Specimen

#: servo walls move at most this fraction of the smallest radius per step: fast enough to
#: push in the few balls that stand proud of the relaxed surface and to follow the
#: dilation at failure, slow enough that a wall never jumps into a ball (at the default
#: rate and step, 1e-4 capped the cylinder at collapse and sigma_3 strayed 2.0 % at
#: 5 MPa; 1e-3 holds it within 1.4 %)
SERVO_MAX_TRAVEL = 1.0e-3
#: features read off the deviator curve that are reported as total axial stress sigma_1
SIGMA1_FEATURES = ("sigma_cc_pa", "sigma_ci_pa", "sigma_cd_pa", "residual_pa",
                   "sigma_ci_breaks_pa")
#: consolidation has converged after this many consecutive samples within tolerance
CONVERGED_SAMPLES = 5
#: consolidation gives up after this many steps
MAX_CONSOLIDATION_STEPS = 200_000


def _axial_stress(force, cylinder):
    """sigma_1 from the platen forces (W, 3) over the current cross-section."""
    return 0.5 * float(force[0, 2] - force[1, 2]) / (math.pi * cylinder.radius**2)


def _consolidate(model, cylinder, params, progress):
    """Servo platens and cylinder to sigma_3; returns the steps it took."""
    target = cylinder.target
    w = model.walls
    servo = PlatenServo(cylinder, target, params["test.servo_gain"], cylinder.max_speed)
    model.add_boundary(servo)
    every = params["test.sample_every"]
    tolerance = params["test.servo_tolerance"]
    good = 0
    steps = 0
    while good < CONVERGED_SAMPLES:
        model.step(every)
        steps += every
        height = float(w.point[1, 2] - w.point[0, 2])
        axial = _axial_stress(model.wall_forces(), cylinder)
        radial = cylinder.stress(height)
        within = max(abs(axial - target), abs(radial - target)) <= tolerance * target
        good = good + 1 if within else 0
        if steps >= MAX_CONSOLIDATION_STEPS:
            raise SimulationError(
                f"consolidation to sigma_3 = {target:.4g} Pa did not converge in {steps} "
                f"steps (axial {axial:.4g} Pa, radial {radial:.4g} Pa); lower "
                "test.servo_gain or raise test.servo_tolerance")
    if progress:
        progress(f"triaxial: consolidated to {target / 1e6:.3g} MPa in {steps} steps")
    model.remove_boundary(servo)
    w.velocity[:] = 0.0
    return steps


class TriaxialLoading:
    """The axial loading of a triaxial test (see :mod:`bpmpipe.lab.driver`): the platens
    close at a constant speed while the servo cylinder holds sigma_3; a row is the axial
    strain, the lateral strain from the cylinder radius, the volumetric strain, sigma_1,
    the measured radial stress, the deviator and the break counts."""

    test = "triaxial"
    stop_rule = PeakWatch
    columns = ("step", "time", "axial_strain", "lateral_strain", "volumetric_strain",
               "axial_stress", "confining_stress", "deviator_stress", "breaks_tension",
               "breaks_shear")

    def __init__(self, cylinder, sigma3, height0, radius0, consolidation_steps, ramp=None):
        self.cylinder = cylinder
        self.sigma3 = sigma3
        self.height0 = height0
        self.radius0 = radius0
        self.consolidation_steps = consolidation_steps
        self.ramp = ramp

    @classmethod
    def start(cls, model, params, progress):
        """Place platens and the servo cylinder on the relaxed specimen, consolidate to
        ``test.confining_stress`` and set the platens closing."""
        sigma3 = params["test.confining_stress"]
        d, p, k = model.domain, model.particles, model.n_owned
        bottom, top = model.extent(2)
        # the axis through the mean ball centre and the outermost ball surface, over
        # every rank's balls (exactly rounded, so the same on any number of ranks)
        x, y = (d.gather(p.pos[:k, axis]) for axis in (0, 1))
        centre = np.array([math.fsum(x) / len(x), math.fsum(y) / len(y)])
        outer = d.max(float((np.hypot(p.pos[:k, 0] - centre[0], p.pos[:k, 1] - centre[1])
                             + p.radius[:k]).max()) if k else -math.inf)
        r_min = d.min(float(p.radius[:k].min()) if k else math.inf)
        model.walls = PlanarWalls.create(
            [[0.0, 0.0, bottom], [0.0, 0.0, top]], [[0, 0, 1], [0, 0, -1]],
            np.zeros((2, 3)), params["test.platen_friction"], p.count)
        model.rebuild()
        cylinder = ServoCylinder(centre=centre, radius=outer, target=sigma3,
                                 gain=params["test.servo_gain"], max_speed=0.0)
        model.add_boundary(cylinder)
        set_timestep(model, params)  # with the platens' and the cylinder's contacts
        cylinder.max_speed = SERVO_MAX_TRAVEL * r_min / model.dt
        consolidation_steps = (_consolidate(model, cylinder, params, progress)
                               if sigma3 > 0 else 0)
        w = model.walls
        height0 = float(w.point[1, 2] - w.point[0, 2])
        ramp = start_platens(model, params, height0, platen_speed(params, height0, model.dt))
        return cls(cylinder, sigma3, height0, cylinder.radius, consolidation_steps, ramp)

    def sample(self, model):
        w, cylinder = model.walls, self.cylinder
        height = float(w.point[1, 2] - w.point[0, 2])
        strain = (self.height0 - height) / self.height0
        lateral = -(cylinder.radius - self.radius0) / self.radius0
        sigma1 = _axial_stress(model.wall_forces(), cylinder)
        tension, shear = model.break_counts()
        return (model.step_count, model.time, strain, lateral, strain + 2.0 * lateral,
                sigma1, cylinder.stress(height), sigma1 - self.sigma3, tension, shear)

    @staticmethod
    def watched(row):
        return row[7], row[2], row[8] + row[9]

    @staticmethod
    def status(row, watch):
        step, _, strain, _, _, sigma1, radial, _, tension, shear = row
        return (f"triaxial: step {step}  strain {strain:.3e}  sigma1 {sigma1 / 1e6:.2f} "
                f"MPa  sigma3 {radial / 1e6:.3f} MPa  breaks {tension}T/{shear}S")

    def state(self):
        own = {"sigma3": self.sigma3, "height0": self.height0, "radius0": self.radius0,
               "consolidation_steps": self.consolidation_steps}
        own.update({f"cylinder_{k}": v for k, v in self.cylinder.state().items()})
        own.update(ramp_state(self.ramp))
        return own

    @classmethod
    def restore(cls, model, state):
        """The loading of a restart file, its servo cylinder added to ``model``."""
        cylinder = ServoCylinder(centre=np.zeros(2), radius=0.0, target=0.0, gain=0.0,
                                 max_speed=0.0)
        cylinder.restore({k[len("cylinder_"):]: v for k, v in state.items()
                          if k.startswith("cylinder_")})
        model.add_boundary(cylinder)
        return cls(cylinder, state["sigma3"], state["height0"], state["radius0"],
                   int(state["consolidation_steps"]), restore_ramp(model, state))


def run_triaxial(specimen: Specimen, params: dict, progress: Callable[[str], None] | None = None,
                 domain=None, restart: str | os.PathLike | None = None,
                 resume: Restart | None = None,
                 observer: Callable[[Model], None] | None = None) -> TestResult:
    """Run a virtual triaxial test at the confining stress ``test.confining_stress``.

    Parameters
    ----------
    specimen : bpmpipe.specimen.genesis.Specimen
        A cylinder (``specimen.shape = cylinder``).
    params : dict
        Resolved parameters (``test.confining_stress``, ``test.servo_gain``,
        ``test.servo_tolerance`` and the loading settings of the UCS test).
    progress : callable, optional
        Receives a status line every ``test.progress_every`` steps.
    domain : bpmpipe.parallel.domain.MpiDomain, optional
        Run domain-decomposed; every rank returns the same curves and responses, equal
        to the serial run's bit for bit (every total the servos act on is an exact sum
        over the ranks, :mod:`bpmpipe.dem.servo_wall`).
    restart : str or Path, optional
        Write a restart file here every ``test.restart_every`` loading steps.
    resume : bpmpipe.lab.driver.Restart, optional
        Continue the axial loading from a restart file.
    observer : callable, optional
        Called as ``observer(model)`` on every rank after every sample of the axial
        loading.

    Returns
    -------
    TestResult
        Curves ``step, time, axial_strain, lateral_strain, volumetric_strain,
        axial_stress, confining_stress, deviator_stress, breaks_tension, breaks_shear``;
        responses ``sigma1_peak_pa``, ``deviator_peak_pa``, ``young_pa``, ``poisson``,
        ``confining_max_error`` (largest relative departure of the measured sigma_3
        from its target during loading) and the curve features.

    Raises
    ------
    InputError
        The specimen is not a cylinder, or ``test.timestep`` is above the stability
        limit with the cylinder in place.
    """
    shape = specimen.attrs.get("shape")
    if shape != "cylinder":
        raise InputError("specimen.shape", shape, "the triaxial test needs a cylinder "
                         "(cylinder)")
    start = time.perf_counter()
    if resume is None:
        model = build_model(specimen, params, domain=domain)
        model.step(params["test.relax_steps"])
        loading = TriaxialLoading.start(model, params, progress)
        # the consolidated state, where the loading starts, is the first row
        state = first_progress(model, loading, params, [loading.sample(model)])
    else:
        model, state = resume.model, resume.progress
        loading = TriaxialLoading.restore(model, resume.loading_state)
    checkpoint = (Checkpoint(restart, params["test.restart_every"], specimen, params)
                  if restart is not None else None)
    rows = run_loading(model, loading, params, progress, observer, checkpoint, state)

    sigma3 = loading.sigma3
    curves = rows_to_curves(rows, TriaxialLoading.columns)
    features = curve_features(curves["axial_strain"], curves["deviator_stress"],
                              curves["lateral_strain"],
                              curves["breaks_tension"] + curves["breaks_shear"])
    for key in SIGMA1_FEATURES:
        features[key] += sigma3
    error = (float(np.abs(curves["confining_stress"] / sigma3 - 1.0).max()) if sigma3 > 0
             else float("nan"))
    responses = {
        "confining_pa": sigma3,
        "sigma1_peak_pa": float(curves["axial_stress"].max()),
        "deviator_peak_pa": features.pop("peak_pa"),
        "confining_max_error": error,
        **features,
        "breaks_tension": int(curves["breaks_tension"][-1]),
        "breaks_shear": int(curves["breaks_shear"][-1]),
        "consolidation_steps": int(loading.consolidation_steps),
        **run_record(specimen, model, start),
    }
    return TestResult(curves, responses, model)
