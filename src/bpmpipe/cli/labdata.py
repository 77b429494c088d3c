"""The ``lab show`` and ``lab import`` commands: laboratory data sets (bpmpipe-lab/1)."""

import argparse
import math
from pathlib import Path

import yaml

from bpmpipe.cli.options import check_out, print_json
from bpmpipe.errors import InputError

#: result or feature name -> (label, scale, unit) for text output
SHOWN = {
    "ucs": ("UCS", 1e6, "MPa"), "bts": ("BTS", 1e6, "MPa"), "sigma1": ("sigma_1", 1e6, "MPa"),
    "young": ("E", 1e9, "GPa"), "poisson": ("nu", 1.0, ""),
    "sigma_ci": ("sigma_ci", 1e6, "MPa"), "sigma_cd": ("sigma_cd", 1e6, "MPa"),
}

#: parameters of :func:`bpmpipe.lab.labimport.import_machine_curve` given by an option
#: of ``lab import`` of the same name (as an ``args`` attribute)
IMPORT_OPTIONS = {"diameter": "--diameter", "length": "--length",
                  "machine_stiffness": "--machine-stiffness", "confining": "--confining"}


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
        print_json({"rock": data.rock, "source": data.source, **summary})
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


def column_spec(kind):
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

    check_out(args.out, "--out")
    length = UNITS["length"][args.length_unit]
    stiffness = math.inf if args.machine_stiffness is None else \
        args.machine_stiffness * UNITS["force"]["kN"] / UNITS["length"]["mm"]
    confining = None if args.confining is None else args.confining * UNITS["stress"]["MPa"]
    try:
        specimen = import_machine_curve(
            args.raw, specimen_id=args.id, test=args.test, time=args.time, load=args.load,
            displacement=args.displacement, lateral=args.lateral,
            diameter=args.diameter * length, length=args.length * length,
            machine_stiffness=stiffness, confining=confining, delimiter=args.delimiter)
    except InputError as exc:
        if exc.parameter not in IMPORT_OPTIONS:
            raise
        # name the option and the value as the user gave them (not converted to SI)
        raise InputError(IMPORT_OPTIONS[exc.parameter], getattr(args, exc.parameter),
                         exc.allowed) from None
    write_curve_csv(args.out, specimen.curve.columns)
    entry = specimen_entry(specimen, Path(args.out).name)
    print(yaml.safe_dump([entry], sort_keys=False), end="")
    return 0


def register(sub):
    """Add ``lab show`` and ``lab import`` to the ``bpmpipe`` subparsers ``sub``."""
    lab = sub.add_parser("lab", help="laboratory data sets (format bpmpipe-lab/1)")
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
    imp.add_argument("--time", required=True, type=column_spec("time"), metavar="COL:UNIT")
    imp.add_argument("--load", required=True, type=column_spec("force"), metavar="COL:UNIT")
    imp.add_argument("--displacement", required=True, type=column_spec("length"),
                     metavar="COL:UNIT")
    imp.add_argument("--lateral", type=column_spec("strain"), metavar="[-]COL:UNIT",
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
