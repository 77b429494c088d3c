"""What ``bpmpipe lab plot`` draws: the compression curves of lab data sets and of
virtual tests' run files, each with its seating point, cut tail and features, an
overlay normalised by peak stress and strain at peak, and the tangent-modulus
profiles side by side per source (drawn by :mod:`bpmpipe.viz.curve_plots`)."""

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bpmpipe.errors import FileInputError
from bpmpipe.lab.features import curve_assessment
from bpmpipe.lab.labsummary import windows as feature_windows
from bpmpipe.lab.shape import fine_levels, tangent_profile


@dataclass
class PlotCurve:
    """One curve to draw: the whole record (SI, strain from the seating point), the
    rows the features use, the features and the tangent profile."""

    label: str
    source: str
    strain: np.ndarray
    stress: np.ndarray
    lateral: np.ndarray | None
    span: tuple
    features: dict
    profile: object


def _full_compression(specimen):
    c = specimen.curve.columns
    g = specimen.geometry
    stress = c["axial_stress"] if "axial_stress" in c else \
        c["axial_load"] / (math.pi * 0.25 * g["diameter"] ** 2)
    strain = c["axial_strain"] if "axial_strain" in c else c["axial_displacement"] / g["height"]
    first = specimen.curve.span[0] if specimen.curve.span else 0
    strain = strain - strain[first]
    lateral = c.get("lateral_strain")
    if lateral is not None:
        lateral = lateral - lateral[first]
    return strain, stress - (specimen.confining or 0.0), lateral


def _make(label, source, strain, stress, lateral, span, win):
    first, last = span
    used = slice(first, last + 1)
    lat = None if lateral is None else lateral[used]
    features = curve_assessment(strain[used], stress[used], lat, **win)
    peak = first + int(np.argmax(stress[used]))
    profile = tangent_profile(strain[first: peak + 1], stress[first: peak + 1], fine_levels(),
                              win["window"])
    return PlotCurve(label, source, strain, stress, lateral, span, features, profile)


def curves_of(path, tangent_window=None, closure_window=None):
    """The :class:`PlotCurve` of every compression curve in a data set (.yaml) or a
    run file (.nc) of a UCS or triaxial test."""
    path = Path(path)
    if path.suffix == ".nc":
        from bpmpipe.data.runfile import read_run

        ds = read_run(path)
        test = ds.attrs.get("test")
        if test not in ("ucs", "triaxial"):
            raise FileInputError("run file", path, f"a {test} test has no compression curve")
        stress_name = "curve_deviator_stress" if test == "triaxial" else "curve_axial_stress"
        strain = ds["curve_axial_strain"].to_numpy()
        win = feature_windows(None, tangent_window, closure_window)
        return [_make(f"{path.stem} (virtual {test})", path.stem, strain - strain[0],
                      ds[stress_name].to_numpy(), ds["curve_lateral_strain"].to_numpy(),
                      (0, len(strain) - 1), win)]
    from bpmpipe.lab.labdata import read_labdata

    data = read_labdata(path)
    win = feature_windows(data, tangent_window, closure_window)
    out = []
    for s in data.specimens:
        if s.curve is None or s.test == "bts":
            continue
        strain, stress, lateral = _full_compression(s)
        span = s.curve.span or (0, s.curve.rows - 1)
        out.append(_make(s.id, path.stem, strain, stress, lateral, span, win))
    return out


def plot_sources(paths, out_dir, tangent_window=None, closure_window=None):
    """Draw every curve of ``paths`` into ``out_dir``; returns the files written:
    ``curve_{label}.png`` each, ``overlay.png`` and ``tangent_profiles.png``."""
    from bpmpipe.viz.curve_plots import plot_lab_curve, plot_overlay, plot_tangent_profiles

    curves = [c for p in paths for c in curves_of(p, tangent_window, closure_window)]
    if not curves:
        raise FileInputError("lab plot", ", ".join(map(str, paths)),
                             "no UCS or triaxial curve to plot")
    out = Path(out_dir)
    written = []
    for c in curves:
        stem = re.sub(r"[^A-Za-z0-9._-]+", "_", c.label)
        written.append(plot_lab_curve(c, out / f"curve_{stem}.png"))
    written.append(plot_overlay(curves, out / "overlay.png"))
    written.append(plot_tangent_profiles(curves, out / "tangent_profiles.png"))
    return written
