"""Resolution convergence of a calibration (docs/specimens.md).

A set of micro-parameters calibrated at one resolution is a property of the model at
that resolution: a bonded-particle model's strength changes with the ball size
(Potyondy & Cundall 2004, section 4.3).  :func:`run_convergence` runs the campaign's
pick (``optimum.json``, on the campaign's physics, ``config/physics.yaml``) at several
resolutions on fresh seeds, a UCS test on a cylinder and a Brazilian test on a disc per
(resolution, seed), and reports per resolution the mean and its t interval of UCS, E, nu
and BTS, and each mean's relative change from the calibration resolution with a Welch
interval (delta method for a ratio of means: Welch 1947; the ratio's variance as in
Casella & Berger 2002, section 5.5.4).  The calibration *holds* at a resolution when
the interval of every response's change lies inside +-:data:`HOLD_BAND`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy import stats

from bpmpipe import params as parameters
from bpmpipe.campaign.optimize import read_optimum
from bpmpipe.errors import InputError

#: coverage of every interval reported
LEVEL = 0.95
#: the calibration holds at a resolution when each response's change from the
#: calibration resolution has its interval inside +-this (the issue's goal for UCS)
HOLD_BAND = 0.08
#: response -> (test, response variable, label, scale, unit)
RESPONSES = {
    "ucs": ("ucs", "ucs_pa", "UCS", 1e6, "MPa"),
    "young": ("ucs", "young_pa", "E", 1e9, "GPa"),
    "poisson": ("ucs", "poisson", "nu", 1.0, ""),
    "bts": ("bts", "bts_pa", "BTS", 1e6, "MPa"),
}


def mean_interval(values, level=LEVEL):
    """Mean, sample sd and the t interval (lower, upper) of the mean of ``values``."""
    x = np.asarray(values, float)
    mean = float(x.mean())
    if len(x) < 2:
        return mean, math.nan, (math.nan, math.nan)
    sd = float(x.std(ddof=1))
    half = float(stats.t.ppf(0.5 + 0.5 * level, len(x) - 1)) * sd / math.sqrt(len(x))
    return mean, sd, (mean - half, mean + half)


def relative_change(reference, other, level=LEVEL):
    """``mean(other) / mean(reference) - 1`` and its interval (lower, upper).

    The standard error of the ratio of two independent means by the delta method,
    se^2 = (s_o^2 / n_o + q^2 s_r^2 / n_r) / m_r^2 with q = m_o / m_r, and Welch's
    degrees of freedom for the two variance terms.
    """
    r, o = np.asarray(reference, float), np.asarray(other, float)
    m_r, m_o = float(r.mean()), float(o.mean())
    change = m_o / m_r - 1.0
    if len(r) < 2 or len(o) < 2:
        return change, (math.nan, math.nan)
    q = m_o / m_r
    term_o = o.var(ddof=1) / len(o) / m_r**2
    term_r = q**2 * r.var(ddof=1) / len(r) / m_r**2
    se = math.sqrt(term_o + term_r)
    if se == 0.0:
        return change, (change, change)
    df = (term_o + term_r) ** 2 / (term_o**2 / (len(o) - 1) + term_r**2 / (len(r) - 1))
    half = float(stats.t.ppf(0.5 + 0.5 * level, df)) * se
    return change, (change - half, change + half)


def summarize(runs, calibration_resolution, level=LEVEL):
    """Per resolution and response: n, mean, sd, interval and change from the
    calibration resolution (with interval); which resolutions the calibration holds at
    and a one-sentence statement.

    Parameters
    ----------
    runs : list of dict
        ``{"resolution", "seed", "ucs_pa", "young_pa", "poisson", "bts_pa"}`` each.
    calibration_resolution : float
        Must be one of the runs' resolutions.
    """
    resolutions = sorted({float(r["resolution"]) for r in runs})
    if calibration_resolution not in resolutions:
        raise InputError("--resolutions", ",".join(f"{v:g}" for v in resolutions),
                         f"must include the calibration resolution {calibration_resolution:g}")

    def values(resolution, key):
        return [r[key] for r in runs if float(r["resolution"]) == resolution
                and r.get(key) is not None and math.isfinite(r[key])]

    table = {}
    holds = []
    for resolution in resolutions:
        row = {}
        inside = True
        for name, (_, key, *_rest) in RESPONSES.items():
            x = values(resolution, key)
            mean, sd, interval = mean_interval(x, level) if x else (math.nan,) * 2 + (
                (math.nan, math.nan),)
            change, change_interval = relative_change(values(calibration_resolution, key),
                                                      x, level)
            row[name] = {"n": len(x), "mean": mean, "sd": sd, "interval": list(interval),
                         "change": change, "change_interval": list(change_interval)}
            inside = inside and abs(change_interval[0]) <= HOLD_BAND \
                and abs(change_interval[1]) <= HOLD_BAND
        table[f"{resolution:g}"] = row
        if inside:
            holds.append(resolution)
    finest = resolutions[-1]
    ucs = table[f"{finest:g}"]["ucs"]
    statement = (
        f"Calibrated at resolution {calibration_resolution:g}; it holds (every response's "
        f"change inside ±{HOLD_BAND:.0%} at {level:.0%}) at "
        f"{', '.join(f'{v:g}' for v in holds) or 'no resolution'}.  From "
        f"{calibration_resolution:g} to {finest:g} the UCS changes by {ucs['change']:+.1%} "
        f"({level:.0%} interval {ucs['change_interval'][0]:+.1%} to "
        f"{ucs['change_interval'][1]:+.1%}).")
    return {"calibration_resolution": calibration_resolution, "level": level,
            "hold_band": HOLD_BAND, "resolutions": resolutions, "table": table,
            "holds_at": holds, "statement": statement}


def convergence_path(layout):
    """Where ``bpmpipe convergence`` writes its result by default (and the report and
    the Snakemake target look for it): ``<campaign>/convergence/convergence.json``."""
    return str(Path(layout.root) / "convergence" / "convergence.json")


def campaign_seeds(layout):
    """Every packing seed the campaign used: the design's and the validation runs'."""
    import pandas as pd

    seeds = set()
    if Path(layout.design).exists():
        seeds.update(int(s) for s in pd.read_csv(layout.design)["seed"])
    folder = Path(layout.validation_run("0")).parent
    if folder.is_dir():
        for path in folder.glob("s*.nc"):
            match = re.fullmatch(r"s(\d+)\.nc", path.name)
            if match:
                seeds.add(int(match.group(1)))
    return seeds


def calibrated_parameters(layout):
    """The campaign's physics with the pick's factor values, as ``resolve`` overrides.

    Raises
    ------
    InputError
        The campaign has no pick (its targets were not reachable).
    """
    record = read_optimum(layout.optimum)
    if not record["reachable"]:
        raise InputError("--campaign", str(layout.root), "its targets were not reachable: "
                         "there are no calibrated parameters to check")
    base = parameters.load_config_sections(layout.physics)
    return base, [(name, float(v)) for name, v in record["pick"]["natural"].items()]


def run_convergence(layout, resolutions, seeds, first_seed=None,
                    progress: Callable[[str], None] | None = None):
    """Run the pick at every resolution on ``seeds`` fresh seeds (UCS and BTS each).

    Returns
    -------
    dict
        :func:`summarize`'s result with ``runs`` (one dict per resolution and seed) and
        ``seeds`` added.
    """
    from bpmpipe.lab.bts import run_bts
    from bpmpipe.lab.ucs import run_ucs
    from bpmpipe.specimen.genesis import make_specimen

    base, pick = calibrated_parameters(layout)
    calibration = float(parameters.resolve(base=base)["specimen.resolution"])
    if calibration not in resolutions:
        raise InputError("--resolutions", ",".join(f"{v:g}" for v in resolutions),
                         f"must include the calibration resolution {calibration:g}")
    if first_seed is None:
        first_seed = max(campaign_seeds(layout), default=0) + 1
    seed_list = list(range(first_seed, first_seed + seeds))
    say = progress or (lambda text: None)
    runs = []
    for resolution in resolutions:
        for seed in seed_list:
            row = {"resolution": resolution, "seed": seed}
            for shape, runner in (("cylinder", run_ucs), ("disc", run_bts)):
                p = parameters.resolve([*pick, ("specimen.resolution", resolution),
                                        ("specimen.seed", seed), ("specimen.shape", shape),
                                        ("test.progress_every", 0)], base=dict(base))
                r = runner(make_specimen(p), p).responses
                for test, key, *_rest in RESPONSES.values():
                    if (test == "ucs") == (shape == "cylinder"):
                        row[key] = float(r[key])
                row[f"{shape}_particles"] = int(r["particles"])
            runs.append(row)
            say(f"convergence: resolution {resolution:g} seed {seed}: UCS "
                f"{row['ucs_pa'] / 1e6:.1f} MPa, E {row['young_pa'] / 1e9:.1f} GPa, nu "
                f"{row['poisson']:.3f}, BTS {row['bts_pa'] / 1e6:.2f} MPa")
    return {**summarize(runs, calibration), "seeds": seed_list, "runs": runs}


def convergence_figure(result):
    """UCS, E, nu and BTS against resolution: each seed, the mean and its interval, and
    the calibration resolution marked (a matplotlib figure on the Agg canvas)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 3.4), dpi=110)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(RESPONSES))
    resolutions = result["resolutions"]
    for ax, (name, (_, key, label, scale, unit)) in zip(axes, RESPONSES.items(), strict=True):
        for run in result["runs"]:
            if run.get(key) is not None:
                ax.plot(run["resolution"], run[key] / scale, ".", color="0.6")
        rows = [result["table"][f"{r:g}"][name] for r in resolutions]
        means = np.array([row["mean"] for row in rows]) / scale
        low = means - np.array([row["interval"][0] for row in rows]) / scale
        high = np.array([row["interval"][1] for row in rows]) / scale - means
        ax.errorbar(resolutions, means, yerr=[low, high], fmt="o-", color="C0", capsize=3)
        ax.axvline(result["calibration_resolution"], color="C3", lw=0.8, ls=":")
        ax.set_xlabel("resolution (balls across the diameter)")
        ax.set_ylabel(f"{label} ({unit})" if unit else label)
    fig.suptitle(f"calibration at resolution {result['calibration_resolution']:g}: mean and "
                 f"{result['level']:.0%} interval per resolution", fontsize=10)
    fig.tight_layout()
    return fig


def plot_convergence(result, path):
    """Write :func:`convergence_figure` as a PNG, atomically."""
    from bpmpipe.data.atomic import atomic_path

    with atomic_path(path) as tmp:
        convergence_figure(result).savefig(tmp, format="png")
