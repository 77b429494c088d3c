"""Curves of the Brazilian and triaxial tests, the failure envelope, and lab and model
compression curves with their features (PNG, atomic)."""

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from bpmpipe.data.atomic import atomic_path


def _figure(size=(7.0, 4.5)):
    fig = Figure(figsize=size, dpi=120)
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path):
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return path


def _breaks(ax, x, curves):
    twin = ax.twinx()
    twin.plot(x, curves["breaks_tension"], color="C3", lw=0.8, ls="--", label="tensile breaks")
    twin.plot(x, curves["breaks_shear"], color="C2", lw=0.8, ls="--", label="shear breaks")
    twin.set_ylabel("cumulative bond breaks")
    lines, labels = ax.get_legend_handles_labels()
    more, more_labels = twin.get_legend_handles_labels()
    ax.legend(lines + more, labels + more_labels, loc="upper left", fontsize=8)


def plot_bts_curve(curves, responses, path):
    """Load against diametral strain, with the cumulative breaks."""
    fig = _figure()
    ax = fig.add_subplot(1, 1, 1)
    x = curves["diametral_strain"] * 1e3
    ax.plot(x, curves["load"] / 1e3, color="C0", label="jaw load")
    ax.set_xlabel("diametral strain (1e-3)")
    ax.set_ylabel("load (kN)")
    ax.set_title(f"Brazilian test: sigma_t = 2F/(pi D t) = {responses['bts_pa'] / 1e6:.2f} MPa "
                 f"(F = {responses['peak_load_n'] / 1e3:.3f} kN)")
    _breaks(ax, x, curves)
    _save(fig, path)


def plot_triaxial_curve(curves, responses, path):
    """Deviator against axial, lateral and volumetric strain, and the measured sigma_3."""
    fig = _figure((7.0, 6.5))
    ax = fig.add_subplot(2, 1, 1)
    q = curves["deviator_stress"] / 1e6
    for name, colour in (("axial_strain", "C0"), ("lateral_strain", "C1"),
                         ("volumetric_strain", "C4")):
        ax.plot(curves[name] * 1e3, q, color=colour, label=name.replace("_", " "))
    for key, style in (("sigma_ci_pa", ":"), ("sigma_cd_pa", "--")):
        value = responses.get(key, np.nan)
        if value == value:
            ax.axhline((value - responses["confining_pa"]) / 1e6, color="0.5", lw=0.8,
                       ls=style, label=key[:-3].replace("_", " "))
    ax.set_xlabel("strain (1e-3, compression positive)")
    ax.set_ylabel("deviator sigma_1 - sigma_3 (MPa)")
    ax.set_title(f"triaxial at sigma_3 = {responses['confining_pa'] / 1e6:.3g} MPa: peak sigma_1 "
                 f"{responses['sigma1_peak_pa'] / 1e6:.1f} MPa, E "
                 f"{responses['young_pa'] / 1e9:.1f} GPa, nu {responses['poisson']:.3f}",
                 fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    low = fig.add_subplot(2, 1, 2)
    low.plot(curves["axial_strain"] * 1e3, curves["confining_stress"] / 1e6, color="C2")
    low.axhline(responses["confining_pa"] / 1e6, color="k", lw=0.8)
    low.set_xlabel("axial strain (1e-3)")
    low.set_ylabel("measured sigma_3 (MPa)")
    low.set_title(f"servo: largest departure {responses['confining_max_error']:.2%}",
                  fontsize=9)
    _save(fig, path)


def plot_envelope(sigma3, sigma1, envelope, path):
    """Peak strengths with the fitted Mohr-Coulomb line and Hoek-Brown curve."""
    fig = _figure((6.0, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    s3 = np.asarray(sigma3, float)
    ax.plot(s3 / 1e6, np.asarray(sigma1) / 1e6, "ko", label="peak strengths")
    x = np.linspace(0.0, 1.1 * s3.max(), 100)
    ax.plot(x / 1e6, (envelope.ucs_mc_pa + envelope.passive_ratio * x) / 1e6, color="C0",
            label=f"Mohr-Coulomb c {envelope.cohesion_pa / 1e6:.1f} MPa, phi "
                  f"{envelope.friction_angle_deg:.1f} deg")
    hb = x + envelope.hb_ucs_pa * np.sqrt(envelope.hb_mi * x / envelope.hb_ucs_pa + 1.0)
    ax.plot(x / 1e6, hb / 1e6, color="C1", ls="--",
            label=f"Hoek-Brown sigma_ci {envelope.hb_ucs_pa / 1e6:.1f} MPa, m_i "
                  f"{envelope.hb_mi:.1f}")
    ax.set_xlabel("sigma_3 (MPa)")
    ax.set_ylabel("peak sigma_1 (MPa)")
    ax.legend(fontsize=8)
    _save(fig, path)


#: features written in the box of a curve plot: name -> (label, scale, unit)
BOX_FEATURES = {"peak_pa": ("peak", 1e6, "MPa"), "young_pa": ("E", 1e9, "GPa"),
                "toe_fraction": ("toe / strain at peak", 1.0, ""),
                "secant_over_tangent": ("E_sec50 / E_50", 1.0, ""),
                "initial_over_tangent": ("E_t(10 %) / E_50", 1.0, ""),
                "stress_at_max_tangent": ("largest tangent at s =", 1.0, ""),
                "rounding": ("E_t(95 %) / max", 1.0, ""),
                "sigma_cc_pa": ("sigma_cc", 1e6, "MPa"), "sigma_ci_pa": ("sigma_ci", 1e6, "MPa"),
                "sigma_cd_pa": ("sigma_cd", 1e6, "MPa"),
                "post_peak_modulus_pa": ("M", 1e9, "GPa")}


def _box_text(features):
    lines = []
    for name, (label, scale, unit) in BOX_FEATURES.items():
        d = features.get(name)
        if d is None:
            continue
        lines.append(f"{label} {d.value / scale:.3g} {unit}".rstrip() if d.reason is None
                     else f"{label}: n/d")
    return "\n".join(lines)


def plot_lab_curve(curve, path):
    """A compression curve (:class:`bpmpipe.lab.labplot.PlotCurve`): the whole record
    with the rows cut before the seating point and after the tail in grey, the toe line
    (the 40-60 % line extended to zero stress) and the thresholds; beside it, the
    tangent-modulus profile."""
    fig = _figure((10.0, 4.5))
    ax = fig.add_subplot(1, 2, 1)
    first, last = curve.span
    eps, sig = curve.strain * 1e3, curve.stress / 1e6
    ax.plot(eps, sig, color="0.75", lw=0.8, label="cut (before seating, tail)")
    used = slice(first, last + 1)
    ax.plot(eps[used], sig[used], color="C0", lw=1.0, label="axial strain")
    if curve.lateral is not None:
        ax.plot(curve.lateral[used] * 1e3, sig[used], color="C1", lw=0.8,
                label="lateral strain")
    ax.plot([eps[first]], [sig[first]], "k^", label=f"seating point (row {first})")
    if last < len(eps) - 1:
        ax.plot([eps[last]], [sig[last]], "kv", label=f"tail cut (after row {last})")
    f = curve.features
    e50, toe = f["tangent_at_50_pa"].value, f["toe_fraction"]
    if toe.reason is None and e50 == e50:
        intercept = toe.value * f["strain_at_peak"].value
        top = f["peak_pa"].value
        ax.plot([intercept * 1e3, (intercept + top / e50) * 1e3], [0.0, top / 1e6], color="C2",
                lw=0.8, ls="--", label="40-60 % line to zero stress (toe)")
    for key, style in (("sigma_cc_pa", ":"), ("sigma_ci_pa", "-."), ("sigma_cd_pa", "--")):
        d = f.get(key)
        if d is not None and d.reason is None:
            ax.axhline(d.value / 1e6, color="0.4", lw=0.7, ls=style, label=key[:-3])
    ax.set_xlabel("strain (1e-3, compression positive, from the seating point)")
    ax.set_ylabel("axial stress (MPa)")
    ax.set_title(curve.label, fontsize=9)
    ax.legend(fontsize=6, loc="lower right")
    ax.text(0.02, 0.98, _box_text(f), transform=ax.transAxes, va="top", fontsize=6,
            family="monospace", bbox={"facecolor": "white", "alpha": 0.8, "lw": 0.3})
    right = fig.add_subplot(1, 2, 2)
    _profile_axes(right, [curve])
    _save(fig, path)
    return path


def _profile_axes(ax, curves):
    from bpmpipe.lab.shape import PROFILE_LEVELS

    for k, c in enumerate(curves):
        p = c.profile
        ref = c.features["tangent_at_50_pa"].value
        ax.plot(p.levels, p.tangent / ref, color=f"C{k % 10}", lw=1.0, label=c.label)
        # the fixed levels of the comparable profile (tangent_profile_10 ... _90)
        fixed = [c.features[f"tangent_profile_{round(100 * s):02d}"].value
                 for s in PROFILE_LEVELS]
        ax.plot(PROFILE_LEVELS, fixed, "o", color=f"C{k % 10}", ms=3)
    ax.axhline(1.0, color="0.6", lw=0.6, ls=":")
    ax.set_xlim(0.0, 1.0)
    ax.set_xlabel("stress / peak")
    ax.set_ylabel("tangent modulus / E_50 (40-60 % line)")
    ax.legend(fontsize=6, loc="lower center")


def plot_overlay(curves, path):
    """Every curve's pre-failure record normalised: stress / peak against strain /
    strain at peak (over the rows the features use)."""
    fig = _figure((6.0, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    for k, c in enumerate(curves):
        first, last = c.span
        peak = c.features["peak_pa"].value
        at_peak = c.features["strain_at_peak"].value
        ax.plot(c.strain[first: last + 1] / at_peak, c.stress[first: last + 1] / peak,
                color=f"C{k % 10}", lw=0.8, label=c.label)
    ax.plot([0.0, 1.0], [0.0, 1.0], color="0.6", lw=0.6, ls=":", label="linear from zero")
    ax.set_xlabel("axial strain / strain at peak")
    ax.set_ylabel("axial stress / peak")
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=6, loc="lower right")
    _save(fig, path)
    return path


def plot_tangent_profiles(curves, path):
    """The tangent-modulus profiles, one panel per source (data set or run file) side by
    side on the same axes limits."""
    sources = list(dict.fromkeys(c.source for c in curves))
    fig = _figure((4.2 * len(sources), 4.0))
    axes = [fig.add_subplot(1, len(sources), k + 1) for k in range(len(sources))]
    for ax, source in zip(axes, sources, strict=True):
        _profile_axes(ax, [c for c in curves if c.source == source])
        ax.set_title(source, fontsize=9)
    top = max(ax.get_ylim()[1] for ax in axes)
    for ax in axes:
        ax.set_ylim(0.0, top)
    _save(fig, path)
    return path
