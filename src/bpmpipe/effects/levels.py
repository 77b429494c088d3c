"""The physical effects' intended signatures, level by level, on paired seeds: the
figures of docs/effects.md.

For each packing seed one specimen is made and every effect at every level runs a UCS
test on it (so the packing scatter cancels in the change from eta = 0).  Per run it
records the features the effects aim at: the toe fraction and initial over tangent
(flaws), sigma_ci / UCS and the first-break stress / peak (heterogeneity), UCS and
where the pre-peak breaks lie along the axis (platen friction)::

    python -m bpmpipe.effects.levels --optimum results/lac_du_bonnet/optimum.json \\
        --resolution 8 --seeds 1-5 --out docs/figures/effects_levels.json \\
        --plot docs/img/effects_levels.png

This is a measurement of the mechanisms at fixed base factors; the signature runs
(:mod:`bpmpipe.effects.signature`) re-tune the base factors to the calibration targets.
"""

import argparse
import json
import math
from pathlib import Path

import numpy as np

from bpmpipe import params as parameters
from bpmpipe.data.atomic import write_text_atomic
from bpmpipe.data.jsonable import plain
from bpmpipe.data.provenance import provenance
from bpmpipe.effects.registry import effect
from bpmpipe.lab.features import break_onset
from bpmpipe.specimen.check import end_quarter_break_fractions

#: the levels measured by default, per physical effect
LEVELS = {"flaws": (0.15, 0.3, 0.45), "heterogeneity": (0.3, 0.6),
          "platen_friction": (0.25, 0.5)}
#: record every this many steps: a soft (flawed) curve needs the samples for the
#: tangent at 10 % of its peak to be determinable; it does not change the physics
SAMPLE_EVERY = 4
#: the recorded quantities, in table order
QUANTITIES = ("ucs_pa", "young_pa", "toe_fraction", "initial_over_tangent",
              "sigma_ci_over_ucs", "first_break_over_peak", "pre_peak_breaks",
              "end_quarter_max", "middle_half")


def run_features(result, specimen):
    """The recorded quantities of one UCS result (NaN where not determinable)."""
    c, r = result.curves, result.responses
    peak = int(np.argmax(c["axial_stress"]))
    breaks = c["breaks_tension"] + c["breaks_shear"]
    log = result.model.gathered_breaks()
    bottom, top, count = end_quarter_break_fractions(
        log["position"][:, 2] if len(log["step"]) else np.zeros(0), log["step"],
        int(c["step"][peak]), specimen.attrs["height"])
    return {
        "ucs_pa": r["ucs_pa"], "young_pa": r["young_pa"],
        "toe_fraction": r["toe_fraction"], "initial_over_tangent": r["initial_over_tangent"],
        "sigma_ci_over_ucs": r["sigma_ci_pa"] / r["ucs_pa"],
        "first_break_over_peak": break_onset(c["axial_stress"], breaks, peak)
        / c["axial_stress"][peak],
        "pre_peak_breaks": count,
        "end_quarter_max": max(bottom, top), "middle_half": 1.0 - bottom - top,
    }


def measure_levels(base, seeds, levels=LEVELS, specimens=None, say=print):
    """Rows ``{effect, eta, seed, <quantities>}`` of every effect at eta = 0 and at
    each of its ``levels``, on one specimen per seed.

    Parameters
    ----------
    base : dict
        Resolved parameters of the base model (factors, resolution).
    seeds : list of int
        Packing seeds.
    levels : dict
        Effect name -> levels (> 0).
    specimens : Path, optional
        Read / keep the specimens here (``r<resolution>_s<seed>.nc``).
    """
    from bpmpipe.lab.ucs import run_ucs
    from bpmpipe.specimen.io import kept_specimen

    rows = []
    for seed in seeds:
        p = {**base, "specimen.seed": seed}
        specimen = kept_specimen(p, specimens)
        plain_run = run_features(run_ucs(specimen, p), specimen)
        for name, etas in levels.items():
            rows.append({"effect": name, "eta": 0.0, "seed": seed, **plain_run})
            for eta in etas:
                row = run_features(run_ucs(specimen, effect(name).at(p, eta)), specimen)
                rows.append({"effect": name, "eta": eta, "seed": seed, **row})
                say(f"seed {seed} {name} {eta:g}: toe {row['toe_fraction']:.3f} "
                    f"initial {row['initial_over_tangent']:.3f} "
                    f"ucs {row['ucs_pa'] / 1e6:.1f} MPa")
    return rows


def summarize(rows):
    """Per (effect, eta): mean, standard deviation and count of the determinable values
    of each quantity over the seeds."""
    table = {}
    for row in rows:
        table.setdefault((row["effect"], row["eta"]), []).append(row)
    out = []
    for (name, eta), group in table.items():
        entry = {"effect": name, "eta": eta}
        for q in QUANTITIES:
            values = np.array([g[q] for g in group], float)
            values = values[np.isfinite(values)]
            entry[q] = {"mean": float(values.mean()) if len(values) else math.nan,
                        "sd": float(values.std(ddof=1)) if len(values) > 1 else math.nan,
                        "n": int(len(values))}
        out.append(entry)
    return out


def paired_changes(rows):
    """Per (effect, eta > 0): the change of each quantity from eta = 0 on the same
    packing, its mean over the seeds, the standard error of that mean (sample sd /
    sqrt(n)) and n, the seeds where both values are determinable."""
    by_key = {(r["effect"], r["eta"], r["seed"]): r for r in rows}
    out = []
    for name, eta in dict.fromkeys((r["effect"], r["eta"]) for r in rows if r["eta"] > 0):
        entry = {"effect": name, "eta": eta}
        for q in QUANTITIES:
            change = np.array([by_key[name, eta, seed][q] - by_key[name, 0.0, seed][q]
                               for (e, level, seed) in by_key if e == name and level == eta
                               and (name, 0.0, seed) in by_key], float)
            change = change[np.isfinite(change)]
            n = len(change)
            entry[q] = {"mean": float(change.mean()) if n else math.nan,
                        "se": float(change.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan,
                        "n": n}
        out.append(entry)
    return out


def plot_levels(summary, path):
    """One panel per physical effect: its aimed features (mean +- sd over the seeds)
    against eta.  Heterogeneity shows the first-break stress / peak only: sigma_ci by the
    lateral strain response is not reliably determinable on these small specimens."""
    from bpmpipe.viz.curve_plots import _figure, _save

    panels = {"flaws": ("toe_fraction", "initial_over_tangent"),
              "heterogeneity": ("first_break_over_peak",),
              "platen_friction": ("end_quarter_max", "middle_half")}
    fig = _figure((11.0, 3.6))
    for k, (name, features) in enumerate(panels.items()):
        ax = fig.add_subplot(1, 3, k + 1)
        entries = sorted((e for e in summary if e["effect"] == name), key=lambda e: e["eta"])
        eta = [e["eta"] for e in entries]
        for feature in features:
            ax.errorbar(eta, [e[feature]["mean"] for e in entries],
                        yerr=[e[feature]["sd"] for e in entries], marker="o", capsize=3,
                        label=feature)
        ax.set_xlabel(f"eta ({name})")
        ax.set_title(name)
        ax.legend(fontsize=8)
    return _save(fig, path)


def _seeds(text):
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m bpmpipe.effects.levels",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--optimum", metavar="FILE",
                    help="a campaign's optimum.json: base factors from its pick")
    ap.add_argument("--resolution", type=float, default=8.0)
    ap.add_argument("--seeds", default="1-5", help="first-last (default 1-5)")
    ap.add_argument("--specimens", metavar="DIR", help="read / keep specimens here")
    ap.add_argument("--out", metavar="FILE", required=True, help="JSON to write")
    ap.add_argument("--plot", metavar="FILE", help="PNG to write")
    args = ap.parse_args(argv)
    factors = json.loads(Path(args.optimum).read_text())["pick"]["natural"] \
        if args.optimum else {}
    base = parameters.resolve([*factors.items(), ("specimen.resolution", args.resolution),
                               ("test.sample_every", SAMPLE_EVERY),
                               ("test.progress_every", 0)])
    seeds = _seeds(args.seeds)
    rows = measure_levels(base, seeds, specimens=args.specimens)
    summary = summarize(rows)
    record = {"base_factors": factors, "optimum": args.optimum, "levels": LEVELS,
              "summary": summary, "paired_changes": paired_changes(rows), "runs": rows,
              "provenance": provenance(base, seed=seeds[0])}
    write_text_atomic(args.out, json.dumps(plain(record), indent=1) + "\n")
    if args.plot:
        plot_levels(summary, args.plot)


if __name__ == "__main__":
    main()
