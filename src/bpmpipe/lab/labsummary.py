"""What a lab data set says: each specimen's results and curve features, the mean and
standard deviation per group, test type (and confining stress), and the failure
envelope when there are triaxials.

Conventions: stresses of thresholds (sigma_ci, sigma_cd) and of peaks are total axial
stresses sigma_1; moduli of a triaxial curve come from its deviator.  A summary value
given in the data set is the specimen's value; features computed from its curve are
listed beside it, never silently swapped in for it.  A curve's features fill only the
results the data set does not state, and are marked as derived; a feature the curve
does not support (:class:`bpmpipe.lab.features.Determined` with a reason) fills
nothing and is listed with its reason.
"""

import math

import numpy as np

from bpmpipe.errors import FileInputError, InputError, SimulationError
from bpmpipe.lab.bts import brazilian_strength
from bpmpipe.lab.envelope import fit_envelope
from bpmpipe.lab.features import CLOSURE_WINDOW, curve_assessment
from bpmpipe.lab.labdata import RESULTS, Value
from bpmpipe.lab.shape import TANGENT_WINDOW

#: result name <- feature name, for results a compression curve gives
FROM_FEATURES = {"young": "young_pa", "poisson": "poisson", "sigma_ci": "sigma_ci_pa",
                 "sigma_cd": "sigma_cd_pa"}
#: features read off the deviator that are reported as total axial stresses sigma_1
SIGMA1_FEATURES = frozenset({"peak_pa", "sigma_cc_pa", "sigma_ci_pa", "sigma_cd_pa",
                             "residual_pa"})


def windows(data=None, tangent_window=None, closure_window=None):
    """The feature windows: given ones, else the data set's (if any), else the
    defaults."""
    stated = data.features if data is not None else {}
    return {"window": tangent_window or stated.get("tangent_window", TANGENT_WINDOW),
            "closure_window": closure_window or stated.get("closure_window",
                                                           CLOSURE_WINDOW)}


def compression_curve(specimen):
    """Axial strain, axial stress sigma_1 and lateral strain (or None) of a UCS or
    triaxial curve in SI, over the curve's rows (its ``span``), counted from the first."""
    c = specimen.curve.used
    g = specimen.geometry
    if "axial_stress" in c:
        stress = c["axial_stress"]
    else:
        stress = c["axial_load"] / (math.pi * 0.25 * g["diameter"] ** 2)
    if "axial_strain" in c:
        strain = c["axial_strain"] - c["axial_strain"][0]
    else:
        strain = (c["axial_displacement"] - c["axial_displacement"][0]) / g["height"]
    lateral = c.get("lateral_strain")
    if lateral is not None:
        lateral = lateral - lateral[0]
    return strain, stress, lateral


def curve_assessment_of(specimen, windows=None):
    """The :func:`bpmpipe.lab.features.curve_assessment` of a specimen's curve (SI; the
    thresholds as deviator stresses), or None for a specimen without a compression
    curve."""
    if specimen.curve is None or specimen.test == "bts":
        return None
    strain, stress, lateral = compression_curve(specimen)
    try:
        return curve_assessment(strain, stress - (specimen.confining or 0.0), lateral,
                                **(windows or {}))
    except SimulationError:
        raise FileInputError("curve", specimen.curve.file,
                             f"specimen {specimen.id!r}: fewer than three rows between 40 % "
                             "and 60 % of the peak, too few to measure E") from None


def curve_results(specimen, windows=None):
    """Features of a specimen's curve (empty without a curve), as result names in SI,
    and the reasons of those the curve does not support (name -> reason).

    A Brazilian curve gives ``bts`` = 2 F_max / (pi D t); a compression curve gives
    ``ucs`` or ``sigma1`` (its peak), ``young``, ``poisson``, ``sigma_ci``, ``sigma_cd``
    and the other features of :func:`bpmpipe.lab.features.curve_assessment` under their
    own names (NaN where not determinable).
    """
    if specimen.curve is None:
        return {}, {}
    if specimen.test == "bts":
        g = specimen.geometry
        load = float(specimen.curve.used["axial_load"].max())
        return {"bts": brazilian_strength(load, g["diameter"], g["thickness"])}, {}
    assessed = curve_assessment_of(specimen, windows)
    confining = specimen.confining or 0.0
    renamed = {key: name for name, key in FROM_FEATURES.items()}
    renamed["peak_pa"] = "sigma1" if specimen.test == "triaxial" else "ucs"
    out, reasons = {}, {}
    for key, d in assessed.items():
        name = renamed.get(key, key)
        value = d.value + confining if key in SIGMA1_FEATURES else d.value
        out[name] = value
        if d.reason is not None:
            reasons[name] = d.reason
    return out, reasons


def specimen_values(specimen, windows=None):
    """The specimen's values (its stated results, then curve results it does not state
    and the curve supports) and the names of those derived from the curve."""
    values = dict(specimen.results)
    derived = []
    results, _ = curve_results(specimen, windows)
    for name, value in results.items():
        if name in RESULTS[specimen.test] and name not in values and value == value:
            values[name] = Value(float(value))
            derived.append(name)
    return values, derived


def pooled(entries):
    """Mean, sd and count of several (Value, n) entries.

    Entries that each summarise n replicates with mean m and sd s pool as
    M = sum(n m) / N and s^2 = (sum((n - 1) s^2) + sum(n (m - M)^2)) / (N - 1) (the
    pooled variance of the union of the groups).  A single entry is returned as stated;
    when some count or sd is unknown, the sd of several entries is None (not guessed).
    """
    if len(entries) == 1:
        value, n = entries[0]
        return value.mean, value.sd, n
    known = all(n is not None and (value.sd is not None or n == 1) for value, n in entries)
    if not known:
        return float(np.mean([v.mean for v, _ in entries])), None, None
    counts = np.array([n for _, n in entries], float)
    means = np.array([v.mean for v, _ in entries])
    sds = np.array([v.sd or 0.0 for v, _ in entries])
    total = counts.sum()
    mean = float((counts * means).sum() / total)
    var = ((counts - 1) * sds**2).sum() + (counts * (means - mean) ** 2).sum()
    return mean, float(math.sqrt(var / (total - 1))), int(total)


def group_key(specimen):
    """Entries pool per rock group, test type and (triaxial) confining stress."""
    return (specimen.group, specimen.test,
            specimen.confining if specimen.test == "triaxial" else None)


def summarize(data, tangent_window=None, closure_window=None):
    """Per-specimen values and curve features, group statistics and the envelope.

    Parameters
    ----------
    data : bpmpipe.lab.labdata.LabData
    tangent_window, closure_window : float, optional
        Feature windows (fractions of the peak); default the data set's, else
        :func:`windows`' defaults.

    Returns
    -------
    dict
        ``windows``: the windows used; ``specimens``: list of ``{id, group, test,
        confining_pa, values, derived, curve, not_determinable}`` (``values``: name ->
        (mean, sd); ``derived``: the names of values taken from the curve;
        ``not_determinable``: feature -> reason); ``groups``: list of ``{group, test,
        confining_pa, quantity, mean, sd, n, entries}``; ``envelope``: an
        :class:`~bpmpipe.lab.envelope.Envelope` as a dict, or a string saying why there
        is none (one envelope per group; with several groups, per group).
    """
    win = windows(data, tangent_window, closure_window)
    rows, groups = [], {}
    for s in data.specimens:
        values, derived = specimen_values(s, win)
        curve, reasons = curve_results(s, win)
        rows.append({"id": s.id, "group": s.group, "test": s.test,
                     "confining_pa": s.confining,
                     "values": {k: (v.mean, v.sd) for k, v in values.items()},
                     "derived": derived, "curve": curve, "not_determinable": reasons})
        n = s.replicates if s.replicates is not None else (1 if all(
            v.sd is None for v in values.values()) else None)
        for name, value in values.items():
            groups.setdefault(group_key(s), {}).setdefault(name, []).append((value, n))
    stats = []
    for (group, test, confining), quantities in groups.items():
        for name, entries in quantities.items():
            mean, sd, n = pooled(entries)
            stats.append({"group": group, "test": test, "confining_pa": confining,
                          "quantity": name, "mean": mean, "sd": sd, "n": n,
                          "entries": len(entries)})
    names = list(dict.fromkeys(g["group"] for g in stats))
    envelope = (_envelope(stats, names[0]) if len(names) == 1
                else {str(name): _envelope(stats, name) for name in names})
    return {"windows": win, "specimens": rows, "groups": stats, "envelope": envelope}


def _envelope(stats, group):
    stats = [g for g in stats if g["group"] == group]
    points = [(0.0, g["mean"]) for g in stats if g["test"] == "ucs" and g["quantity"] == "ucs"]
    points += [(g["confining_pa"], g["mean"]) for g in stats
               if g["test"] == "triaxial" and g["quantity"] == "sigma1"]
    if len({s3 for s3, _ in points}) < 2:
        return "needs peak strengths at two or more confining stresses (UCS counts as 0)"
    try:
        return fit_envelope([p[0] for p in points], [p[1] for p in points]).as_dict()
    except InputError as exc:
        return str(exc)
