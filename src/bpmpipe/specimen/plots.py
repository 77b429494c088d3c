"""Pictures of specimen profiles (matplotlib, Agg canvas, written atomically): the
coordination, mean contact overlap and porosity of :func:`bpmpipe.specimen.check.profiles`
along the axis and along the radius, for one or several specimens."""

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from bpmpipe.data.atomic import atomic_path
from bpmpipe.specimen.check import COORDINATION_TOLERANCE, END_QUARTER_GOAL, OVERLAP_TOLERANCE


def _centres(edges):
    return 0.5 * (edges[:-1] + edges[1:])


def profile_figure(profile_list, labels, title=""):
    """A figure of several specimens' profiles: four panels (coordination, overlap and
    porosity against height, coordination and porosity against radius), each value
    relative to its interior where that is what the verdict compares (shaded: the
    verdict's tolerance)."""
    fig = Figure(figsize=(11.0, 4.2), dpi=110)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 4)
    for k, (prof, label) in enumerate(zip(profile_list, labels, strict=True)):
        colour = f"C{k % 10}"
        height = prof["z_edges"][-1]
        z = _centres(prof["z_edges"]) / height
        axes[0].plot(prof["coordination_z"] / prof["coordination"], z, "o-", ms=3,
                     color=colour, label=label)
        axes[1].plot(prof["overlap_z"] / prof["overlap"], z, "o-", ms=3, color=colour)
        axes[2].plot(prof["porosity_z"], z, "o-", ms=3, color=colour)
        rho = _centres(prof["rho_edges"]) / prof["rho_edges"][-1]
        axes[3].plot(rho, prof["coordination_rho"] / prof["coordination"], "o-", ms=3,
                     color=colour)
    for ax, tolerance in zip(axes[:2], (COORDINATION_TOLERANCE, OVERLAP_TOLERANCE),
                             strict=True):
        ax.axvspan(1.0 - tolerance, 1.0 + tolerance, color="0.9")
        ax.axvline(1.0, color="0.5", lw=0.8)
    axes[0].set_xlabel("coordination / interior")
    axes[1].set_xlabel("mean contact overlap / interior")
    axes[2].set_xlabel("porosity")
    for ax in axes[:3]:
        ax.set_ylabel("height / specimen height")
        ax.set_ylim(0.0, 1.0)
    axes[3].set_xlabel("radius / specimen radius")
    axes[3].set_ylabel("coordination / interior")
    axes[3].axhline(1.0, color="0.5", lw=0.8)
    axes[0].legend(fontsize=7, loc="center left")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def plot_profiles(path, profile_list, labels, title=""):
    """Write :func:`profile_figure` as a PNG, atomically."""
    fig = profile_figure(profile_list, labels, title)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")


def endbench_figure(row_sets, labels):
    """UCS per packing seed and where the pre-peak breaks lie, for several endbench runs
    (lists of :mod:`bpmpipe.bench_ends` lines): left, each seed's UCS against
    its seed, one series per run and resolution; right, each seed's fractions of
    pre-peak breaks in the bottom and top quarters, with the goal's box (both at most
    :data:`bpmpipe.specimen.check.END_QUARTER_GOAL`)."""
    fig = Figure(figsize=(10.0, 4.2), dpi=110)
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2)
    markers = "osD^v"
    k = 0
    for rows, label in zip(row_sets, labels, strict=True):
        for res in sorted({float(r["resolution"]) for r in rows}):
            mine = [r for r in rows if float(r["resolution"]) == res]
            tag = f"{label}, resolution {res:g}"
            colour, marker = f"C{k % 10}", markers[k % len(markers)]
            left.plot([r["seed"] for r in mine], [r["ucs_pa"] / 1e6 for r in mine],
                      marker, color=colour, label=tag)
            right.plot([r["bottom_quarter"] for r in mine], [r["top_quarter"] for r in mine],
                       marker, color=colour, label=tag)
            k += 1
    left.set_xlabel("packing seed")
    left.set_ylabel("UCS (MPa)")
    left.legend(fontsize=7)
    right.add_patch(Rectangle((0.0, 0.0), END_QUARTER_GOAL, END_QUARTER_GOAL, color="0.9",
                              zorder=0))
    right.axvline(0.25, color="0.6", lw=0.8)
    right.axhline(0.25, color="0.6", lw=0.8)
    right.set_xlim(0.0, 1.0)
    right.set_ylim(0.0, 1.0)
    right.set_xlabel("pre-peak breaks in the bottom quarter")
    right.set_ylabel("pre-peak breaks in the top quarter")
    right.set_title(f"shaded: both at most {END_QUARTER_GOAL:.0%}; lines: uniform", fontsize=8)
    fig.tight_layout()
    return fig


def plot_endbench(path, row_sets, labels):
    """Write :func:`endbench_figure` as a PNG, atomically."""
    fig = endbench_figure(row_sets, labels)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
