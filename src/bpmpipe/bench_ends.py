"""Benchmark of where UCS specimens fail: one UCS test per (resolution, seed), each
printed as one JSON line (docs/specimens.md)::

    python -m bpmpipe.bench_ends --resolutions 13.5,20 --seeds 1-8 \\
        [--specimens DIR] [--cracks DIR] [--set NAME=VALUE ...] > runs.jsonl

Each line holds the resolution, seed, UCS, E, Poisson's ratio, the fractions of the
pre-peak bond breaks in the bottom and the top quarter of the height
(:func:`bpmpipe.specimen.check.end_quarter_break_fractions`) and the specimen check
(:func:`bpmpipe.specimen.check.verdict`).  With ``--specimens DIR`` the specimens are read
from ``DIR/r<R>_s<S>.nc`` when that file exists (e.g. made by another version of
genesis) instead of being made, and the specimens made are written there.  A
benchmark, minutes per run at resolution 20; not a test.

``--summary RUNS.jsonl`` reads such lines instead and prints one JSON summary: per
resolution the UCS mean, seed sd and lowest seed, the mean end-quarter fractions and
how many seeds have both at most
:data:`bpmpipe.specimen.check.END_QUARTER_GOAL`; and the UCS change from the coarsest
to the finest resolution with its 95 % interval
(:func:`bpmpipe.campaign.convergence.relative_change`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from bpmpipe import params as parameters
from bpmpipe.specimen.check import (
    END_QUARTER_GOAL,
    end_quarter_break_fractions,
    profiles,
    verdict,
)


def summarize(rows):
    """The figures of the issue's goals from endbench lines (list of dict); see the
    module docstring."""
    from bpmpipe.campaign.convergence import relative_change

    resolutions = sorted({float(r["resolution"]) for r in rows})
    ucs = {res: np.array([r["ucs_pa"] for r in rows if float(r["resolution"]) == res])
           for res in resolutions}
    out = {"resolutions": {}}
    for res in resolutions:
        mine = [r for r in rows if float(r["resolution"]) == res]
        x = ucs[res]
        bottom = np.array([r["bottom_quarter"] for r in mine])
        top = np.array([r["top_quarter"] for r in mine])
        out["resolutions"][f"{res:g}"] = {
            "seeds": [int(r["seed"]) for r in mine],
            "ucs_mean_pa": float(x.mean()),
            "ucs_sd_relative": float(x.std(ddof=1) / x.mean()) if len(x) > 1 else None,
            "ucs_lowest_relative": float(x.min() / x.mean() - 1.0),
            "young_mean_pa": float(np.mean([r["young_pa"] for r in mine])),
            "bottom_quarter_mean": float(bottom.mean()),
            "top_quarter_mean": float(top.mean()),
            "seeds_with_both_quarters_within_goal": int(
                ((bottom <= END_QUARTER_GOAL) & (top <= END_QUARTER_GOAL)).sum()),
            "coordination_worst_max": float(max(abs(r["check_coordination_worst"])
                                                for r in mine)),
        }
    if len(resolutions) > 1:
        change, interval = relative_change(ucs[resolutions[0]], ucs[resolutions[-1]])
        out["ucs_change"] = {"from": resolutions[0], "to": resolutions[-1],
                             "change": change, "interval_95": list(interval)}
    return out


def _seeds(text):
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def run_one(resolution, seed, overrides, specimens=None, cracks=None):
    """UCS, E, nu, end-quarter break fractions and specimen check of one test (dict)."""
    from bpmpipe.lab.ucs import run_ucs
    from bpmpipe.specimen.io import kept_specimen

    p = parameters.resolve([*overrides, ("specimen.resolution", resolution),
                            ("specimen.seed", seed), ("test.progress_every", 0)])
    specimen = kept_specimen(p, specimens)
    check = verdict(profiles(specimen))
    result = run_ucs(specimen, p)
    breaks = result.model.gathered_breaks()
    peak_step = int(result.curves["step"][int(np.argmax(result.curves["axial_stress"]))])
    z = breaks["position"][:, 2] if len(breaks["step"]) else np.zeros(0)
    bottom, top, pre_peak = end_quarter_break_fractions(z, breaks["step"], peak_step,
                                                        specimen.attrs["height"])
    if cracks is not None:
        from bpmpipe.viz.crack_png import plot_crack_pattern

        p_ = result.model.particles
        plot_crack_pattern(Path(cracks) / f"cracks_r{resolution:g}_s{seed}.png", breaks,
                           p_.pos, p_.radius, "cylinder",
                           f"UCS {result.responses['ucs_pa'] / 1e6:.1f} MPa, resolution "
                           f"{resolution:g}, seed {seed}: {len(breaks['step'])} broken bonds")
    r = result.responses
    return {"resolution": resolution, "seed": seed, "particles": r["particles"],
            "ucs_pa": r["ucs_pa"], "young_pa": r["young_pa"], "poisson": r["poisson"],
            "pre_peak_breaks": pre_peak, "bottom_quarter": bottom, "top_quarter": top,
            "wall_s": r["wall_s"], **{f"check_{k}": v for k, v in check.items()}}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m bpmpipe.bench_ends",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolutions", default="13.5,20")
    ap.add_argument("--seeds", default="1-8", help="first-last (default 1-8)")
    ap.add_argument("--specimens", metavar="DIR", help="read r<R>_s<S>.nc from here")
    ap.add_argument("--cracks", metavar="DIR", help="write a crack PNG per run here")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--summary", metavar="RUNS.jsonl", nargs="+",
                    help="print the summary of each file of such lines instead of running")
    ap.add_argument("--plot", metavar="PNG", help="with --summary: UCS per seed and the "
                    "end-quarter fractions of every file, in one picture")
    ap.add_argument("--labels", help="with --plot: comma-separated names of the files")
    args = ap.parse_args(argv)
    if args.summary:
        row_sets = [[json.loads(line) for line in Path(path).read_text().splitlines()
                     if line.strip()] for path in args.summary]
        print(json.dumps({path: summarize(rows) for path, rows
                          in zip(args.summary, row_sets, strict=True)}, indent=1))
        if args.plot:
            from bpmpipe.specimen.plots import plot_endbench

            labels = args.labels.split(",") if args.labels else args.summary
            plot_endbench(args.plot, row_sets, labels)
        return 0
    overrides = [tuple(item.split("=", 1)) for item in args.set]
    for resolution in [float(v) for v in args.resolutions.split(",")]:
        for seed in _seeds(args.seeds):
            row = run_one(resolution, seed, overrides, args.specimens, args.cracks)
            print(json.dumps(row), flush=True)
            print(f"endbench: resolution {resolution:g} seed {seed}: UCS "
                  f"{row['ucs_pa'] / 1e6:.1f} MPa, pre-peak breaks bottom/top quarter "
                  f"{row['bottom_quarter']:.0%}/{row['top_quarter']:.0%}", file=sys.stderr,
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
