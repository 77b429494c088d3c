"""Lab-vs-model overlays of the gap diagnosis: per compression test type (UCS, each
triaxial confining stress), the lab specimens' curves beside the calibrated model's
fresh-packing runs, normalised (stress / peak against strain / strain at peak) and as
tangent-modulus profiles (tangent / E_50 against stress / peak).

The curves, their features and their tangent profiles are those of ``bpmpipe lab
plot`` (:func:`bpmpipe.lab.labplot.curves_of`: one reading of a lab curve and of a run
file, the tangent profile of :func:`bpmpipe.lab.shape.tangent_profile`), so the
overlay shows exactly what the features compared in the gap map were read from.
"""

from dataclasses import replace

from bpmpipe.data.runfile import read_run
from bpmpipe.gap.labtable import virtual_test
from bpmpipe.lab.labplot import curves_of

#: the tests whose curves are overlaid (a Brazilian test has no compression curve)
CURVE_TESTS = ("ucs", "triaxial")


def lab_curves(data, lab_path):
    """The lab data set's compression curves by test label (``ucs``,
    ``triaxial_10MPa``), in the order the specimens appear.

    Parameters
    ----------
    data : bpmpipe.lab.labdata.LabData
        The data set read from ``lab_path`` (its specimens' tests and confining
        stresses label the curves).
    lab_path : str or Path
    """
    label_of = {s.id: virtual_test(s).label for s in data.specimens}
    by_test = {}
    for curve in curves_of(lab_path):
        by_test.setdefault(label_of[curve.label], []).append(curve)
    return by_test


def model_curves(store, params, tests, seeds):
    """The model's run files of ``tests`` at ``params`` on ``seeds`` (the runs of the
    diagnosis' :class:`~bpmpipe.effects.runs.RunStore`), read as curves by test label;
    a run that became unphysical has no curve and is left out."""
    by_test = {}
    for test in tests:
        if test.kind not in CURVE_TESTS:
            continue
        for seed in seeds:
            path = store.run_path(test, {**params, "specimen.seed": seed})
            if not path.exists() or read_run(path).attrs.get("status", "done") != "done":
                continue
            for curve in curves_of(path):
                by_test.setdefault(test.label, []).append(
                    replace(curve, label=f"model, packing {seed}", source="model"))
    return by_test


def write_overlays(lab, model, out):
    """Draw one overlay figure per test label that has lab or model curves,
    ``out/overlay_<label>.png``.

    Parameters
    ----------
    lab, model : dict
        Test label -> curves (:func:`lab_curves`, :func:`model_curves`).
    out : Path

    Returns
    -------
    list of dict
        Per test label: ``test``, ``file`` (None when not drawn), ``lab_curves``,
        ``model_curves`` and, when not drawn, ``reason``.
    """
    from bpmpipe.gap.plots import plot_overlay

    entries = []
    for label in dict.fromkeys([*model, *lab]):
        ours, theirs = lab.get(label, []), model.get(label, [])
        entry = {"test": label, "file": None, "lab_curves": len(ours),
                 "model_curves": len(theirs)}
        if not ours:
            entry["reason"] = "the lab data hold no curve of this test: nothing to overlay"
        elif not theirs:
            entry["reason"] = "no run of the model on this test gave a curve"
        else:
            entry["file"] = f"overlay_{label}.png"
            plot_overlay(ours, theirs, label, out / entry["file"])
        entries.append(entry)
    return entries
