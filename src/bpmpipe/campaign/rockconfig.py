"""A campaign configuration for any rock, from its lab data (``bpmpipe init``).

The default campaign's factor ranges are centred on Lac du Bonnet granite.  For another
rock they must move with its targets, or the targets fall outside the design and the
optimiser (which never extrapolates) cannot reach them.  :func:`rock_config` centres
them by the model's measured scaling

    UCS ~ k1 * sigma_c (with c = sigma_c),     E ~ k2 * E_bar,

so sigma_c = c = UCS / k1 and E_bar = E / k2 sit at the centre of the design, and each
range keeps the default campaign's relative half-width (:data:`RELATIVE_HALF_WIDTH`).
The bond friction angle and stiffness ratio keep the default ranges (they are not
scaled by the targets).  Every other setting (design, fit, optimiser, validation,
physics) is the default campaign's: the file is merged over ``config/config.yaml``.

The lab data's UCS and E (with their sd) are the targets by default (the seed method's);
``targets`` adds Poisson's ratio, sigma_ci / UCS, the BTS or the triaxial peak sigma1
(for the last two the campaign runs a Brazilian or triaxial test per design point,
``design.tests``, the triaxial one at the lab's confining stress,
``test.confining_stress``).  Every other feature the data hold (Poisson's ratio, BTS,
sigma_ci / UCS, the envelope's friction angle) is diagnostic: the split the gap
diagnosis reads.
"""

import re
import textwrap
from pathlib import Path

from bpmpipe.campaign.layout import BASE_TEST, TEST_OF, TEST_RESPONSES
from bpmpipe.data.atomic import write_text_atomic
from bpmpipe.errors import FileInputError, InputError
from bpmpipe.lab.labdata import read_labdata
from bpmpipe.lab.labsummary import summarize

#: the model's scaling (k1, k2) per specimen size, measured with this DEM and the default
#: installation gap (config/config.yaml and config/ci.yaml state the runs): resolution
#: 13.5 with both genesis switches (the default campaign's specimens), sigma_c = c = 175
#: MPa, E_bar = 90 GPa -> UCS 246.7 MPa, E 71.5 GPa (the 6 centre runs of the default
#: campaign, docs/specimens.md): k1 = 1.41, k2 = 0.79 (the earlier genesis: 1.17, 0.76);
#: resolution 7 at the CI loading rate, earlier genesis, 400 / 160 -> 345 MPa / 99 GPa
#: (seeds 1-2): k1 = 0.86, k2 = 0.62
SCALING = {"default": (1.41, 0.79), "ci": (0.86, 0.62)}

#: relative half-width of the strength and modulus ranges: the default campaign's
#: (sigma_c 80-200 MPa about 140: 0.43; E_bar 58-116 GPa about 87: 1/3), wide enough
#: that the scaling's error (a few per cent between seeds and sizes) keeps the targets
#: well inside the factorial cube
RELATIVE_HALF_WIDTH = {"strength": 0.43, "modulus": 1.0 / 3.0}

#: the diagnostic features a lab data set can give (:func:`lab_features`)
DIAGNOSTIC_FEATURES = ("poisson", "bts", "ci_ratio", "friction_angle")

#: the targets every campaign fits (the seed method's)
REQUIRED_TARGETS = ("ucs", "young")

#: the targets in Pa (the others are ratios), for the comments of the file
STRESS_TARGETS = ("ucs", "young", "bts", "sigma1")

#: the features that may be targets besides those (``sigma1``: the triaxial peak at the
#: confining stress of :func:`lab_features`; each measured by the test
#: :data:`bpmpipe.campaign.layout.TEST_OF` names)
OPTIONAL_TARGETS = ("poisson", "bts", "sigma1", "ci_ratio")

#: the CI size's settings, config/ci.yaml's (a --configfile given on the command line
#: replaces the profile's config/ci.yaml, so the rock's file carries them itself)
CI_SETTINGS = textwrap.dedent("""\
    # CI size (config/ci.yaml): ~540 particles, the earlier genesis, twice the default
    # loading rate, platens ramped up over 3 transits, 3 centre runs, at most 3
    # validation seeds and 1 per extreme; checks that the campaign runs, not the physics.
    specimen:
      resolution: 7.0
      even_cloud: false
      balanced_servo: false
      match_ends: false
    test:
      strain_per_transit: 1.32e-4
      relax_steps: 1000
      sample_every: 10
      ramp_transits: 3.0
    design:
      center_points: 3
    validation:
      max_replicates: 3
      extreme_replicates: 1
    """)


def lab_features(path):
    """The features of a lab data set, SI units, each with its sd where the data give one.

    Returns
    -------
    features : dict[str, tuple[float, float or None]]
        ``ucs`` and ``young`` always; ``poisson``, ``bts``, ``ci_ratio`` (sigma_ci / UCS),
        ``friction_angle`` (of the Mohr-Coulomb envelope), whichever the data hold; and
        ``sigma1``, the triaxial peak of the confining stress with most specimen entries
        (the highest of those tied: the most leverage on the friction), with it
        ``sigma3`` (that stress, as (value, None)).
    rock : str

    Raises
    ------
    FileInputError
        If the data set has no UCS test with both UCS and Young's modulus.
    """
    data = read_labdata(path)
    summary = summarize(data)
    stats = {(g["test"], g["quantity"]): g for g in summary["groups"]
             if g["confining_pa"] is None}
    missing = [name for name in REQUIRED_TARGETS if ("ucs", name) not in stats]
    if missing:
        raise FileInputError("lab", path, "a UCS test giving " + " and ".join(missing)
                             + " (the targets of a campaign)")

    def feature(key):
        return float(stats[key]["mean"]), stats[key]["sd"]

    features = {name: feature(("ucs", name)) for name in REQUIRED_TARGETS}
    if ("ucs", "poisson") in stats:
        features["poisson"] = feature(("ucs", "poisson"))
    if ("bts", "bts") in stats:
        features["bts"] = feature(("bts", "bts"))
    if ("ucs", "sigma_ci") in stats:
        features["ci_ratio"] = (float(stats[("ucs", "sigma_ci")]["mean"])
                                / features["ucs"][0], None)
    if isinstance(summary["envelope"], dict):
        features["friction_angle"] = (float(summary["envelope"]["friction_angle_deg"]), None)
    peaks = [g for g in summary["groups"] if g["test"] == "triaxial"
             and g["quantity"] == "sigma1" and g["confining_pa"]]
    if peaks:
        chosen = max(peaks, key=lambda g: (g["entries"], g["confining_pa"]))
        features["sigma1"] = (float(chosen["mean"]), chosen["sd"])
        features["sigma3"] = (float(chosen["confining_pa"]), None)
    return features, data.rock


def rock_config(lab_path, *, name=None, size="default", scaling=None, targets=REQUIRED_TARGETS):
    """The text of a commented campaign config for the rock of ``lab_path``.

    Parameters
    ----------
    lab_path : str or Path
        A lab data set (format ``bpmpipe-lab/1``, :mod:`bpmpipe.lab.labdata`).
    name : str, optional
        Campaign name (default: the rock's name as a file-name-safe slug, ``_ci`` added
        at the CI size so that the two sizes keep separate results folders).
    size : {"default", "ci"}
        Specimen size the scaling is for; ``ci`` also writes the CI size's settings.
    scaling : tuple[float, float], optional
        (k1, k2) instead of the measured :data:`SCALING` of ``size``.
    targets : Iterable[str]
        The features to fit: ``ucs`` and ``young``, and any of :data:`OPTIONAL_TARGETS`
        the data hold (``bts`` adds a Brazilian test to every design run).

    Returns
    -------
    str
        YAML with comments, to merge over ``config/config.yaml``.
    """
    if size not in SCALING:
        raise InputError("size", size, "one of " + ", ".join(SCALING))
    k1, k2 = SCALING[size] if scaling is None else scaling
    for label, k in (("k1", k1), ("k2", k2)):
        if not (isinstance(k, float | int) and k > 0):
            raise InputError(f"scaling {label}", k, "a number > 0")
    features, rock = lab_features(lab_path)
    targets = list(dict.fromkeys([*REQUIRED_TARGETS, *targets]))
    for target in targets:
        if target not in (*REQUIRED_TARGETS, *OPTIONAL_TARGETS):
            raise InputError("targets", target, "ucs, young and any of "
                             + ", ".join(OPTIONAL_TARGETS))
        if target not in features:
            raise FileInputError("lab", lab_path, f"a {target} result (asked for as a target)")
    tests = [test for test in TEST_RESPONSES if test == BASE_TEST
             or any(TEST_OF[target] == test for target in targets)]
    name = name or _slug(rock) + ("_ci" if size == "ci" else "")
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):
        raise InputError("name", name, "letters, digits, '_', '.', '-' (a folder name)")
    ucs, young = features["ucs"][0], features["young"][0]
    strength, modulus = ucs / k1, young / k2
    s_half, m_half = RELATIVE_HALF_WIDTH["strength"], RELATIVE_HALF_WIDTH["modulus"]
    lines = [
        f"# Campaign for {rock}, written by `bpmpipe init --lab {lab_path}`.",
        "# Merged over config/config.yaml (design, fit, optimiser, validation and physics",
        "# are the default campaign's).  Run it with",
        "#   python -m bpmpipe.campaign run --configfile <this file>"
        + (" --workflow-profile profiles/ci" if size == "ci" else ""),
        "#",
        f"# Factor ranges centred on the targets by the model's scaling at the {size} size:",
        f"#   UCS ~ k1 sigma_c (c = sigma_c), k1 = {k1:g};   E ~ k2 E_bar, k2 = {k2:g}",
        f"# so sigma_c = c = {strength / 1e6:.4g} MPa and E_bar = {modulus / 1e9:.4g} GPa at "
        "the centre,",
        f"# +/-{100 * s_half:.0f} % and +/-{100 * m_half:.0f} % at the axial extremes (the "
        "default campaign's relative widths).",
        "# Keys this rock's data lack are null: the file is merged key by key over",
        "# config/config.yaml, whose Lac du Bonnet values must not leak in.",
        f"campaign: {name}",
        "",
        "# fitted by the calibration (SI units)",
        "targets:",
    ]
    lines += [f"  {key}: {_number(features[key][0])}"
              + ("    # Pa" if key in STRESS_TARGETS else "") for key in targets]
    lines += ["# lab standard deviations (null: not in the data; relative errors then)",
              "target_sd:"]
    lines += [f"  {key}: {_number(features[key][1]) if features[key][1] else 'null'}"
              for key in targets]
    lines += ["# in the lab data, not fitted: compared by the gap diagnosis (SI units)",
              "diagnostic:"]
    lines += [f"  {key}: null    # a target" if key in targets else
              f"  {key}: {_number(features[key][0]) if key in features else 'null'}"
              for key in DIAGNOSTIC_FEATURES]
    design_tests = (f"  # the tests of every design run and validation seed (the Brazilian "
                    f"test measures BTS, the triaxial test sigma1)\n"
                    f"  tests: [{', '.join(tests)}]\n" if tests != ["ucs"] else "")
    confining = (f"  # sigma_3 of the triaxial test: the lab's for the sigma1 target\n"
                 f"  confining_stress: {_number(features['sigma3'][0])}\n"
                 if "sigma1" in targets else "")
    if size != "ci":
        for section, text in (("design", design_tests), ("test", confining)):
            if text:
                lines += ["", f"{section}:", text.rstrip("\n")]
    lines += [
        "",
        "factors:",
        f"  bond.tensile_strength: {{low: {_number(strength * (1 - s_half))}, "
        f"high: {_number(strength * (1 + s_half))}}}",
        f"  bond.cohesion: {{low: {_number(strength * (1 - s_half))}, "
        f"high: {_number(strength * (1 + s_half))}}}",
        f"  bond.effective_modulus: {{low: {_number(modulus * (1 - m_half))}, "
        f"high: {_number(modulus * (1 + m_half))}}}",
        "  bond.friction_angle: {low: 0.0, high: 60.0}",
        "  bond.stiffness_ratio: {low: 1.5, high: 3.5}",
        "",
    ]
    text = "\n".join(lines)
    if size != "ci":
        return text
    return text + CI_SETTINGS.replace("design:\n", "design:\n" + design_tests, 1).replace(
        "test:\n", "test:\n" + confining, 1)


def write_rock_config(lab_path, out, *, force=False, **options):
    """Write :func:`rock_config` to ``out`` atomically (refuses to overwrite unless forced)."""
    if Path(out).exists() and not force:
        raise FileInputError("out", out, "a path that does not exist yet (or --force)")
    write_text_atomic(out, rock_config(lab_path, **options))
    return out


def _number(value):
    """A float YAML 1.1 reads as a number (a point in the mantissa, a signed exponent)."""
    mantissa, exponent = f"{float(value):.6e}".split("e")
    mantissa = mantissa.rstrip("0")
    mantissa += "0" if mantissa.endswith(".") else ""
    return f"{mantissa}e{int(exponent):+d}"


def _slug(text):
    """A campaign name from a rock's name."""
    slug = re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_").lower()
    return slug or "rock"
