"""Virtual triaxial compression test (DESIGN §5).

Stages, as in PFC's triaxial test (Potyondy & Cundall 2004, section 3.3):

1. free relaxation with the run's own stiffness (as the UCS test);
2. isotropic consolidation: two frictionless platens on the ends and a frictionless
   cylindrical wall round the side (:mod:`bpmpipe.dem.servo_wall`) are all
   servo-controlled to the confining stress sigma_3 until the axial and radial stresses
   are within ``test.servo_tolerance`` of it;
3. axial loading: the platens close at ``test.strain_per_step`` while the cylinder's
   servo keeps holding sigma_3, until the deviator has fallen past its peak
   (:class:`~bpmpipe.lab.stopping.PeakWatch`).

Measured during loading, from the start of stage 3: axial strain from the platen
separation, lateral strain from the cylinder radius, sigma_1 = platen force / current
cross-section pi R_wall^2, the radial stress on the cylinder, and the deviator
sigma_1 - sigma_3 from which E, nu and the curve features are read; the stress features
(thresholds, residual strength) are then reported as total axial stress sigma_1, as lab
data give them.
"""

import math
import time

import numpy as np

from bpmpipe.dem.servo_wall import (
    ServoCylinder,
    WallHook,
    fit_timestep,
    planar_wall_stiffness,
    servo_speed,
)
from bpmpipe.dem.walls import PlanarWalls
from bpmpipe.errors import InputError, SimulationError
from bpmpipe.lab.curves import rows_to_curves
from bpmpipe.lab.features import curve_features
from bpmpipe.lab.stopping import PeakWatch
from bpmpipe.lab.ucs import TestResult, build_model, run_record

#: servo walls move at most this fraction of the smallest radius per step: fast enough to
#: push in the few balls that stand proud of the relaxed surface and to follow the
#: dilation at failure, slow enough that a wall never jumps into a ball
SERVO_MAX_TRAVEL = 1.0e-4
#: features read off the deviator curve that are reported as total axial stress sigma_1
SIGMA1_FEATURES = ("sigma_cc_pa", "sigma_ci_pa", "sigma_cd_pa", "residual_pa",
                   "sigma_ci_breaks_pa")
#: consolidation has converged after this many consecutive samples within tolerance
CONVERGED_SAMPLES = 5
#: consolidation gives up after this many steps
MAX_CONSOLIDATION_STEPS = 200_000


class _PlatenServo:
    """Servo on both platens towards the same axial stress (consolidation)."""

    def __init__(self, cylinder, target, gain, max_speed):
        self.cylinder = cylinder
        self.target = target
        self.gain = gain
        self.max_speed = max_speed
        self.stiffness = np.zeros(2)

    def __call__(self, model):
        w, p = model.walls, model.particles
        planar_wall_stiffness(w.point, w.normal, w.candidates, p.pos, p.radius,
                              model.laws.contact_modulus, self.stiffness)
        area = math.pi * self.cylinder.radius**2
        for k in range(2):
            stress = float(w.force[k] @ w.normal[k]) / area
            speed = servo_speed(stress, self.target, area, self.stiffness[k], model.dt,
                                self.gain, self.max_speed)
            w.velocity[k] = -speed * w.normal[k]


def _axial_stress(force, cylinder):
    """sigma_1 from the platen forces (W, 3) over the current cross-section."""
    return 0.5 * float(force[0, 2] - force[1, 2]) / (math.pi * cylinder.radius**2)


def _consolidate(model, hook, cylinder, params, progress):
    """Servo platens and cylinder to sigma_3; returns the steps it took."""
    target = cylinder.target
    w = model.walls
    hook.control = _PlatenServo(cylinder, target, params["test.servo_gain"],
                                cylinder.max_speed)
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
    hook.control = None
    w.velocity[:] = 0.0
    return steps


def run_triaxial(specimen, params, progress=None, observer=None):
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
    observer : callable, optional
        Called as ``observer(model)`` after every sample of the axial loading.

    Returns
    -------
    TestResult
        Curves ``step, time, axial_strain, lateral_strain, volumetric_strain,
        axial_stress, confining_stress, deviator_stress, breaks_tension, breaks_shear``;
        responses ``sigma1_peak_pa``, ``deviator_peak_pa``, ``young_pa``, ``poisson``,
        ``confining_max_error`` (largest relative departure of the measured sigma_3
        from its target during loading) and the curve features.
    """
    shape = specimen.attrs.get("shape")
    if shape != "cylinder":
        raise InputError("specimen.shape", shape, "the triaxial test needs a cylinder "
                         "(cylinder)")
    start = time.perf_counter()
    sigma3 = params["test.confining_stress"]
    model = build_model(specimen, params)
    p = model.particles
    model.step(params["test.relax_steps"])

    bottom, top = model.extent(2)
    centre = p.pos[:, :2].mean(axis=0)
    outer = float((np.hypot(p.pos[:, 0] - centre[0], p.pos[:, 1] - centre[1])
                   + p.radius).max())
    model.walls = PlanarWalls.create(
        [[0.0, 0.0, bottom], [0.0, 0.0, top]], [[0, 0, 1], [0, 0, -1]], np.zeros((2, 3)),
        params["test.platen_friction"], p.count)
    model.rebuild()
    rate = params["test.strain_per_step"]
    cylinder = ServoCylinder(centre=centre, radius=outer, target=sigma3,
                             gain=params["test.servo_gain"], max_speed=0.0)
    fit_timestep(model, [cylinder], params["test.timestep_safety"], params["test.timestep"])
    cylinder.max_speed = SERVO_MAX_TRAVEL * float(p.radius.min()) / model.dt
    hook = WallHook(model, [cylinder])
    hook.install()
    consolidation_steps = (_consolidate(model, hook, cylinder, params, progress) if sigma3 > 0
                           else 0)

    w = model.walls
    height0 = float(w.point[1, 2] - w.point[0, 2])
    radius0 = cylinder.radius
    speed = 0.5 * rate * height0 / model.dt
    w.velocity[0] = [0.0, 0.0, speed]
    w.velocity[1] = [0.0, 0.0, -speed]
    every = params["test.sample_every"]
    report_every = params["test.progress_every"]
    watch = PeakWatch.from_params(params)

    def sample():
        """One row of the curves at the current state."""
        height = float(w.point[1, 2] - w.point[0, 2])
        strain = (height0 - height) / height0
        lateral = -(cylinder.radius - radius0) / radius0
        sigma1 = _axial_stress(model.wall_forces(), cylinder)
        tension, shear = model.break_counts()
        return (model.step_count, model.time, strain, lateral, strain + 2.0 * lateral,
                sigma1, cylinder.stress(height), sigma1 - sigma3, tension, shear)

    rows = [sample()]  # the consolidated state, where the loading starts
    load_steps = 0
    while True:
        model.step(every)
        load_steps += every
        rows.append(sample())
        _, _, strain, _, _, sigma1, radial, deviator, tension, shear = rows[-1]
        if observer is not None:
            observer(model)
        stop = watch.update(deviator, strain, tension + shear)
        if progress and report_every and load_steps % report_every < every:
            progress(f"triaxial: step {model.step_count}  strain {strain:.3e}  sigma1 "
                     f"{sigma1 / 1e6:.2f} MPa  sigma3 {radial / 1e6:.3f} MPa  breaks "
                     f"{tension}T/{shear}S")
        if stop:
            break

    curves = rows_to_curves(rows, ("step", "time", "axial_strain", "lateral_strain",
                                   "volumetric_strain", "axial_stress", "confining_stress",
                                   "deviator_stress", "breaks_tension", "breaks_shear"))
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
        "consolidation_steps": int(consolidation_steps),
        **run_record(specimen, model, start),
    }
    return TestResult(curves, responses, model)
