"""Virtual Brazilian (diametral compression) test (docs/design.md §5).

A disc (axis along z, thickness t = height, diameter D) relaxes freely with the run's
own stiffness, as in the UCS test; it is then loaded along x by two jaws closing at a
constant diametral strain per step until the load has fallen past its peak.  The
tensile strength follows from the peak load, sigma_t = 2F / (pi D t).

The jaws are rigid and each holds an arc of the rim of angle ``test.bts_contact_arc``
(default 20 degrees): the rim balls within the arc move with the jaw, and the jaw load
is the force the rest of the disc exerts on them.  The ISRM jaws (radius 1.5 R) touch
about 10 degrees of the rim at failure (ISRM 1978); a loading arc 2 alpha of about 20
degrees or more makes the crack start at the centre of the disc, where the formula's
stress acts (Wang et al. 2004, the flattened Brazilian disc).  Over a 20 degree arc
Hondros's (1959) solution for a uniform pressure puts the centre stress 3.5 % below
2F / (pi D t); the formula is reported as docs/design.md §5 defines it.

Why not platens or curved walls touching the balls: on a disc of spheres at
calibration resolutions (10 to 20 balls across) a wall touches one or two rim balls,
which wedge into the disc and crush the rim under the wall long before the centre
splits.  Measured with the default parameters: frictionless and frictional (0.5) flat
platens and frictionless ISRM curved jaws, resolutions 10 to 20, seeds 3 and 11, put
every tensile break within 0.4 R of a wall and report a crushing load of 12-19 MPa;
rigid jaws over 10 degrees still crush the rim next to the jaw on seed 1 (breaks over
60-70 % of the loaded diameter, 21-27 MPa); over 20 degrees the tensile breaks run
along the whole loaded diameter on seeds 1, 2 and 3 at resolution 13.5 (32-35 MPa).

References
----------
Hondros, G. (1959). The evaluation of Poisson's ratio and the modulus of materials of a
low tensile resistance by the Brazilian (indirect tensile) test with particular
reference to concrete. Aust. J. Appl. Sci. 10, 243-268.
ISRM (1978). Suggested methods for determining tensile strength of rock materials.
Int. J. Rock Mech. Min. Sci. 15, 99-103.
Wang, Q.Z., Jia, X.M., Kou, S.Q., Zhang, Z.X. & Lindqvist, P.-A. (2004). The flattened
Brazilian disc specimen used for testing elastic modulus, tensile strength and fracture
toughness of brittle rocks. Int. J. Rock Mech. Min. Sci. 41, 245-253.
"""

import math
import os
import time
from collections.abc import Callable

import numpy as np

from bpmpipe.dem.constants import BREAK_TENSION
from bpmpipe.dem.model import Model
from bpmpipe.errors import InputError
from bpmpipe.lab.curves import rows_to_curves
from bpmpipe.lab.driver import Checkpoint, Restart, run_loading
from bpmpipe.lab.harness import TestResult, build_model, platen_speed, run_record
from bpmpipe.lab.stopping import PeakWatch
from bpmpipe.specimen.genesis import Specimen

#: breaks within this fraction of the radius from the loaded diametral plane count as
#: "near the loaded diameter" (a uniform spread over the disc puts 31.5 % there)
SPLIT_BAND = 0.25
#: the loaded diameter is cut into this many equal lengths to see how far the tensile
#: breaks near it reach along it
SPLIT_SEGMENTS = 10
#: balls belong to a jaw's arc if their surface lies within this many largest diameters
#: of the outermost rim
RIM_DEPTH = 1.0


# sigma_t = 2 F / (pi D t)  (ISRM 1978, suggested method for the Brazilian test; the
# tensile stress at the disc centre normal to the loaded diameter, Hondros 1959)
def brazilian_strength(load, diameter, thickness):
    """Brazilian tensile strength (Pa) from the peak load (N), D and t (m)."""
    return 2.0 * load / (math.pi * diameter * thickness)


def uniform_band_fraction(band=SPLIT_BAND):
    """Fraction of a disc's area within ``band`` radii of a diameter: what a crack
    pattern with no preference for the loaded diameter would put there."""
    return 2.0 / math.pi * (math.asin(band) + band * math.sqrt(1.0 - band * band))


def split_measures(positions, centre, radius):
    """How much a crack pattern looks like a diametral split (load along x).

    Returns
    -------
    near : float
        Fraction of the break positions within :data:`SPLIT_BAND` radii of the loaded
        diametral plane y = y_c (NaN without breaks).
    coverage : float
        Fraction of the :data:`SPLIT_SEGMENTS` equal lengths of the loaded diameter that
        hold at least one of those near breaks: about 1 for a split from jaw to jaw, a
        few tenths for breaks crowded under the jaws.
    """
    if len(positions) == 0:
        return float("nan"), 0.0
    u = (positions[:, 0] - centre[0]) / radius
    near = np.abs(positions[:, 1] - centre[1]) < SPLIT_BAND * radius
    segment = np.clip(((u[near] + 1.0) * 0.5 * SPLIT_SEGMENTS).astype(int), 0,
                      SPLIT_SEGMENTS - 1)
    return float(near.mean()), len(np.unique(segment)) / SPLIT_SEGMENTS


def jaw_arcs(pos, radius, centre, arc_deg):
    """Masks of the rim balls held by the left (-x) and right (+x) jaws: within
    ``arc_deg / 2`` of the loaded diameter and :data:`RIM_DEPTH` largest diameters of
    the outermost rim."""
    dx = pos[:, 0] - centre[0]
    dy = pos[:, 1] - centre[1]
    outer = np.hypot(dx, dy) + radius
    rim = outer > outer.max() - RIM_DEPTH * 2.0 * float(radius.max())
    half = math.radians(0.5 * arc_deg)
    angle = np.arctan2(dy, dx)
    return rim & (np.pi - np.abs(angle) < half), rim & (np.abs(angle) < half)


def _jaw_gids(model, arc_deg):
    """Global ids of the balls each jaw holds and the disc centre (x, y), from every
    rank's owned balls in global-id order (the same on any number of ranks)."""
    p, k = model.particles, model.n_owned
    gid = model.domain.gather(p.gid[:k])
    order = np.argsort(gid, kind="stable")
    pos = np.stack([model.domain.gather(p.pos[:k, c]) for c in range(3)], axis=1)[order]
    radius = model.domain.gather(p.radius[:k])[order]
    gid = gid[order]
    centre = np.array([math.fsum(pos[:, 0]) / len(gid), math.fsum(pos[:, 1]) / len(gid)])
    left, right = jaw_arcs(pos, radius, centre, arc_deg)
    return gid[left], gid[right], centre


def _jaw_force(model, gids):
    """x-force of the rest of the disc on a jaw's balls (N), exactly rounded."""
    return math.fsum(model.owned_values(gids, model.particles.force[:, 0])[1])


class BtsLoading:
    """The loading stage of a Brazilian test (see :mod:`bpmpipe.lab.driver`): the jaw
    balls move towards each other at a constant speed; a row is the jaw approach, the
    diametral strain, the load of the disc on the jaws, 2F / (pi D t) and the break
    counts."""

    test = "bts"
    stop_rule = PeakWatch
    columns = ("step", "time", "displacement", "diametral_strain", "load",
               "tensile_stress", "breaks_tension", "breaks_shear")

    def __init__(self, left, right, centre, speed, loading_start, diameter, thickness):
        self.left = left
        self.right = right
        self.centre = centre
        self.speed = speed
        self.loading_start = loading_start
        self.diameter = diameter
        self.thickness = thickness

    @classmethod
    def start(cls, model, specimen, params):
        """Choose the jaw balls of the relaxed disc and set them moving.

        Raises
        ------
        InputError
            A jaw's arc holds no ball.
        """
        diameter = float(specimen.attrs["diameter"])
        left, right, centre = _jaw_gids(model, params["test.bts_contact_arc"])
        if not (len(left) and len(right)):
            raise InputError("test.bts_contact_arc", params["test.bts_contact_arc"],
                             "holds no rim ball of this disc; widen the arc or refine the "
                             "disc")
        speed = platen_speed(params, diameter, model.dt)
        p = model.particles
        for jaw, sign in ((left, 1.0), (right, -1.0)):
            held = np.isin(p.gid, jaw)  # owned balls and ghosts alike
            p.driven[held] = 1
            p.vel[held] = [sign * speed, 0.0, 0.0]
            p.angvel[held] = 0.0
        return cls(left, right, centre, speed, model.time, diameter,
                   float(specimen.attrs["height"]))

    def sample(self, model):
        displacement = 2.0 * self.speed * (model.time - self.loading_start)
        strain = displacement / self.diameter
        # the force of the disc on each jaw's balls, pushing the jaws apart
        load = 0.5 * (_jaw_force(model, self.right) - _jaw_force(model, self.left))
        tension, shear = model.break_counts()
        return (model.step_count, model.time, displacement, strain, load,
                brazilian_strength(load, self.diameter, self.thickness), tension, shear)

    @staticmethod
    def watched(row):
        return row[4], row[3], row[6] + row[7]

    @staticmethod
    def status(row, watch):
        step, _, _, strain, load, _, tension, shear = row
        return (f"bts: step {step}  strain {strain:.3e}  load {load / 1e3:.3f} kN  peak "
                f"{watch.peak / 1e3:.3f} kN  breaks {tension}T/{shear}S")

    def state(self):
        return {"left": self.left, "right": self.right, "centre": self.centre,
                "speed": self.speed, "loading_start": self.loading_start,
                "diameter": self.diameter, "thickness": self.thickness}

    @classmethod
    def restore(cls, state):
        return cls(state["left"], state["right"], state["centre"], state["speed"],
                   state["loading_start"], state["diameter"], state["thickness"])


def run_bts(specimen: Specimen, params: dict, progress: Callable[[str], None] | None = None,
            domain=None, restart: str | os.PathLike | None = None,
            resume: Restart | None = None,
            observer: Callable[[Model], None] | None = None) -> TestResult:
    """Run a virtual Brazilian test.

    Parameters
    ----------
    specimen : bpmpipe.specimen.genesis.Specimen
        A disc (``specimen.shape = disc``).
    params : dict
        Resolved parameters; the loading rate (:func:`~bpmpipe.lab.harness.platen_speed`)
        is a diametral strain (both jaws together), ``test.bts_contact_arc`` the arc each
        jaw holds; the stop rule is :class:`~bpmpipe.lab.stopping.PeakWatch`.
    progress : callable, optional
        Receives a status line every ``test.progress_every`` steps.
    domain : bpmpipe.parallel.domain.MpiDomain, optional
        Run domain-decomposed; every rank returns the same curves and responses, equal
        to the serial run's.
    restart : str or Path, optional
        Write a restart file here every ``test.restart_every`` loading steps.
    resume : bpmpipe.lab.driver.Restart, optional
        Continue from a restart file (:func:`bpmpipe.lab.driver.load_restart`).
    observer : callable, optional
        Called as ``observer(model)`` on every rank after every sample (e.g. a VTK
        writer).

    Returns
    -------
    TestResult
        Curves ``step, time, displacement, diametral_strain, load, tensile_stress,
        breaks_tension, breaks_shear``; responses ``bts_pa``, ``peak_load_n``, the split
        measures (:func:`split_measures` of the tensile breaks) and the rest.

    Raises
    ------
    InputError
        The specimen is not a disc, or a jaw's arc holds no ball.
    """
    shape = specimen.attrs.get("shape")
    if shape != "disc":
        raise InputError("specimen.shape", shape, "the Brazilian test needs a disc (disc)")
    start = time.perf_counter()
    if resume is None:
        model = build_model(specimen, params, domain=domain)
        model.step(params["test.relax_steps"])
        loading = BtsLoading.start(model, specimen, params)
        state = None
    else:
        model, state = resume.model, resume.progress
        loading = BtsLoading.restore(resume.loading_state)
    checkpoint = (Checkpoint(restart, params["test.restart_every"], specimen, params)
                  if restart is not None else None)
    rows = run_loading(model, loading, params, progress, observer, checkpoint, state)

    curves = rows_to_curves(rows, BtsLoading.columns)
    peak = int(np.argmax(curves["load"]))
    breaks = model.gathered_breaks()
    near, coverage = split_measures(breaks["position"][breaks["mode"] == BREAK_TENSION],
                                    loading.centre, 0.5 * loading.diameter)
    responses = {
        "bts_pa": brazilian_strength(float(curves["load"][peak]), loading.diameter,
                                     loading.thickness),
        "peak_load_n": float(curves["load"][peak]),
        "diametral_strain_at_peak": float(curves["diametral_strain"][peak]),
        "tension_near_diameter": near,
        "split_coverage": coverage,
        "jaw_balls": int(len(loading.left) + len(loading.right)),
        "breaks_tension": int(curves["breaks_tension"][-1]),
        "breaks_shear": int(curves["breaks_shear"][-1]),
        **run_record(specimen, model, start),
    }
    return TestResult(curves, responses, model)
