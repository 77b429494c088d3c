"""The ``bench`` and ``warmup`` commands: DEM timing and the numba kernel cache."""

import json

from bpmpipe.cli.ranks import world
from bpmpipe.errors import InputError


def cmd_bench(args):
    from bpmpipe.bench import run_bench

    if args.steps < 1:
        raise InputError("--steps", args.steps, "must be >= 1")
    domain, rank = world(args.decomposition)
    figures = run_bench(args.packing, args.steps, domain, args.tile)
    if rank:
        return 0
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(f"{key:>24}: {value:.6g}" if isinstance(value, float) else
                  f"{key:>24}: {value}")
    return 0


def cmd_warmup(args):
    from bpmpipe.warmup import warm_kernels

    seconds = warm_kernels()
    print(json.dumps({"warmup_s": seconds}) if args.json else
          f"numba kernels ready in {seconds:.1f} s")
    return 0
