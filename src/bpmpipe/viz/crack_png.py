"""PNG of the crack pattern: the broken bonds of a test, coloured by failure mode.

Each broken bond is drawn at its centre at the moment it broke (the break record),
tensile breaks red and shear breaks blue, over the grey outline of the particles.
A disc (Brazilian test) is seen along its axis, loaded by jaws left and right, and, on
the side, the distribution of tensile breaks across the loaded diameter against what a
pattern without preference would give; a cylinder is seen from two sides.
"""

import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from bpmpipe.data.atomic import atomic_path
from bpmpipe.dem.constants import BREAK_SHEAR, BREAK_TENSION
from bpmpipe.lab.bts import SPLIT_BAND, split_measures, uniform_band_fraction

COLOURS = {BREAK_TENSION: ("tab:red", "tension"), BREAK_SHEAR: ("tab:blue", "shear")}


def _scatter_breaks(ax, positions, modes, a, b):
    for mode, (colour, label) in COLOURS.items():
        sel = modes == mode
        ax.scatter(positions[sel, a] * 1e3, positions[sel, b] * 1e3, s=9, c=colour,
                   label=f"{label} ({int(sel.sum())})", linewidths=0, zorder=3)


def _particles(ax, pos, radius, a, b, held):
    size = (radius / radius.max()) * 6.0
    ax.scatter(pos[~held, a] * 1e3, pos[~held, b] * 1e3, s=size[~held], c="0.85",
               linewidths=0, zorder=1)
    if held.any():
        ax.scatter(pos[held, a] * 1e3, pos[held, b] * 1e3, s=size[held] * 2.0, c="k",
                   linewidths=0, zorder=2, label="moved with a jaw")


def crack_figure(breaks, pos, radius, shape, title="", held=None):
    """The crack-pattern figure of a test.

    Parameters
    ----------
    breaks : dict
        :meth:`bpmpipe.dem.model.BreakLog.arrays` (``position`` and ``mode`` are used).
    pos, radius : ndarray
        Particle centres (n, 3) and radii at the end of the test, for the outline.
    shape : {"disc", "cylinder"}
        A disc is drawn as loaded along x (the Brazilian test).
    title : str
    held : ndarray of bool, optional
        Balls moved with the jaws of the Brazilian test, drawn black.
    """
    held = np.zeros(len(radius), bool) if held is None else np.asarray(held, bool)
    where = np.asarray(breaks["position"], float).reshape(-1, 3)
    modes = np.asarray(breaks["mode"])
    centre = pos.mean(axis=0)
    if shape == "disc":
        fig = Figure(figsize=(9.0, 4.5), dpi=120)
        face, side = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
        _particles(face, pos, radius, 0, 1, held)
        _scatter_breaks(face, where, modes, 0, 1)
        half = float((np.hypot(pos[:, 0] - centre[0], pos[:, 1] - centre[1]) + radius).max())
        face.axhline(centre[1] * 1e3, color="k", lw=0.6, ls=":")
        face.set_xlabel("x (mm), loaded by jaws at both ends")
        face.set_ylabel("y (mm)")
        face.set_aspect("equal")
        face.legend(loc="upper right", fontsize=7)
        tensile = where[modes == BREAK_TENSION]
        offset = np.abs(tensile[:, 1] - centre[1]) / half
        side.hist(offset, bins=np.linspace(0.0, 1.0, 11), density=True, color="tab:red",
                  alpha=0.7, label="tensile breaks")
        # density of |y|/R for points spread uniformly over a disc: (4/pi) sqrt(1 - u^2)
        u = np.linspace(0.0, 1.0, 101)
        side.plot(u, 4.0 / math.pi * np.sqrt(1.0 - u * u), color="k", lw=1,
                  label="uniform over the disc")
        near, coverage = split_measures(tensile, centre, half)
        side.set_title(f"{near:.0%} within {SPLIT_BAND:g} R of the loaded diameter "
                       f"(uniform: {uniform_band_fraction():.0%}),\nreaching "
                       f"{coverage:.0%} of its length", fontsize=9)
        side.set_xlabel("|y| / R (distance from the loaded diameter)")
        side.set_ylabel("probability density")
        side.legend(fontsize=7)
    else:
        fig = Figure(figsize=(7.0, 6.0), dpi=120)
        for k, (a, label) in enumerate(((0, "x"), (1, "y"))):
            ax = fig.add_subplot(1, 2, k + 1)
            _particles(ax, pos, radius, a, 2, held)
            _scatter_breaks(ax, where, modes, a, 2)
            ax.set_xlabel(f"{label} (mm)")
            ax.set_ylabel("z (mm), load direction")
            ax.set_aspect("equal")
            if k == 0:
                ax.legend(loc="upper right", fontsize=7)
    FigureCanvasAgg(fig)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def plot_crack_pattern(path, breaks, pos, radius, shape, title="", held=None):
    """Write the crack-pattern PNG of a test to ``path`` (atomically); the arguments
    after ``path`` are those of :func:`crack_figure`."""
    fig = crack_figure(breaks, pos, radius, shape, title, held)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
