"""The parameters of a virtual test: one table of names, defaults, units and ranges.

Every parameter has a dotted name (``bond.tensile_strength``), the name used in
``config.yaml`` sections, in ``--set key=value`` and in the files a run writes.  The
table below is the one place where defaults and allowed ranges live; validation,
``--help`` and the run files read it.

Units are SI except angles, which are in degrees (as PFC users write them).
"""

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from math import inf
from pathlib import Path

from bpmpipe.errors import InputError


@dataclass(frozen=True)
class Spec:
    """A parameter: default, unit, allowed interval and meaning."""

    default: object
    unit: str
    help: str
    low: float = -inf
    high: float = inf
    low_open: bool = True
    high_open: bool = True
    kind: type = float
    nullable: bool = False
    choices: tuple = ()

    def allowed(self):
        """Human-readable allowed range."""
        if self.choices:
            return "one of " + ", ".join(map(str, self.choices))
        if self.kind is bool:
            return "true or false"
        lo = "(" if self.low_open else "["
        hi = ")" if self.high_open else "]"
        text = f"must be in {lo}{self.low:g}, {self.high:g}{hi}"
        text += f" {self.unit}" if self.unit not in ("", "1") else ""
        return text + (", or null" if self.nullable else "")


#: the largest levels of the effects that are parameters of their own (docs/effects.md)
FLAWS_MAX_FRACTION = 0.5
HETEROGENEITY_MAX_CV = 1.0
#: the default crack gaps of the flaws: mean in mean radii and relative half-width of
#: their uniform distribution (docs/effects.md: with them the flawed fraction spans no
#: toe to the real range of toes)
FLAWS_GAP_MEAN = 5e-3
FLAWS_GAP_SPREAD = 0.5


def _pos(default, unit, help, **kw):
    return Spec(default, unit, help, low=0.0, **kw)


SPECS = {
    # --- parallel bond (Potyondy & Cundall 2004): the five calibration factors first
    "bond.tensile_strength": _pos(1.75e8, "Pa", "parallel-bond tensile strength sigma_c"),
    "bond.cohesion": _pos(1.75e8, "Pa", "parallel-bond cohesion c"),
    "bond.effective_modulus": _pos(6.2e10, "Pa", "parallel-bond effective modulus E_bar"),
    "bond.friction_angle": Spec(
        30.0, "deg", "parallel-bond friction angle phi_bar", low=0.0, high=90.0, low_open=False
    ),
    "bond.stiffness_ratio": _pos(2.5, "1", "parallel-bond normal/shear stiffness ratio kappa_bar"),
    "bond.radius_multiplier": _pos(1.0, "1", "bond radius / smaller ball radius lambda_bar"),
    "bond.moment_factor": Spec(
        1.0, "1", "moment-contribution factor beta_bar", low=0.0, high=1.0, low_open=False,
        high_open=False,
    ),
    # --- flat joint (Potyondy 2012; bpmpipe.dem.flat_joint): the contact of bonded pairs
    # when bond.model = flat_joint; stiffness and interface radius are the parallel bond's
    # (bond.effective_modulus, bond.stiffness_ratio, bond.radius_multiplier)
    "bond.model": Spec("parallel", "", "contact of the bonded pairs: parallel (parallel "
                       "bond + linear contact) or flat_joint (a flat joint on a fraction "
                       "bond.fj_fraction of them, parallel bonds on the rest)", kind=str,
                       choices=("parallel", "flat_joint")),
    "bond.fj_fraction": Spec(1.0, "1", "flat_joint: fraction of the bonded pairs that get a "
                             "flat joint (drawn with specimen.seed)", low=0.0, high=1.0,
                             low_open=False, high_open=False),
    "bond.fj_radial_elements": Spec(1, "1", "flat_joint: element rings N_r", low=1,
                                    low_open=False, kind=int),
    "bond.fj_angular_elements": Spec(4, "1", "flat_joint: element sectors N_alpha", low=1,
                                     low_open=False, kind=int),
    # (with specimen.install_gap_ratio 0.6 and the parallel bond's Lac du Bonnet pick these
    # give UCS 204 MPa, E 66 GPa at resolution 13.5: docs/flat-joint.md)
    "bond.fj_tensile_strength": _pos(7.0e6, "Pa", "flat_joint: element tensile strength"),
    "bond.fj_cohesion": _pos(1.06e8, "Pa", "flat_joint: element cohesion c"),
    "bond.fj_friction_angle": Spec(40.0, "deg", "flat_joint: element friction angle phi "
                                   "(bonded shear strength c - sigma tan phi)", low=0.0,
                                   high=90.0, low_open=False),
    "bond.fj_residual_friction": Spec(0.6, "1", "flat_joint: friction coefficient mu_r of "
                                      "a broken element", low=0.0, low_open=False),
    "bond.fj_slit_fraction": Spec(0.0, "1", "flat_joint: fraction of the flat joints "
                                  "installed slit (every element unbonded, the grains in "
                                  "contact; drawn with specimen.seed)", low=0.0, high=1.0,
                                  low_open=False, high_open=False),
    # --- linear contact model
    "contact.effective_modulus": _pos(
        None, "Pa", "contact effective modulus E*; null = same as bond.effective_modulus",
        nullable=True,
    ),
    "contact.stiffness_ratio": _pos(
        None, "1",
        "contact normal/shear stiffness ratio kappa*; null = same as bond.stiffness_ratio",
        nullable=True,
    ),
    "contact.friction": Spec(0.5, "1", "ball-ball friction coefficient mu", low=0.0,
                             low_open=False),
    # --- material
    "material.density": _pos(2650.0, "kg/m^3", "grain density"),
    "material.damping": Spec(0.7, "1", "local damping coefficient alpha", low=0.0, high=1.0,
                             low_open=False),
    # --- specimen genesis (independent of the calibration factors)
    "specimen.shape": Spec("cylinder", "", "specimen shape", kind=str,
                           choices=("cylinder", "disc")),
    "specimen.diameter": _pos(0.05, "m", "specimen diameter D"),
    "specimen.resolution": Spec(13.5, "1", "particles across the diameter, D / (2 R_mean)",
                                low=6.0, low_open=False),
    "specimen.radius_ratio": Spec(1.66, "1", "R_max / R_min of the uniform radius distribution",
                                  low=1.0, low_open=False),
    "specimen.locked_in_stress": _pos(1.0e6, "Pa", "isotropic stress the packing is servoed to"),
    "specimen.install_gap_ratio": Spec(
        0.0, "1", "bonds installed where gap <= ratio * mean radius", low=0.0, low_open=False
    ),
    "specimen.genesis_modulus": _pos(
        6.2e10, "Pa", "contact modulus used during packing (fixed: keeps genesis factor-free)"
    ),
    "specimen.seed": Spec(1, "", "packing seed", low=0, low_open=False, kind=int),
    "specimen.even_cloud": Spec(
        False, "", "genesis's initial cloud gives every height band its share of the solid "
        "volume (docs/specimens.md)", kind=bool),
    "specimen.balanced_servo": Spec(
        False, "", "genesis's last servo shrinks the jammed packing no faster than it grew, "
        "evens the two caps' forces and the contact overlap of ten height bands, and the "
        "packing is bonded at its stop, not after a settle (docs/specimens.md)", kind=bool),
    "specimen.match_ends": Spec(
        False, "", "bond each end layer of a cylinder to the interior's coordination "
        "(docs/specimens.md)", kind=bool),
    # --- virtual UCS test
    "test.strain_per_transit": _pos(
        6.6e-5, "1", "loading rate: strain imposed while a P-wave crosses the specimen "
        "(height, or the disc's diameter) once, t_p = length * sqrt(density / "
        "bond.effective_modulus); independent of the time step"),
    "test.strain_per_step": _pos(None, "1", "expert override of the loading rate: strain "
                                 "per time step; null = from test.strain_per_transit",
                                 nullable=True),
    "test.ramp_transits": Spec(0.0, "1", "platens brought from rest to their loading speed "
                               "over this many P-wave transits of the specimen, as a half "
                               "cosine (UCS and triaxial; bpmpipe.lab.ramp); 0 = at full "
                               "speed from the first step", low=0.0, low_open=False,
                               high=100.0, high_open=False),
    "test.timestep_safety": Spec(0.8, "1", "time step = safety * the stability limit "
                                 "2 / (omega_max sqrt(1 + damping)) of the packing",
                                 low=0.0, high=1.0, high_open=False),
    "test.timestep": _pos(None, "s", "fixed time step; null = safety * stability limit",
                          nullable=True),
    "test.stop_fraction": Spec(0.7, "1", "stop when post-peak stress < fraction * peak",
                               low=0.0, high=1.0),
    "test.max_strain": _pos(0.05, "1", "stop at this axial strain whatever happens"),
    "test.platen_friction": Spec(0.0, "1", "platen-ball friction coefficient", low=0.0,
                                 low_open=False),
    "test.relax_steps": Spec(2000, "steps", "steps of relaxation after the vessel is removed",
                             low=0, low_open=False, kind=int),
    "test.sample_every": Spec(40, "steps", "record the curve every this many steps", low=1,
                              low_open=False, kind=int),
    "test.restart_every": Spec(0, "steps", "write a restart file every this many loading "
                               "steps (rounded up to a sample); 0 = never", low=0,
                               low_open=False, kind=int),
    "test.progress_every": Spec(5000, "steps", "status line every this many steps; 0 = quiet",
                                low=0, low_open=False, kind=int),
    # --- Brazilian and triaxial tests (bpmpipe.lab.bts, bpmpipe.lab.triaxial)
    "test.post_peak_strain": _pos(
        0.25, "1", "BTS/triaxial: stop once the strain passes the strain at peak by this "
        "fraction of it without a new peak (a ductile post-peak never drops to stop_fraction)"
    ),
    "test.bts_contact_arc": Spec(20.0, "deg", "BTS: arc of the rim each rigid jaw holds "
                                 "(2 alpha >= 20 deg starts the split at the centre)",
                                 low=0.0, high=90.0, high_open=False),
    "test.confining_stress": Spec(1.0e7, "Pa", "triaxial: confining stress sigma_3 held by "
                                  "the servo-controlled lateral wall", low=0.0, low_open=False),
    "test.servo_gain": Spec(0.8, "1", "triaxial: servo relaxation factor alpha (fraction of "
                            "the stress error corrected per step)", low=0.0, high=1.0,
                            high_open=False),
    "test.servo_tolerance": Spec(0.005, "1", "triaxial: consolidation ends when the axial and "
                                 "lateral stresses are within this fraction of sigma_3",
                                 low=0.0, high=0.1, high_open=False),
    # --- the effect library (bpmpipe.effects, docs/effects.md): level 0 = the base model
    "effect.flaws.fraction": Spec(
        0.0, "1", "flaws: fraction of the bonded pairs that start as open microcracks (no "
        "bond; the contact acts once the pair has closed by its gap); the level eta",
        low=0.0, high=FLAWS_MAX_FRACTION, low_open=False, high_open=False),
    "effect.flaws.gap": _pos(
        FLAWS_GAP_MEAN, "1", "flaws: mean crack gap / mean particle radius (gaps uniform on "
        "gap * [1 - spread, 1 + spread])"),
    "effect.flaws.gap_spread": Spec(
        FLAWS_GAP_SPREAD, "1", "flaws: half-width of the uniform gap distribution / the mean "
        "gap (0 = every crack has the mean gap)", low=0.0, high=1.0, low_open=False,
        high_open=False),
    "effect.heterogeneity.cv": Spec(
        0.0, "1", "heterogeneity: coefficient of variation of the per-bond factor (mean 1) "
        "on bond.tensile_strength and bond.cohesion; the level eta", low=0.0,
        high=HETEROGENEITY_MAX_CV, low_open=False, high_open=False),
    "effect.heterogeneity.distribution": Spec(
        "lognormal", "", "heterogeneity: distribution of the per-bond strength factor",
        kind=str, choices=("lognormal", "weibull")),
}

#: the five calibration factors of the seed method (Chehrehgani et al.), in design order
CALIBRATION_FACTORS = (
    "bond.tensile_strength",
    "bond.cohesion",
    "bond.effective_modulus",
    "bond.friction_angle",
    "bond.stiffness_ratio",
)


def defaults() -> dict[str, object]:
    """Flat dict of every parameter at its default."""
    return {key: spec.default for key, spec in SPECS.items()}


def coerce(key, value):
    """Convert ``value`` (maybe a string from ``--set``) to the type of ``key``.

    Raises
    ------
    InputError
        For an unknown key or a value of the wrong type.
    """
    if key not in SPECS:
        raise InputError(key, value, "unknown parameter; known: " + ", ".join(sorted(SPECS)))
    spec = SPECS[key]
    if spec.kind is bool:
        # a bool, its text, or the 0/1 a netCDF attribute stores it as
        if isinstance(value, bool) or (isinstance(value, int | float) and value in (0, 1)):
            return bool(value)
        flag = {"true": True, "false": False}.get(str(value).strip().lower())
        if flag is None:
            raise InputError(key, value, spec.allowed())
        return flag
    if isinstance(value, str):
        text = value.strip()
        if spec.nullable and text.lower() in ("null", "none", "~", ""):
            return None
        if spec.kind is str:
            return text
        try:
            number = float(text)
        except ValueError:
            raise InputError(key, value, "not a number; " + spec.allowed()) from None
        value = number
    if value is None:
        if spec.nullable:
            return None
        raise InputError(key, value, spec.allowed())
    if spec.kind is str:
        return str(value)
    if isinstance(value, bool):
        raise InputError(key, value, spec.allowed())
    if spec.kind is int:
        if float(value) != int(value):
            raise InputError(key, value, "must be a whole number; " + spec.allowed())
        return int(value)
    return float(value)


def check(key, value):
    """Raise :class:`InputError` if ``value`` is outside the allowed range of ``key``."""
    spec = SPECS[key]
    if value is None:
        if not spec.nullable:
            raise InputError(key, value, spec.allowed())
        return
    if spec.choices:
        if value not in spec.choices:
            raise InputError(key, value, spec.allowed())
        return
    if value != value:  # NaN
        raise InputError(key, value, spec.allowed())
    below = value <= spec.low if spec.low_open else value < spec.low
    above = value >= spec.high if spec.high_open else value > spec.high
    if below or above:
        raise InputError(key, value, spec.allowed())


def flatten(tree, prefix=""):
    """Flatten a nested mapping (a config section tree) into dotted keys."""
    flat = {}
    for name, value in tree.items():
        key = f"{prefix}{name}"
        if isinstance(value, dict):
            flat.update(flatten(value, key + "."))
        else:
            flat[key] = value
    return flat


def resolve(overrides: Iterable[tuple[str, object]] = (),
            base: Mapping[str, object] | None = None) -> dict[str, object]:
    """Defaults, then ``base`` (a flat dict), then ``overrides``; coerced and validated.

    Parameters
    ----------
    overrides : iterable of (str, object)
        Later entries win.  Values may be strings (from ``--set``).
    base : dict, optional
        Flat dotted-key mapping, e.g. from a config file.

    Returns
    -------
    dict
        Every parameter, validated.  ``contact.effective_modulus`` and
        ``contact.stiffness_ratio`` stay null when null; the model takes the bond values
        for them (:class:`bpmpipe.dem.model.Model`).

    Examples
    --------
    >>> p = resolve([("specimen.resolution", "6"), ("bond.tensile_strength", 2e8)])
    >>> p["specimen.resolution"], p["bond.tensile_strength"]
    (6.0, 200000000.0)
    """
    params = defaults()
    for key, value in list((base or {}).items()) + list(overrides):
        params[key] = coerce(key, value)
    for key, value in params.items():
        check(key, value)
    return params


#: what errors about a config file call it (a library error names the file, not a flag)
CONFIG_FILE = "config file"


def load_config_sections(path: str | os.PathLike) -> dict[str, object]:
    """Read the physics sections (bond, contact, material, specimen, test, effect) of a YAML
    file.

    Other top-level sections (the campaign's design, targets, ...) are ignored here.
    Numbers may be written ``2e8`` (:func:`bpmpipe.data.yamlio.load_yaml`).

    Returns
    -------
    dict
        Flat dotted keys, ready for ``resolve(base=...)``.

    Raises
    ------
    FileInputError
        Naming the config file: missing, unreadable, not YAML, or not a mapping.
    """
    from bpmpipe.data.yamlio import load_yaml
    from bpmpipe.errors import FileInputError

    tree = load_yaml(Path(path), role=CONFIG_FILE) or {}
    if not isinstance(tree, dict):
        raise FileInputError(CONFIG_FILE, path, "top level must be a mapping")
    sections = {k: v for k, v in tree.items() if k in {"bond", "contact", "material",
                                                        "specimen", "test", "effect"}}
    return flatten(sections)
