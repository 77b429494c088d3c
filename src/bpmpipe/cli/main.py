"""The ``bpmpipe`` command line.

Exit codes: 0 success, 2 bad input (one line naming the parameter, its value and the
allowed range; nothing written), 3 the simulation became unphysical (nothing written).
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from bpmpipe import params as parameters
from bpmpipe.errors import FileInputError, InputError, SimulationError

#: restart interval (loading steps) when --restart is given without test.restart_every
DEFAULT_RESTART_EVERY = 10_000


def _set_pair(text):
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"--set expects key=value, got {text!r}")
    key, value = text.split("=", 1)
    return key.strip(), value


def _parameter_help():
    lines = []
    for key, spec in parameters.SPECS.items():
        unit = f" [{spec.unit}]" if spec.unit not in ("", "1") else ""
        lines.append(f"  {key}{unit}: {spec.help} (default {spec.default})")
    return "parameters (--set key=value, or the same keys in the config's sections):\n" + \
        "\n".join(lines)


def _resolve(args):
    base = parameters.load_config_sections(args.config) if args.config else {}
    return parameters.resolve(args.set or [], base=base)


def _say(text):
    print(text, file=sys.stderr, flush=True)


def _world():
    """(MPI domain or None, rank).  Under ``mpiexec -n N`` with N > 1 the run is domain-
    decomposed; a plain start (or N = 1) runs serially."""
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    if comm.Get_size() == 1:
        return None, 0
    from bpmpipe.parallel.domain import MpiDomain
    from bpmpipe.warmup import warm_kernels

    # one rank fills the numba cache while the others wait, then they load it
    if comm.Get_rank() == 0:
        warm_kernels()
    comm.Barrier()
    return MpiDomain(comm), comm.Get_rank()


def one_rank_only(command):
    """Refuse to run ``command`` on more than one rank: only ``ucs`` and ``bts`` are
    domain-decomposed, and N ranks each running the whole test would repeat it N times."""
    from mpi4py import MPI

    size = MPI.COMM_WORLD.Get_size()
    if size > 1:
        raise InputError("mpiexec -n", size, f"`bpmpipe {command}` runs on 1 rank (only "
                         "`bpmpipe ucs` and `bpmpipe bts` are domain-decomposed)")


def _dims(text):
    try:
        dims = tuple(int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected PXxPYxPZ like 1x1x4, got {text!r}") from None
    if len(dims) != 3:
        raise argparse.ArgumentTypeError(f"expected PXxPYxPZ like 1x1x4, got {text!r}")
    return dims


def _check_out(path, option):
    if path is not None and Path(path).is_dir():
        raise FileInputError(option, path, "is a folder; give a file name")


def _step_list(text):
    try:
        steps = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected step numbers like 20000,30000, got "
                                         f"{text!r}") from None
    if not steps or min(steps) < 0:
        raise argparse.ArgumentTypeError(f"expected step numbers >= 0, got {text!r}")
    return steps


def add_test_outputs(p, what):
    """``--specimen``, ``--out``, ``--plot`` and the picture options of a virtual test on
    a specimen of shape ``what``."""
    p.add_argument("--specimen", metavar="FILE",
                   help=f"specimen file from `bpmpipe genesis` (a {what}; default: make one "
                        "from the specimen.* parameters)")
    p.add_argument("--out", metavar="FILE",
                   help="run file to write (.nc): curves, breaks, responses, parameters, "
                        "provenance")
    p.add_argument("--plot", metavar="FILE", help="curve plot to write (.png)")
    add_picture_options(p)


def add_picture_options(p):
    """``--cracks``, ``--vtk``, ``--vtk-every`` and ``--vtk-steps`` of the virtual tests."""
    p.add_argument("--cracks", metavar="FILE",
                   help="crack pattern to write (.png): broken bonds coloured by mode")
    p.add_argument("--vtk", metavar="DIR",
                   help="write VTK snapshots (.vtu + .pvd for ParaView) into this folder: "
                        "the first sample, the chosen steps and the final state")
    p.add_argument("--vtk-steps", type=_step_list, default=(), metavar="N,N,...",
                   help="model steps to write VTK snapshots at (as the run file's curve "
                        "step column; taken at the first sample at or after each)")
    p.add_argument("--vtk-every", type=int, default=0, metavar="N",
                   help="also a VTK snapshot every N steps (default 0: none)")


def picture_series(args, prefix):
    """Check the picture options; the VTK observer of the test (or None)."""
    from bpmpipe.viz.vtk import VtkSeries

    _check_out(args.cracks, "--cracks")
    if args.vtk_every < 0:
        raise InputError("--vtk-every", args.vtk_every, "must be >= 0 steps")
    if args.vtk is not None and Path(args.vtk).is_file():
        raise InputError("--vtk", args.vtk, "is a file; give a folder")
    if args.vtk is None and (args.vtk_steps or args.vtk_every):
        raise InputError("--vtk-steps/--vtk-every", args.vtk_steps or args.vtk_every,
                         "need --vtk DIR to write into")
    if args.vtk is None:
        return None
    return VtkSeries(args.vtk, prefix, args.vtk_every, args.vtk_steps)


def write_pictures(args, series, model, breaks, shape, test):
    """The final VTK snapshot and the crack PNG (collective under MPI; rank 0 writes)."""
    if series is not None:
        series.write(model)
    if not args.cracks:
        return
    p, k, d = model.particles, model.n_owned, model.domain
    pos = np.concatenate([d.gather(p.pos[:k, c])[:, None] for c in range(3)], axis=1)
    radius, held = d.gather(p.radius[:k]), d.gather(p.driven[:k]) > 0
    if d.rank == 0:
        from bpmpipe.viz.crack_png import plot_crack_pattern

        plot_crack_pattern(args.cracks, breaks, pos, radius, shape,
                           f"{test}: {len(breaks['mode'])} broken bonds", held=held)


def cmd_genesis(args):
    from bpmpipe.data.provenance import provenance
    from bpmpipe.specimen.genesis import make_specimen
    from bpmpipe.specimen.io import save_specimen

    overrides = list(args.set or [])
    if args.seed is not None:
        overrides.append(("specimen.seed", args.seed))
    base = parameters.load_config_sections(args.config) if args.config else {}
    p = parameters.resolve(overrides, base=base)
    _check_out(args.out, "--out")
    specimen = make_specimen(p, None if args.quiet else _say)
    specimen_params = {k: v for k, v in p.items() if k.startswith(("specimen.", "material."))}
    save_specimen(specimen, args.out, provenance(specimen_params, seed=p["specimen.seed"]))
    if args.json:
        print(json.dumps({"out": str(args.out), "particles": specimen.count,
                          "bonds": len(specimen.bond_a), **_plain(specimen.attrs)}))
    return 0


def _plain(mapping):
    return {k: (v.item() if hasattr(v, "item") else v) for k, v in mapping.items()}


def cmd_ucs(args):
    from bpmpipe.data.provenance import provenance
    from bpmpipe.data.runfile import write_run
    from bpmpipe.lab.ucs import run_ucs
    from bpmpipe.specimen.genesis import make_specimen
    from bpmpipe.specimen.io import load_specimen

    p = _resolve(args)
    for option in ("out", "plot", "restart"):
        _check_out(getattr(args, option), f"--{option}")
    series = picture_series(args, "ucs")
    if args.resume and args.specimen:
        raise InputError("--specimen", args.specimen, "give either --specimen or --resume")
    domain, rank = _world()
    if domain is not None:
        domain.requested_dims = args.decomposition
    elif args.decomposition and args.decomposition != (1, 1, 1):
        raise InputError("--decomposition", "x".join(map(str, args.decomposition)),
                         "px*py*pz must equal the number of ranks (1)")
    say = None if args.quiet or rank else _say
    if args.restart and not p["test.restart_every"]:
        p["test.restart_every"] = DEFAULT_RESTART_EVERY
    resume = None
    if args.resume:
        from bpmpipe.lab.restart import load_restart

        model, state, specimen, p = load_restart(args.resume, p, domain)
        resume = (model, state)
    elif args.specimen:
        specimen = load_specimen(args.specimen)
    else:
        specimen = make_specimen(p, say)
    seed = int(specimen.attrs.get("seed", p["specimen.seed"]))
    result = run_ucs(specimen, p, say, domain=domain, restart=args.restart, resume=resume,
                     observer=series)
    breaks = result.model.gathered_breaks()
    write_pictures(args, series, result.model, breaks, specimen.attrs["shape"], "ucs")
    if rank:
        return 0
    ranks = domain.size if domain else 1
    result.responses["ranks"] = ranks
    if args.out:
        write_run(args.out, curves=result.curves, responses=result.responses, params=p,
                  provenance=provenance(p, seed=seed, ranks=ranks), breaks=breaks)
    if args.plot:
        from bpmpipe.lab.plots import plot_ucs_curve

        plot_ucs_curve(result.curves, result.responses, args.plot)
    if args.json:
        print(json.dumps(_plain(result.responses)))
    else:
        r = result.responses
        print(f"UCS {r['ucs_pa'] / 1e6:.2f} MPa   E {r['young_pa'] / 1e9:.2f} GPa   "
              f"nu {r['poisson']:.3f}   breaks {r['breaks_tension']}T/{r['breaks_shear']}S   "
              f"{r['steps']} steps in {r['wall_s']:.1f} s")
    return 0


def cmd_bench(args):
    from bpmpipe.bench import run_bench

    if args.steps < 1:
        raise InputError("--steps", args.steps, "must be >= 1")
    domain, rank = _world()
    if domain is not None:
        domain.requested_dims = args.decomposition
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


def add_common_options(p):
    """The options every virtual-test command shares (config, --set, --json, --quiet)."""
    p.add_argument("--config", metavar="FILE",
                   help="YAML file; its bond/contact/material/specimen/test sections "
                        "override the defaults")
    p.add_argument("--set", metavar="KEY=VALUE", action="append", type=_set_pair,
                   help="override one parameter by its dotted name, e.g. "
                        "bond.tensile_strength=1.5e8 (repeatable; see the list below)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object on stdout instead of a summary line")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def build_parser():
    parser = argparse.ArgumentParser(
        prog="bpmpipe",
        description="Calibrate bonded-particle models of rock: genesis, virtual tests, "
                    "benchmarks.  Units are SI (angles in degrees).",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    from bpmpipe.campaign.commands import register as register_campaign

    register_campaign(sub)

    g = sub.add_parser("genesis", help="pack and bond a specimen, save it as netCDF",
                       epilog=_parameter_help(),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_options(g)
    g.add_argument("--seed", type=int, metavar="S",
                   help="packing seed (integer >= 0; overrides specimen.seed)")
    g.add_argument("--out", required=True, metavar="FILE", help="specimen file to write (.nc)")
    g.set_defaults(func=cmd_genesis)

    u = sub.add_parser("ucs", help="run a virtual uniaxial compression test",
                       epilog=_parameter_help(),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_options(u)
    add_test_outputs(u, "cylinder")
    u.add_argument("--restart", metavar="FILE",
                   help="write a restart file (.nc, atomic) every test.restart_every loading "
                        f"steps (default {DEFAULT_RESTART_EVERY} with this option)")
    u.add_argument("--resume", metavar="FILE",
                   help="continue from a restart file, on any number of ranks, with the "
                        "same parameters (replaces --specimen)")
    u.add_argument("--decomposition", type=_dims, metavar="PXxPYxPZ",
                   help="MPI sub-domains along x, y, z (product = ranks); default: chosen "
                        "from the specimen's shape (slabs along z for a cylinder)")
    u.set_defaults(func=cmd_ucs)

    w = sub.add_parser("warmup", help="compile every numba kernel into the cache "
                                      "(NUMBA_CACHE_DIR) before many processes start")
    w.add_argument("--json", action="store_true", help="print {\"warmup_s\": seconds}")
    w.set_defaults(func=cmd_warmup)

    b = sub.add_parser("bench", help="time the DEM on a packing file (DESIGN §13)")
    b.add_argument("--packing", required=True, metavar="FILE",
                   help="'x y z r' text file in metres (e.g. ../shared/bench/packing_10k.txt)")
    b.add_argument("--steps", type=int, default=2000, metavar="N",
                   help="timed steps after 10 warm-up steps (default 2000)")
    b.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    b.add_argument("--decomposition", type=_dims, metavar="PXxPYxPZ",
                   help="MPI sub-domains along x, y, z (product = ranks)")
    b.add_argument("--tile", type=_dims, default=(1, 1, 1), metavar="NXxNYxNZ",
                   help="run on NX x NY x NZ copies of the packing side by side (a larger "
                        "specimen for scaling figures; default 1x1x1)")
    b.set_defaults(func=cmd_bench)

    from bpmpipe.cli.lab import register as register_lab

    register_lab(sub)
    return parser


def _mpi_rank_and_size():
    if "mpi4py.MPI" not in sys.modules:
        return 0, 1
    comm = sys.modules["mpi4py.MPI"].COMM_WORLD
    return comm.Get_rank(), comm.Get_size()


def main(argv=None):
    """Entry point of the ``bpmpipe`` console script.

    Under MPI, input errors and simulation failures are the same on every rank (they
    come from globally reduced values), so rank 0 reports them and all ranks exit with
    the same code; anything else is a fault of one rank, which aborts the whole job so
    no rank hangs.
    """
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (InputError, FileInputError) as exc:
        if _mpi_rank_and_size()[0] == 0:
            print(f"bpmpipe {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        if _mpi_rank_and_size()[0] == 0:
            print(f"bpmpipe {args.command}: simulation failed: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print(f"bpmpipe {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        rank, size = _mpi_rank_and_size()
        if size == 1:
            raise
        print(f"bpmpipe {args.command}: rank {rank} failed: {exc!r}; aborting all ranks",
              file=sys.stderr, flush=True)
        sys.modules["mpi4py.MPI"].COMM_WORLD.Abort(1)
