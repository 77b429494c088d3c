"""Benchmark of where UCS specimens fail: one UCS test per (resolution, seed), each
printed as one JSON line (docs/specimens.md)::

    python -m bpmpipe.specimen.endbench --resolutions 13.5,20 --seeds 1-8 \\
        [--specimens DIR] [--cracks DIR] [--set NAME=VALUE ...] > runs.jsonl

Each line holds the resolution, seed, UCS, E, Poisson's ratio, the fractions of the
pre-peak bond breaks in the bottom and the top quarter of the height
(:func:`bpmpipe.specimen.check.end_quarter_break_fractions`) and the specimen check
(:func:`bpmpipe.specimen.check.verdict`).  With ``--specimens DIR`` the specimens are read
from ``DIR/r<R>_s<S>.nc`` when that file exists (e.g. made by another version of
genesis) instead of being made, and the specimens made are written there.  A
benchmark, minutes per run at resolution 20; not a test.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from bpmpipe import params as parameters
from bpmpipe.specimen.check import end_quarter_break_fractions, profiles, verdict


def _seeds(text):
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def run_one(resolution, seed, overrides, specimens=None, cracks=None):
    """UCS, E, nu, end-quarter break fractions and specimen check of one test (dict)."""
    from bpmpipe.lab.ucs import run_ucs
    from bpmpipe.specimen.genesis import make_specimen
    from bpmpipe.specimen.io import load_specimen, save_specimen

    p = parameters.resolve([*overrides, ("specimen.resolution", resolution),
                            ("specimen.seed", seed), ("test.progress_every", 0)])
    path = Path(specimens) / f"r{resolution:g}_s{seed}.nc" if specimens else None
    if path is not None and path.exists():
        specimen = load_specimen(path)
    else:
        specimen = make_specimen(p)
        if path is not None:
            save_specimen(specimen, path)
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
    ap = argparse.ArgumentParser(prog="python -m bpmpipe.specimen.endbench",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolutions", default="13.5,20")
    ap.add_argument("--seeds", default="1-8", help="first-last (default 1-8)")
    ap.add_argument("--specimens", metavar="DIR", help="read r<R>_s<S>.nc from here")
    ap.add_argument("--cracks", metavar="DIR", help="write a crack PNG per run here")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    args = ap.parse_args(argv)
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
