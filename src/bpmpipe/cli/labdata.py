"""The ``lab`` commands: laboratory data sets (bpmpipe-lab/1) shown, imported from a
machine record, plotted, and a synthetic machine record to try them on."""

import argparse
import math
import os
from pathlib import Path

import yaml

from bpmpipe.cli.options import check_out, print_json, say
from bpmpipe.errors import FileInputError, InputError

#: result or feature name -> (label, scale, unit) for text output
SHOWN = {
    "ucs": ("UCS", 1e6, "MPa"), "bts": ("BTS", 1e6, "MPa"), "sigma1": ("sigma_1", 1e6, "MPa"),
    "young": ("E", 1e9, "GPa"), "poisson": ("nu", 1.0, ""),
    "sigma_ci": ("sigma_ci", 1e6, "MPa"), "sigma_cd": ("sigma_cd", 1e6, "MPa"),
}
#: mark of a value derived from the curve (not stated in the data set)
DERIVED = "*"

#: parameters of :func:`bpmpipe.lab.labimport.import_machine_curve` given by an option
#: of ``lab import`` of the same name (as an ``args`` attribute)
IMPORT_OPTIONS = {"diameter": "--diameter", "length": "--length",
                  "machine_stiffness": "--machine-stiffness",
                  "machine_compliance": "--machine-compliance", "confining": "--confining",
                  "from_row": "--from-row", "seating_load": "--seating-load", "rate": "--rate"}


class LabParser(argparse.ArgumentParser):
    """An argument parser that takes ``-COL:UNIT`` (a column whose sign is flipped) as
    a value, not as an unknown option: argparse reads any argument that starts with
    '-' and is not a negative number as an option, so ``--lateral -eps_l:microstrain``
    failed with "expected one argument"."""

    def _parse_optional(self, arg_string):
        if arg_string.startswith("-") and not arg_string.startswith("--") \
                and ":" in arg_string:
            return None
        return super()._parse_optional(arg_string)


def _unit_of(name):
    """(label, scale, unit) of a result or feature name for text output."""
    if name in SHOWN:
        return SHOWN[name]
    if name.endswith("_pa"):
        modulus = name.startswith(("young", "post_peak", "tangent"))
        return name[:-3], (1e9 if modulus else 1e6), ("GPa" if modulus else "MPa")
    return name, 1.0, ""


def _shown(name, mean, sd=None, mark=""):
    label, scale, unit = _unit_of(name)
    if mean is None or mean != mean:
        return f"{label} n/d"
    text = f"{label}{mark} {mean / scale:.4g}"
    if sd is not None:
        text += f" ± {sd / scale:.3g}"
    return text + (f" {unit}" if unit else "")


def cmd_lab_show(args):
    from bpmpipe.lab.labdata import read_labdata
    from bpmpipe.lab.labsummary import summarize

    data = read_labdata(args.data)
    summary = summarize(data, args.tangent_window, args.closure_window)
    if args.json:
        print_json({"rock": data.rock, "source": data.source, **summary})
        return 0
    print(f"{data.rock}   ({args.data}: {len(data.specimens)} specimen entries)")
    if data.source:
        print(f"source: {data.source}")
    win = summary["windows"]
    print(f"feature windows: tangent {win['window']:g}, closure {win['closure_window']:g} of "
          f"the peak; {DERIVED} = derived from the curve (not stated in the data set)")
    for row in summary["specimens"]:
        where = (f" at sigma_3 {row['confining_pa'] / 1e6:.3g} MPa"
                 if row["confining_pa"] is not None else "")
        group = f" {row['group']}" if row["group"] is not None else ""
        values = "   ".join(_shown(k, *v, mark=DERIVED if k in row["derived"] else "")
                             for k, v in row["values"].items())
        print(f"{row['id']}  [{row['test']}{where}{group}]  {values}")
        if row["curve"]:
            shown = [_shown(k, v) for k, v in row["curve"].items()
                     if k not in row["not_determinable"]]
            print("    curve: " + "   ".join(shown))
            for name, reason in row["not_determinable"].items():
                print(f"    {_unit_of(name)[0]}: not determinable ({reason})")
    print("per group and test type (mean ± sd over the entries; pooled when replicate "
          "counts are known):")
    for g in summary["groups"]:
        where = (f" sigma_3 {g['confining_pa'] / 1e6:.3g} MPa"
                 if g["confining_pa"] is not None else "")
        group = f"{g['group']} " if g["group"] is not None else ""
        n = f"n = {g['n']}" if g["n"] is not None else "n unknown"
        sd = "" if g["sd"] is not None or g["entries"] == 1 else "  (sd n/a: counts unknown)"
        print(f"  {group}{g['test']}{where}: {_shown(g['quantity'], g['mean'], g['sd'])}   "
              f"({g['entries']} entr{'y' if g['entries'] == 1 else 'ies'}, {n}){sd}")
    envelopes = summary["envelope"]
    if not (isinstance(envelopes, dict) and "cohesion_pa" not in envelopes):
        envelopes = {None: envelopes}
    for group, env in envelopes.items():
        label = f"envelope ({group})" if group is not None else "envelope"
        if isinstance(env, dict):
            print(f"{label}: Mohr-Coulomb c {env['cohesion_pa'] / 1e6:.2f} MPa, phi "
                  f"{env['friction_angle_deg']:.2f} deg; Hoek-Brown sigma_ci "
                  f"{env['hb_ucs_pa'] / 1e6:.2f} MPa, m_i {env['hb_mi']:.2f}")
        else:
            print(f"{label}: none ({env})")
    return 0


def column_spec(kind):
    """argparse type for ``[-]NAME:UNIT`` column specs, units of ``kind``."""
    from bpmpipe.lab.labdata import UNITS

    def parse(text):
        name, sep, unit = text.rpartition(":")
        if not sep or not name:
            raise argparse.ArgumentTypeError(f"expected [-]COLUMN:UNIT, got {text!r}")
        sign = -1 if name.startswith("-") else 1
        name = name[1:] if sign < 0 else name
        if unit not in UNITS[kind]:
            raise argparse.ArgumentTypeError(
                f"unknown {kind} unit {unit!r}; allowed: {', '.join(UNITS[kind])}")
        return {"column": name, "unit": unit, "sign": sign}

    return parse


def _quantity(option, text, kind):
    from bpmpipe.lab.quantity import parse_quantity

    return None if text is None else parse_quantity(option, text, kind)


def _report(specimen):
    """What the import found and did, as lines for stderr."""
    info = specimen.curve.info
    seat, tail = info["seating"], info["tail"]
    offset = ("not zeroed: " + seat["offset_note"]) if seat["offset_n"] is None else \
        f"offset {seat['offset_n'] / 1e3:+.4g} kN removed"
    lines = [f"seating point: data row {seat['row']} ({seat['how']}); load {offset}; "
             f"ram travel before it {seat['travel_before_m'] * 1e3:.4g} mm",
             f"tail: {tail['rows_cut']} rows after data row {tail['last_row']} cut ("
             + {"load": f"load below {tail['fraction']:.0%} of the peak",
                "reversal": "the ram reverses", "none": "nothing to cut"}[tail["reason"]] + ")",
             f"time: {info['time']}"]
    for e in info["clock"]:
        lines.append(f"clock: {e['kind']} of {e['step_s']:g} s before line {e['line']} "
                     f"(data row {e['row']})")
    for problem in info["forced"]:
        lines.append(f"implausible, imported with --force: {problem}")
    return lines


def _append_to_dataset(path, entry, rock):
    """Write ``entry`` into the data set ``path`` (a new one of ``rock`` if there is
    none), atomically and only if the result reads as a valid data set."""
    from bpmpipe.data.atomic import atomic_path
    from bpmpipe.data.yamlio import load_yaml
    from bpmpipe.lab.labdata import FORMAT, SI_UNITS, read_labdata

    path = Path(path)
    if path.exists():
        tree = load_yaml(path, "lab data")
        if not isinstance(tree, dict) or not isinstance(tree.get("specimens"), list):
            raise FileInputError("--dataset", path, "not a lab data set (no specimens list)")
        if any(s.get("id") == entry["id"] for s in tree["specimens"]):
            raise InputError("--id", entry["id"], f"already in {path}; give a new id")
        tree["specimens"].append(entry)
    else:
        if not rock:
            raise InputError("--rock", rock, f"name the rock of the new data set {path}")
        tree = {"format": FORMAT, "rock": rock, "units": dict(SI_UNITS), "specimens": [entry]}
    with atomic_path(path) as tmp:
        tmp.write_text(yaml.safe_dump(tree, sort_keys=False, allow_unicode=True))
        read_labdata(tmp)


def cmd_lab_import(args):
    from bpmpipe.lab.labdata import UNITS, specimen_entry, write_curve_csv
    from bpmpipe.lab.labimport import import_machine_curve

    check_out(args.out, "--out")
    length = UNITS["length"][args.length_unit]
    stiffness = _quantity("--machine-stiffness", args.machine_stiffness, "stiffness")
    compliance = _quantity("--machine-compliance", args.machine_compliance, "compliance")
    confining = None if args.confining is None else args.confining * UNITS["stress"]["MPa"]
    try:
        specimen = import_machine_curve(
            args.raw, specimen_id=args.id, test=args.test, time=args.time, load=args.load,
            displacement=args.displacement, lateral=args.lateral,
            circumference=args.circumference, diameter=args.diameter * length,
            length=args.length * length,
            machine_stiffness=math.inf if stiffness is None else stiffness,
            machine_compliance=compliance, confining=confining, delimiter=args.delimiter,
            group=args.group, from_row=args.from_row,
            seating_load=_quantity("--seating-load", args.seating_load, "force"),
            tail_fraction=args.tail_fraction,
            rate=_quantity("--rate", args.rate, "rate"), refuse_gaps=args.refuse_gaps,
            force=args.force)
    except InputError as exc:
        if exc.parameter not in IMPORT_OPTIONS:
            raise
        # name the option and the value as the user gave them (not converted to SI)
        raise InputError(IMPORT_OPTIONS[exc.parameter], getattr(args, exc.parameter),
                         exc.allowed) from None
    for line in _report(specimen):
        say(line)
    out = Path(args.out)
    file_name = out.name if args.dataset is None else \
        os.path.relpath(out.resolve(), Path(args.dataset).resolve().parent)
    comments = [f"bpmpipe lab import of {args.raw} (specimen {args.id}); SI units"] + \
        _report(specimen)
    write_curve_csv(out, specimen.curve.columns, comments)
    entry = specimen_entry(specimen, file_name, units=True)
    if args.dataset is not None:
        _append_to_dataset(args.dataset, entry, args.rock)
        say(f"specimen {args.id} written into {args.dataset}")
    print(yaml.safe_dump([entry], sort_keys=False), end="")
    return 0


def cmd_lab_plot(args):
    from bpmpipe.lab.labplot import plot_sources

    if Path(args.out).is_file():
        raise InputError("--out", args.out, "is a file; give a folder")
    for path in plot_sources(args.data, args.out, args.tangent_window, args.closure_window):
        say(f"wrote {path}")
    return 0


def cmd_lab_example(args):
    from bpmpipe.lab.synthetic import RecordSpec, machine_record, write_machine_record

    check_out(args.out, "--out")
    import bpmpipe

    spec = RecordSpec(seed=args.seed)
    write_machine_record(args.out, machine_record(spec), [
        f"synthetic machine record (bpmpipe {bpmpipe.__version__}, "
        "bpmpipe.lab.synthetic.machine_record)", f"{spec}"])
    say(f"wrote {args.out}: a synthetic 1 Hz UCS record (D {spec.diameter * 1e3:g} mm, H "
        f"{spec.height * 1e3:g} mm; load offset, seating travel, toe, noise, a clock step "
        "back and a gap, retraction). Import it with:")
    print(f"bpmpipe lab import {args.out} --out S1.csv --dataset rock.yaml --rock synthetic "
          "--id S1 --test ucs --time time_s:s --load load_kN:kN --displacement stroke_mm:mm "
          "--circumference chain_mm:mm --diameter 50 --length 100 "
          "--machine-compliance 0.0023mm/kN --rate 1Hz")
    return 0


def _window_options(p):
    p.add_argument("--tangent-window", type=float, metavar="FRACTION",
                   help="full width of the tangent-modulus window, a fraction of the peak "
                        "stress (default: the data set's features.tangent_window, else 0.1)")
    p.add_argument("--closure-window", type=float, metavar="FRACTION",
                   help="full width of the crack-closure tangent window (default: the data "
                        "set's features.closure_window, else 0.02)")


def register(sub):
    """Add the ``lab`` commands to the ``bpmpipe`` subparsers ``sub``."""
    lab = sub.add_parser("lab", help="laboratory data sets (format bpmpipe-lab/1)")
    labsub = lab.add_subparsers(dest="lab_command", required=True, parser_class=LabParser)
    show = labsub.add_parser("show", help="print each specimen's results and curve "
                             "features and the mean ± sd per group and test type")
    show.add_argument("data", metavar="DATA", help="lab data set (.yaml)")
    show.add_argument("--json", action="store_true", help="print one JSON object")
    _window_options(show)
    show.set_defaults(func=cmd_lab_show)

    imp = labsub.add_parser(
        "import", help="convert a raw machine record (load, displacement) into a curve "
        "file of the lab data format; prints the specimen entry to paste into a data set")
    imp.add_argument("raw", metavar="RAW", help="raw CSV from the testing machine")
    imp.add_argument("--out", required=True, metavar="FILE", help="curve CSV to write (SI)")
    imp.add_argument("--dataset", metavar="FILE",
                     help="also write the entry into this data set (.yaml; made if absent)")
    imp.add_argument("--rock", help="rock of a new --dataset")
    imp.add_argument("--id", required=True, help="specimen id")
    imp.add_argument("--group", help="rock group of the specimen (lab show pools per group)")
    imp.add_argument("--test", required=True, choices=("ucs", "triaxial", "bts"))
    imp.add_argument("--time", required=True, type=column_spec("time"), metavar="COL:UNIT")
    imp.add_argument("--load", required=True, type=column_spec("force"), metavar="[-]COL:UNIT")
    imp.add_argument("--displacement", required=True, type=column_spec("length"),
                     metavar="[-]COL:UNIT")
    lateral = imp.add_mutually_exclusive_group()
    lateral.add_argument("--lateral", type=column_spec("strain"), metavar="[-]COL:UNIT",
                         help="lateral strain column (a leading '-' flips its sign)")
    lateral.add_argument("--circumference", type=column_spec("length"), metavar="[-]COL:UNIT",
                         help="chain extensometer circumference (change) column: eps_l = "
                              "-(C - C_s) / (pi D)")
    imp.add_argument("--diameter", required=True, type=float, help="in --length-unit")
    imp.add_argument("--length", required=True, type=float,
                     help="height (thickness of a disc) in --length-unit")
    imp.add_argument("--length-unit", default="mm", choices=("m", "cm", "mm", "um", "in"))
    machine = imp.add_mutually_exclusive_group()
    machine.add_argument("--machine-stiffness", metavar="K",
                         help="machine stiffness with its unit, e.g. 435kN/mm (default: "
                              "no compliance correction)")
    machine.add_argument("--machine-compliance", metavar="C",
                         help="machine compliance with its unit, e.g. 0.0023mm/kN")
    seat = imp.add_mutually_exclusive_group()
    seat.add_argument("--from-row", type=int, metavar="N",
                      help="seating point at data row N (0 = first row after the header; "
                           "default: detected)")
    seat.add_argument("--seating-load", metavar="F",
                      help="seating point where the load first reaches F above its offset, "
                           "e.g. 2kN")
    imp.add_argument("--tail-fraction", type=float, default=0.05, metavar="FRACTION",
                     help="cut the tail where the load falls below this fraction of the "
                          "peak (default 0.05; 0: only a reversing ram cuts)")
    imp.add_argument("--rate", metavar="RATE",
                     help="logging rate, e.g. 1Hz: time from the sample index (for a clock "
                          "that steps back)")
    imp.add_argument("--refuse-gaps", action="store_true",
                     help="refuse a record with a logging gap (default: report it, keep it)")
    imp.add_argument("--force", action="store_true",
                     help="import an implausible curve anyway (reported)")
    imp.add_argument("--confining", type=float, metavar="MPA",
                     help="confining stress of a triaxial test, MPa")
    imp.add_argument("--delimiter", default=",", choices=(",", ";", "\t"))
    imp.set_defaults(func=cmd_lab_import)

    plot = labsub.add_parser(
        "plot", help="one PNG per curve (seating point, cut tail, features), an overlay "
        "normalised by peak stress and strain at peak, and the tangent-modulus profiles")
    plot.add_argument("data", metavar="DATA", nargs="+",
                      help="lab data sets (.yaml) and virtual tests' run files (.nc)")
    plot.add_argument("--out", required=True, metavar="DIR", help="folder for the PNGs")
    _window_options(plot)
    plot.set_defaults(func=cmd_lab_plot)

    example = labsub.add_parser(
        "example", help="write a synthetic machine record to try lab import and lab plot on")
    example.add_argument("--out", required=True, metavar="FILE", help="raw CSV to write")
    example.add_argument("--seed", type=int, default=1, help="noise seed (default 1)")
    example.set_defaults(func=cmd_lab_example)
