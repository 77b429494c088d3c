"""Options, argument types and output helpers shared by the ``bpmpipe`` commands."""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from bpmpipe import params as parameters
from bpmpipe.data.jsonable import plain
from bpmpipe.errors import FileInputError, InputError

#: restart interval (loading steps) when --restart is given without test.restart_every
DEFAULT_RESTART_EVERY = 10_000


def set_pair(text):
    """argparse type of ``--set key=value``: the pair (key, value text)."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"--set expects key=value, got {text!r}")
    key, value = text.split("=", 1)
    return key.strip(), value


def decomposition_dims(text):
    """argparse type of ``PXxPYxPZ`` (``--decomposition``, ``--tile``): three ints."""
    try:
        dims = tuple(int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected PXxPYxPZ like 1x1x4, got {text!r}") from None
    if len(dims) != 3:
        raise argparse.ArgumentTypeError(f"expected PXxPYxPZ like 1x1x4, got {text!r}")
    return dims


def step_list(text):
    """argparse type of ``N,N,...`` (``--vtk-steps``): model step numbers >= 0."""
    try:
        steps = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected step numbers like 20000,30000, got "
                                         f"{text!r}") from None
    if not steps or min(steps) < 0:
        raise argparse.ArgumentTypeError(f"expected step numbers >= 0, got {text!r}")
    return steps


def parameter_help():
    """The epilog listing every parameter with its unit, meaning and default."""
    lines = []
    for key, spec in parameters.SPECS.items():
        unit = f" [{spec.unit}]" if spec.unit not in ("", "1") else ""
        lines.append(f"  {key}{unit}: {spec.help} (default {spec.default})")
    return "parameters (--set key=value, or the same keys in the config's sections):\n" + \
        "\n".join(lines)


def add_common_options(p):
    """The options every virtual-test command shares (config, --set, --json, --quiet)."""
    p.add_argument("--config", metavar="FILE",
                   help="YAML file; its bond/contact/material/specimen/test/effect sections "
                        "override the defaults")
    p.add_argument("--set", metavar="KEY=VALUE", action="append", type=set_pair,
                   help="override one parameter by its dotted name, e.g. "
                        "bond.tensile_strength=1.5e8 (repeatable; see the list below)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object on stdout instead of a summary line")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def add_test_outputs(p, what):
    """``--specimen``, ``--out``, ``--plot``, ``--restart``, ``--resume`` and the picture
    options of a virtual test on a specimen of shape ``what``."""
    p.add_argument("--specimen", metavar="FILE",
                   help=f"specimen file from `bpmpipe genesis` (a {what}; default: make one "
                        "from the specimen.* parameters)")
    p.add_argument("--out", metavar="FILE",
                   help="run file to write (.nc): curves, breaks, responses, parameters, "
                        "provenance")
    p.add_argument("--plot", metavar="FILE", help="curve plot to write (.png)")
    p.add_argument("--restart", metavar="FILE",
                   help="write a restart file (.nc, atomic) every test.restart_every loading "
                        f"steps (default {DEFAULT_RESTART_EVERY} with this option)")
    p.add_argument("--resume", metavar="FILE",
                   help="continue from a restart file with the same parameters (replaces "
                        "--specimen); a decomposed test resumes on any number of ranks")
    add_picture_options(p)


def add_picture_options(p):
    """``--cracks``, ``--vtk``, ``--vtk-every`` and ``--vtk-steps`` of the virtual tests."""
    p.add_argument("--cracks", metavar="FILE",
                   help="crack pattern to write (.png): broken bonds coloured by mode")
    p.add_argument("--vtk", metavar="DIR",
                   help="write VTK snapshots (.vtu + .pvd for ParaView) into this folder: "
                        "the first sample, the chosen steps and the final state")
    p.add_argument("--vtk-steps", type=step_list, default=(), metavar="N,N,...",
                   help="model steps to write VTK snapshots at (as the run file's curve "
                        "step column; taken at the first sample at or after each)")
    p.add_argument("--vtk-every", type=int, default=0, metavar="N",
                   help="also a VTK snapshot every N steps (default 0: none)")


def resolve_test_params(args, shape, extra=()):
    """Defaults, ``--config``, ``--set`` and ``extra`` (pairs), resolved and checked.

    ``specimen.shape`` defaults to the test's ``shape`` unless the user set it (then
    the test checks it).
    """
    base = parameters.load_config_sections(args.config) if args.config else {}
    overrides = list(args.set or []) + list(extra)
    if "specimen.shape" not in base and all(k != "specimen.shape" for k, _ in overrides):
        base["specimen.shape"] = shape
    return parameters.resolve(overrides, base=base)


def say(text):
    """A progress line on stderr."""
    print(text, file=sys.stderr, flush=True)


def print_json(obj):
    """``obj`` as one line of JSON on stdout (numpy as Python, NaN and inf as null)."""
    print(json.dumps(plain(obj)))


def add_workers_option(p):
    """``--workers N``: processes that simulate a batch of runs at once."""
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="processes that simulate the runs of a batch (its packing seeds) "
                        "at once, one core each (default 1)")


def check_workers(workers):
    """Refuse fewer than one worker process."""
    if workers < 1:
        raise InputError("--workers", workers, "at least 1 process")


def check_out(path, option):
    """Refuse an output file name ``path`` (of ``option``) that is a folder."""
    if path is not None and Path(path).is_dir():
        raise FileInputError(option, path, "is a folder; give a file name")


def picture_series(args, prefix):
    """Check the picture options; the VTK observer of the test (or None)."""
    from bpmpipe.viz.vtk import VtkSeries

    check_out(args.cracks, "--cracks")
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
