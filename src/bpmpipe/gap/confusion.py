"""The confusion matrix of a benchmark: as text (rows the truth, columns the verdicts)
and as a figure."""

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from bpmpipe.data.atomic import atomic_path


def _axes(confusion):
    truths = sorted(confusion)
    verdicts = sorted({v for row in confusion.values() for v in row})
    counts = np.array([[confusion[t].get(v, 0) for v in verdicts] for t in truths])
    return truths, verdicts, counts


def confusion_text(confusion):
    """The matrix as aligned text: one row per true label, one column per verdict."""
    truths, verdicts, counts = _axes(confusion)
    first = max(len("truth \\ verdict"), *(len(t) for t in truths))
    widths = [max(len(v), 3) for v in verdicts]
    lines = ["truth \\ verdict".ljust(first) + "  "
             + "  ".join(v.rjust(w) for v, w in zip(verdicts, widths, strict=True))]
    for t, row in zip(truths, counts, strict=True):
        lines.append(t.ljust(first) + "  " + "  ".join(
            str(c).rjust(w) for c, w in zip(row, widths, strict=True)))
    return "\n".join(lines)


def plot_confusion(confusion, path):
    """Counts of each verdict per true label, the diagonal's matches outlined; written
    atomically to ``path`` (PNG)."""
    truths, verdicts, counts = _axes(confusion)
    fig = Figure(figsize=(2.5 + 0.75 * len(verdicts), 1.5 + 0.5 * len(truths)))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.imshow(counts, cmap="Blues", aspect="auto")
    for i, t in enumerate(truths):
        for j, v in enumerate(verdicts):
            if counts[i, j]:
                ax.text(j, i, str(counts[i, j]), ha="center", va="center",
                        color="white" if counts[i, j] > counts.max() / 2 else "black")
            if t == v or (t == "out-of-library" and v == "unexplained"):
                ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, lw=2,
                                           edgecolor="darkgreen"))
    ax.set_xticks(range(len(verdicts)), verdicts, rotation=40, ha="right")
    ax.set_yticks(range(len(truths)), truths)
    ax.set_xlabel("verdict of the diagnosis")
    ax.set_ylabel("withheld truth")
    ax.set_title("gap benchmark: the right verdict outlined")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
