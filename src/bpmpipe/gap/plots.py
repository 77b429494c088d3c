"""The figures of the gap diagnosis: the gap map (features by curve stage, coloured by the
standardized discrepancy, significant ones marked), the lab-vs-model overlays
(normalised curves and tangent-modulus profiles) and the signature map (every effect's
change in units of the diagnosis' noise); PNG, written atomically."""

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from bpmpipe.data.atomic import atomic_path
from bpmpipe.gap.thresholds import Z_SATURATION
from bpmpipe.gap.where import STAGES


def plot_gap_map(gap_map, path):
    """Heat map of z (features down, curve stages across), ``*`` on the features whose
    Holm-adjusted p is below alpha, and the features that could not be tested listed
    under it.

    Parameters
    ----------
    gap_map : bpmpipe.gap.where.GapMap
    path : str or Path

    Returns
    -------
    path
    """
    rows = sorted(gap_map.rows, key=lambda r: (STAGES.index(r["stage"]), r["feature"]))
    stages = [s for s in STAGES if any(r["stage"] == s for r in rows)] or list(STAGES)
    grid = np.full((max(len(rows), 1), len(stages)), np.nan)
    for i, r in enumerate(rows):
        grid[i, stages.index(r["stage"])] = r["z"]
    height = 1.6 + 0.28 * max(len(rows), 1) + 0.16 * len(gap_map.cannot_conclude)
    fig = Figure(figsize=(7.0, height), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    image = ax.imshow(grid, cmap="RdBu_r", vmin=-Z_SATURATION, vmax=Z_SATURATION,
                      aspect="auto")
    for i, r in enumerate(rows):
        mark = "*" if r["significant"] else ""
        ax.text(stages.index(r["stage"]), i, f"{r['z']:.1f}{mark}", ha="center",
                va="center", fontsize=7)
    ax.set_xticks(range(len(stages)), stages, fontsize=8)
    ax.set_yticks(range(len(rows)), [r["feature"] for r in rows], fontsize=7)
    ax.set_title(f"gap map: z = (lab - model) / sd, * = significant ({gap_map.correction}, "
                 f"alpha {gap_map.alpha:g})", fontsize=8)
    fig.colorbar(image, ax=ax, label="standardized discrepancy z")
    if gap_map.cannot_conclude:
        text = "cannot conclude: " + "; ".join(f"{c['feature']} ({c['reason']})"
                                               for c in gap_map.cannot_conclude)
        fig.text(0.01, 0.005, text, fontsize=6, wrap=True, va="bottom")
    fig.tight_layout(rect=(0, 0.04 if gap_map.cannot_conclude else 0, 1, 1))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return path


def plot_signature_map(signatures, noise, features, path):
    """Heat map of every signature's change at each of its levels (columns) over
    ``features`` (rows), in units of the diagnosis' noise (``noise``: feature -> sd of
    a lab-minus-model difference), so that a cell beyond about 2 is a change a lab
    would see; blank where a signature does not determine the feature.

    Parameters
    ----------
    signatures : list of Signature
    noise : dict
    features : sequence of str
    path : str or Path

    Returns
    -------
    path
    """
    columns = [(s, k) for s in signatures for k in range(len(s.levels))]
    grid = np.full((len(features), len(columns)), np.nan)
    for j, (sig, k) in enumerate(columns):
        for i, name in enumerate(features):
            if name in sig.features and noise.get(name, 0.0) > 0:
                grid[i, j] = sig.change[k, sig.features.index(name)] / noise[name]
    fig = Figure(figsize=(1.6 + 0.55 * len(columns), 1.4 + 0.22 * len(features)), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    image = ax.imshow(np.clip(grid, -Z_SATURATION, Z_SATURATION), cmap="RdBu_r",
                      vmin=-Z_SATURATION, vmax=Z_SATURATION, aspect="auto")
    ax.set_xticks(range(len(columns)),
                  [f"{s.effect} {s.levels[k]:g}" for s, k in columns], rotation=60,
                  ha="right", fontsize=7)
    ax.set_yticks(range(len(features)), list(features), fontsize=6)
    ax.set_title("signatures: change / diagnosis noise (saturates at "
                 f"+-{Z_SATURATION:g})", fontsize=8)
    fig.colorbar(image, ax=ax, label="change in units of the noise")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return path


#: colours of the overlays: the lab's specimens and the model's packings
LAB_COLOUR, MODEL_COLOUR = "black", "tab:orange"


def _finite(*values):
    """True when every normalising value is finite and not zero."""
    return all(np.isfinite(v) and v != 0.0 for v in values)


def plot_overlay(lab, model, title, path):
    """Lab against model on one test: left, the curves normalised (stress / peak
    against strain / strain at peak, each curve by its own peak); right, the tangent-
    modulus profiles (tangent modulus / E_50, E_50 the ISRM 40-60 % tangent, against
    stress / peak).  Lab specimens in black, the model's packings in orange.

    Parameters
    ----------
    lab, model : sequence of bpmpipe.lab.labplot.PlotCurve
    title : str
        The test (``ucs``, ``triaxial_10MPa``).
    path : str or Path

    Returns
    -------
    path
    """
    fig = Figure(figsize=(10.0, 4.2), dpi=120)
    FigureCanvasAgg(fig)
    curves_ax, profile_ax = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for curves, colour, who in ((lab, LAB_COLOUR, "lab specimen"),
                                (model, MODEL_COLOUR, "model packing")):
        for k, c in enumerate(curves):
            label = f"{who}s ({len(curves)})" if k == 0 else None
            first, last = c.span
            peak = c.features["peak_pa"].value
            at_peak = c.features["strain_at_peak"].value
            if _finite(peak, at_peak):
                curves_ax.plot(c.strain[first: last + 1] / at_peak,
                               c.stress[first: last + 1] / peak, color=colour, lw=0.8,
                               alpha=0.8, label=label)
            e50 = c.features["tangent_at_50_pa"].value
            if _finite(e50):
                profile_ax.plot(c.profile.levels, c.profile.tangent / e50, color=colour,
                                lw=0.8, alpha=0.8, label=label)
    curves_ax.plot([0.0, 1.0], [0.0, 1.0], color="0.6", lw=0.6, ls=":",
                   label="linear from zero")
    curves_ax.set_xlabel("axial strain / strain at peak")
    curves_ax.set_ylabel("stress / peak (deviator for a triaxial test)")
    curves_ax.set_xlim(left=0.0)
    curves_ax.set_ylim(bottom=0.0)
    curves_ax.set_title(f"{title}: normalised stress-strain curves", fontsize=9)
    curves_ax.legend(fontsize=7, loc="lower right")
    profile_ax.axhline(1.0, color="0.6", lw=0.6, ls=":")
    profile_ax.set_xlim(0.0, 1.0)
    profile_ax.set_ylim(bottom=0.0)
    profile_ax.set_xlabel("stress / peak")
    profile_ax.set_ylabel("tangent modulus / E_50 (40-60 % tangent)")
    profile_ax.set_title(f"{title}: tangent-modulus profiles", fontsize=9)
    profile_ax.legend(fontsize=7, loc="lower center")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return path
