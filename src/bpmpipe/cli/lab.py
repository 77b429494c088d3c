"""Command-line subcommands of the virtual lab: ``bts``, ``triaxial``, ``envelope`` and
``lab show`` / ``lab import``.

They follow the conventions of ``bpmpipe ucs`` (:mod:`bpmpipe.cli.main`): the same
``--config/--set/--json/--quiet`` options and parameter help, progress on stderr, one
JSON object on stdout with ``--json`` (NaN written as null), bad input raised as
:class:`~bpmpipe.errors.InputError` / :class:`~bpmpipe.errors.FileInputError` before
anything is written.  :func:`register` adds them to the top-level parser.
"""

import argparse
import json
import math
from pathlib import Path

import yaml

from bpmpipe import params as parameters
from bpmpipe.cli.main import (
    _check_out,
    _parameter_help,
    _plain,
    _say,
    _world,
    add_common_options,
    add_test_outputs,
    one_rank_only,
    picture_series,
    write_pictures,
)
from bpmpipe.errors import InputError

#: result or feature name -> (label, scale, unit) for text output
SHOWN = {
    "ucs": ("UCS", 1e6, "MPa"), "bts": ("BTS", 1e6, "MPa"), "sigma1": ("sigma_1", 1e6, "MPa"),
    "young": ("E", 1e9, "GPa"), "poisson": ("nu", 1.0, ""),
    "sigma_ci": ("sigma_ci", 1e6, "MPa"), "sigma_cd": ("sigma_cd", 1e6, "MPa"),
}


def _json_ready(value):
    """NaN and inf as null, numpy scalars as Python numbers, recursively."""
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(v) for v in value]
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _print_json(obj):
    print(json.dumps(_json_ready(obj)))


def _params(args, shape, extra=()):
    """Defaults, config, ``--set`` and ``extra``; ``specimen.shape`` defaults to the
    test's shape unless the user set it (then the test checks it)."""
    base = parameters.load_config_sections(args.config) if args.config else {}
    overrides = list(args.set or []) + list(extra)
    if "specimen.shape" not in base and all(k != "specimen.shape" for k, _ in overrides):
        base["specimen.shape"] = shape
    return parameters.resolve(overrides, base=base)


def _run_test(args, shape, runner, test, extra=(), decomposed=False):
    """Shared body of ``bts`` and ``triaxial``: specimen, run, outputs.

    With ``decomposed`` the runner takes an MPI ``domain`` and the test runs on however
    many ranks it was started with (rank 0 writes and prints; the others return None);
    otherwise more than one rank is refused.
    """
    from bpmpipe.data.provenance import provenance
    from bpmpipe.data.runfile import write_run
    from bpmpipe.specimen.genesis import make_specimen
    from bpmpipe.specimen.io import load_specimen

    if not decomposed:
        one_rank_only(test)
    p = _params(args, shape, extra)
    for option in ("out", "plot"):
        _check_out(getattr(args, option), f"--{option}")
    series = picture_series(args, test)
    domain, rank = _world() if decomposed else (None, 0)
    say = None if args.quiet or rank else _say
    if args.specimen:
        specimen = load_specimen(args.specimen)
        seed = int(specimen.attrs.get("seed", p["specimen.seed"]))
    else:
        specimen = make_specimen(p, say)
        seed = p["specimen.seed"]
    extra_args = {"domain": domain} if decomposed else {}
    result = runner(specimen, p, say, observer=series, **extra_args)
    breaks = result.model.gathered_breaks()
    write_pictures(args, series, result.model, breaks, specimen.attrs["shape"], test)
    if rank:
        return None
    ranks = domain.size if domain else 1
    result.responses["ranks"] = ranks
    if args.out:
        write_run(args.out, curves=result.curves, responses=result.responses, params=p,
                  provenance=provenance(p, seed=seed, ranks=ranks), breaks=breaks, test=test)
    return result


def cmd_bts(args):
    from bpmpipe.lab.bts import run_bts

    result = _run_test(args, "disc", run_bts, "bts", decomposed=True)
    if result is None:
        return 0
    r = result.responses
    if args.plot:
        from bpmpipe.viz.curve_plots import plot_bts_curve

        plot_bts_curve(result.curves, r, args.plot)
    if args.json:
        _print_json(_plain(r))
    else:
        print(f"BTS {r['bts_pa'] / 1e6:.2f} MPa   peak load {r['peak_load_n'] / 1e3:.3f} kN   "
              f"breaks {r['breaks_tension']}T/{r['breaks_shear']}S   tensile breaks near "
              f"the loaded diameter {r['tension_near_diameter']:.0%}   {r['steps']} steps in "
              f"{r['wall_s']:.1f} s")
    return 0


def cmd_triaxial(args):
    from bpmpipe.lab.triaxial import run_triaxial

    extra = [] if args.confining is None else [("test.confining_stress", args.confining)]
    result = _run_test(args, "cylinder", run_triaxial, "triaxial", extra)
    r = result.responses
    if args.plot:
        from bpmpipe.viz.curve_plots import plot_triaxial_curve

        plot_triaxial_curve(result.curves, r, args.plot)
    if args.json:
        _print_json(_plain(r))
    else:
        print(f"sigma_3 {r['confining_pa'] / 1e6:.3g} MPa   peak sigma_1 "
              f"{r['sigma1_peak_pa'] / 1e6:.2f} MPa   E {r['young_pa'] / 1e9:.2f} GPa   nu "
              f"{r['poisson']:.3f}   sigma_3 held within {r['confining_max_error']:.2%}   "
              f"breaks {r['breaks_tension']}T/{r['breaks_shear']}S   {r['steps']} steps in "
              f"{r['wall_s']:.1f} s")
    return 0


def cmd_envelope(args):
    from bpmpipe.lab.envelope import fit_envelope
    from bpmpipe.lab.triaxial import run_triaxial
    from bpmpipe.specimen.genesis import make_specimen
    from bpmpipe.specimen.io import load_specimen

    one_rank_only("envelope")
    levels = [parameters.coerce("test.confining_stress", v) for v in args.confining]
    for value in levels:
        parameters.check("test.confining_stress", value)
    if len(set(levels)) < 2:
        raise InputError("--confining", args.confining, "give two or more different stresses")
    p = _params(args, "cylinder")
    _check_out(args.plot, "--plot")
    say = None if args.quiet else _say
    specimen = load_specimen(args.specimen) if args.specimen else make_specimen(p, say)
    peaks = []
    for sigma3 in levels:
        result = run_triaxial(specimen, {**p, "test.confining_stress": sigma3}, say)
        peaks.append(result.responses["sigma1_peak_pa"])
    envelope = fit_envelope(levels, peaks)
    if args.plot:
        from bpmpipe.viz.curve_plots import plot_envelope

        plot_envelope(levels, peaks, envelope, args.plot)
    if args.json:
        _print_json({"confining_pa": levels, "sigma1_peak_pa": peaks, **envelope.as_dict()})
    else:
        for s3, s1 in zip(levels, peaks, strict=True):
            print(f"sigma_3 {s3 / 1e6:8.3f} MPa   peak sigma_1 {s1 / 1e6:8.2f} MPa")
        print(f"Mohr-Coulomb: c {envelope.cohesion_pa / 1e6:.2f} MPa, phi "
              f"{envelope.friction_angle_deg:.2f} deg (R^2 {envelope.r2_mc:.4f})   Hoek-Brown: "
              f"sigma_ci {envelope.hb_ucs_pa / 1e6:.2f} MPa, m_i {envelope.hb_mi:.2f} "
              f"(R^2 {envelope.r2_hb:.4f})")
    return 0


def _unit_of(name):
    """(label, scale, unit) of a result or feature name for text output."""
    if name in SHOWN:
        return SHOWN[name]
    if name.endswith("_pa"):
        modulus = name.startswith(("young", "post_peak"))
        return name[:-3], (1e9 if modulus else 1e6), ("GPa" if modulus else "MPa")
    return name, 1.0, ""


def _shown(name, mean, sd=None):
    label, scale, unit = _unit_of(name)
    if mean != mean:
        return f"{label} n/a"
    text = f"{label} {mean / scale:.4g}"
    if sd is not None:
        text += f" ± {sd / scale:.3g}"
    return text + (f" {unit}" if unit else "")


def cmd_lab_show(args):
    from bpmpipe.lab.labdata import read_labdata
    from bpmpipe.lab.labsummary import summarize

    data = read_labdata(args.data)
    summary = summarize(data)
    if args.json:
        _print_json({"rock": data.rock, "source": data.source, **summary})
        return 0
    print(f"{data.rock}   ({args.data}: {len(data.specimens)} specimen entries)")
    if data.source:
        print(f"source: {data.source}")
    for row in summary["specimens"]:
        where = (f" at sigma_3 {row['confining_pa'] / 1e6:.3g} MPa"
                 if row["confining_pa"] is not None else "")
        values = "   ".join(_shown(k, *v) for k, v in row["values"].items())
        print(f"{row['id']}  [{row['test']}{where}]  {values}")
        if row["curve"]:
            print("    curve: " + "   ".join(_shown(k, v) for k, v in row["curve"].items()))
    print("per test type (mean ± sd over the entries; pooled when replicate counts are known):")
    for g in summary["groups"]:
        where = (f" sigma_3 {g['confining_pa'] / 1e6:.3g} MPa"
                 if g["confining_pa"] is not None else "")
        n = f"n = {g['n']}" if g["n"] is not None else "n unknown"
        sd = "" if g["sd"] is not None or g["entries"] == 1 else "  (sd n/a: counts unknown)"
        print(f"  {g['test']}{where}: {_shown(g['quantity'], g['mean'], g['sd'])}   "
              f"({g['entries']} entr{'y' if g['entries'] == 1 else 'ies'}, {n}){sd}")
    env = summary["envelope"]
    if isinstance(env, dict):
        print(f"envelope: Mohr-Coulomb c {env['cohesion_pa'] / 1e6:.2f} MPa, phi "
              f"{env['friction_angle_deg']:.2f} deg; Hoek-Brown sigma_ci "
              f"{env['hb_ucs_pa'] / 1e6:.2f} MPa, m_i {env['hb_mi']:.2f}")
    else:
        print(f"envelope: none ({env})")
    return 0


def _column(kind):
    """argparse type for ``NAME:UNIT`` column specs, units of ``kind``."""
    from bpmpipe.lab.labdata import UNITS

    def parse(text):
        name, sep, unit = text.rpartition(":")
        if not sep or not name:
            raise argparse.ArgumentTypeError(f"expected COLUMN:UNIT, got {text!r}")
        sign = -1 if name.startswith("-") else 1
        name = name[1:] if sign < 0 else name
        if unit not in UNITS[kind]:
            raise argparse.ArgumentTypeError(
                f"unknown {kind} unit {unit!r}; allowed: {', '.join(UNITS[kind])}")
        return {"column": name, "unit": unit, "sign": sign}

    return parse


def cmd_lab_import(args):
    from bpmpipe.lab.labdata import UNITS, specimen_entry, write_curve_csv
    from bpmpipe.lab.labimport import import_machine_curve

    _check_out(args.out, "--out")
    length = UNITS["length"][args.length_unit]
    stiffness = math.inf if args.machine_stiffness is None else \
        args.machine_stiffness * UNITS["force"]["kN"] / UNITS["length"]["mm"]
    confining = None if args.confining is None else args.confining * UNITS["stress"]["MPa"]
    specimen = import_machine_curve(
        args.raw, specimen_id=args.id, test=args.test, time=args.time, load=args.load,
        displacement=args.displacement, lateral=args.lateral,
        diameter=args.diameter * length, length=args.length * length,
        machine_stiffness=stiffness, confining=confining, delimiter=args.delimiter)
    write_curve_csv(args.out, specimen.curve.columns)
    entry = specimen_entry(specimen, Path(args.out).name)
    print(yaml.safe_dump([entry], sort_keys=False), end="")
    return 0


def register(subparsers):
    """Add ``bts``, ``triaxial``, ``envelope`` and ``lab`` to bpmpipe's subcommands."""
    fmt = argparse.RawDescriptionHelpFormatter
    b = subparsers.add_parser("bts", help="run a virtual Brazilian (diametral compression) "
                              "test", epilog=_parameter_help(), formatter_class=fmt)
    add_common_options(b)
    add_test_outputs(b, "disc")
    b.set_defaults(func=cmd_bts)

    t = subparsers.add_parser("triaxial", help="run a virtual triaxial test with a "
                              "servo-controlled lateral wall", epilog=_parameter_help(),
                              formatter_class=fmt)
    add_common_options(t)
    t.add_argument("--confining", metavar="P",
                   help="confining stress sigma_3 in Pa (overrides test.confining_stress)")
    add_test_outputs(t, "cylinder")
    t.set_defaults(func=cmd_triaxial)

    e = subparsers.add_parser("envelope", help="triaxial tests at several sigma_3 on one "
                              "specimen -> Mohr-Coulomb c, phi and Hoek-Brown m_i",
                              epilog=_parameter_help(), formatter_class=fmt)
    add_common_options(e)
    e.add_argument("--confining", nargs="+", required=True, metavar="P",
                   help="confining stresses in Pa (two or more; 0 is an unconfined test "
                        "with the same lateral wall)")
    e.add_argument("--specimen", metavar="FILE", help="specimen file (default: make one)")
    e.add_argument("--plot", metavar="FILE", help="envelope plot to write (.png)")
    e.set_defaults(func=cmd_envelope)

    lab = subparsers.add_parser("lab", help="laboratory data sets (format bpmpipe-lab/1)")
    labsub = lab.add_subparsers(dest="lab_command", required=True)
    show = labsub.add_parser("show", help="print each specimen's results and curve "
                             "features and the mean ± sd per test type")
    show.add_argument("data", metavar="DATA", help="lab data set (.yaml)")
    show.add_argument("--json", action="store_true", help="print one JSON object")
    show.set_defaults(func=cmd_lab_show)

    imp = labsub.add_parser(
        "import", help="convert a raw machine record (load, displacement) into a curve "
        "file of the lab data format; prints the specimen entry to paste into a data set")
    imp.add_argument("raw", metavar="RAW", help="raw CSV from the testing machine")
    imp.add_argument("--out", required=True, metavar="FILE", help="curve CSV to write (SI)")
    imp.add_argument("--id", required=True, help="specimen id")
    imp.add_argument("--test", required=True, choices=("ucs", "triaxial", "bts"))
    imp.add_argument("--time", required=True, type=_column("time"), metavar="COL:UNIT")
    imp.add_argument("--load", required=True, type=_column("force"), metavar="COL:UNIT")
    imp.add_argument("--displacement", required=True, type=_column("length"),
                     metavar="COL:UNIT")
    imp.add_argument("--lateral", type=_column("strain"), metavar="[-]COL:UNIT",
                     help="lateral strain column (a leading '-' flips its sign)")
    imp.add_argument("--diameter", required=True, type=float, help="in --length-unit")
    imp.add_argument("--length", required=True, type=float,
                     help="height (thickness of a disc) in --length-unit")
    imp.add_argument("--length-unit", default="mm", choices=("m", "cm", "mm", "um", "in"))
    imp.add_argument("--machine-stiffness", type=float, metavar="K",
                     help="machine stiffness in kN/mm for the compliance correction "
                          "(default: none)")
    imp.add_argument("--confining", type=float, metavar="MPA",
                     help="confining stress of a triaxial test, MPa")
    imp.add_argument("--delimiter", default=",", choices=(",", ";", "\t"))
    imp.set_defaults(func=cmd_lab_import)
