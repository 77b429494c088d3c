"""``bpmpipe effect``: the effect library (``list``) and its measured signatures
(``signature``, ``additivity``, ``interaction``, the pair signature the diagnosis adds
to a pair's singles, and ``base``, the shared base runs of a campaign's signatures).
See docs/signatures.md.

Every option is checked before any run starts, so bad input (an unknown effect or test,
a level 0 or outside the effect's range, too few seeds) is one line naming the option
and exit 2, with nothing written.
"""

import json
from pathlib import Path

from bpmpipe.cli.options import (
    add_workers_option,
    check_out,
    check_workers,
    print_json,
    say,
)
from bpmpipe.errors import InputError

#: tests and paired seeds of a signature unless given
DEFAULT_TESTS = "ucs"
DEFAULT_SEEDS = 5
#: lab specimens per test ``effect separability`` assumes unless given
DEFAULT_REPLICATES = 3


def register(sub):
    """Add ``bpmpipe effect`` and its subcommands to the parser."""
    parser = sub.add_parser("effect", help="the effect library and its signatures "
                            "(docs/signatures.md)")
    commands = parser.add_subparsers(dest="effect_command", required=True)

    listing = commands.add_parser("list", help="every effect: name, kind, what eta means, "
                                  "its largest level")
    listing.add_argument("--json", action="store_true", help="print one JSON object")
    listing.set_defaults(func=cmd_list)

    signature = commands.add_parser("signature", help="measure an effect's signature on a "
                                    "campaign's calibrated model (netCDF)")
    signature.add_argument("--effect", required=True, metavar="NAME",
                           help="effect name (bpmpipe effect list)")
    signature.add_argument("--levels", required=True, metavar="A,B",
                           help="levels eta > 0, within the effect's range")
    _add_run_options(signature, "signature file to write (.nc)")
    signature.set_defaults(func=cmd_signature)

    pair = commands.add_parser("additivity", help="do two effects' signatures add? joint "
                               "change vs the sum of the singles at one level pair (JSON)")
    pair.add_argument("--effects", required=True, metavar="A,B", help="two effect names")
    pair.add_argument("--levels", required=True, metavar="a,b",
                      help="one level per effect")
    _add_run_options(pair, "result to write (.json)")
    pair.set_defaults(func=cmd_additivity)

    joint = commands.add_parser("interaction", help="measure two physical effects' "
                                "interaction at one level pair: the pair signature the "
                                "diagnosis adds to the sum of the singles' (netCDF)")
    joint.add_argument("--effects", required=True, metavar="A,B",
                       help="two physical effect names")
    joint.add_argument("--levels", required=True, metavar="a,b",
                       help="one level per effect (best: levels of the singles' "
                            "signatures, whose runs are then shared)")
    _add_run_options(joint, "signature file to write (.nc; in the signatures folder as "
                     "A+B.nc, where the diagnosis reads it)")
    joint.set_defaults(func=cmd_interaction)

    show = commands.add_parser("show", help="a signature file as a table: per feature and "
                               "level the change with its 95 %% interval")
    show.add_argument("files", nargs="+", metavar="FILE.nc", help="signature files")
    show.add_argument("--markdown", action="store_true", help="a Markdown table per file")
    show.add_argument("--wide", action="store_true",
                      help="one Markdown table, a column per (file, level): change and "
                           "interval in MPa/GPa, bold where the interval excludes 0")
    show.add_argument("--all", action="store_true",
                      help="also the features that are functions of others")
    show.add_argument("--json", action="store_true", help="one JSON object per file")
    show.set_defaults(func=cmd_show)

    apart = commands.add_parser("separability", help="which physical effects the tests "
                                "tell apart, and which features no effect moves, from a "
                                "folder of signatures (docs/signatures.md)")
    apart.add_argument("folder", metavar="DIR",
                       help="folder of signature files (*.nc): results/<campaign>/signatures")
    apart.add_argument("--replicates", type=int, default=DEFAULT_REPLICATES, metavar="N",
                       help="lab specimens per test the diagnosis would have (default "
                            f"{DEFAULT_REPLICATES}, as the gap benchmark's)")
    apart.add_argument("--markdown", action="store_true", help="Markdown tables")
    apart.add_argument("--plot", metavar="FILE.png", default=None,
                       help="also draw the signature map: every effect's change at each "
                            "level in units of the diagnosis' noise")
    apart.add_argument("--json", action="store_true", help="print one JSON object")
    apart.set_defaults(func=cmd_separability)

    base = commands.add_parser("base", help="the base model's runs every signature of a "
                               "campaign shares (JSON summary)")
    _add_run_options(base, "summary to write (.json)")
    base.set_defaults(func=cmd_base)


def _add_run_options(p, out_help):
    p.add_argument("--campaign", required=True, metavar="DIR",
                   help="campaign results folder (results/<campaign>) with optimum.json")
    p.add_argument("--tests", default=DEFAULT_TESTS, metavar="LIST",
                   help="ucs, bts, triaxial:<sigma_3 in Pa>, comma-separated "
                        f"(default {DEFAULT_TESTS})")
    p.add_argument("--seeds", type=int, default=DEFAULT_SEEDS, metavar="N",
                   help=f"paired seeds (default {DEFAULT_SEEDS}; at least 2)")
    p.add_argument("--first-seed", type=int, default=None, metavar="S",
                   help="fresh seeds S, S+1, ... (default: the campaign's own seeds, "
                        "whose specimens are reused)")
    p.add_argument("--cache", metavar="DIR", default=None,
                   help="folder of the cached runs and specimens (default: the output's "
                        "folder); a rerun reads finished runs from it")
    p.add_argument("--out", required=True, metavar="FILE", help=out_help)
    add_workers_option(p)
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


def cmd_list(args):
    from bpmpipe.effects.registry import EFFECTS

    rows = [{"name": e.name, "kind": e.kind, "meaning": e.meaning, "max_level": e.max_level,
             "reference": e.reference} for e in EFFECTS.values()]
    if args.json:
        print_json({"effects": rows})
        return 0
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        print(f"{r['name']:<{width}}  {r['kind']:<9}  max {r['max_level']:<5g}  {r['meaning']}")
    return 0


#: coverage of the intervals ``effect show`` prints
SHOW_LEVEL = 0.95


def signature_rows(signature, every=False):
    """Per feature and level: the change, its interval (t on determined - 1 df) and
    the base value; the independent features only unless ``every``."""
    import numpy as np
    from scipy import stats

    keep = set(signature.attrs.get("independent", signature.features))
    rows = []
    for j, name in enumerate(signature.features):
        if not every and name not in keep:
            continue
        for k, eta in enumerate(signature.levels):
            n = int(signature.attrs["determined"][k, j]) if "determined" in signature.attrs \
                else signature.seeds
            se = float(np.sqrt(signature.change_cov[k, j, j]))
            half = float(stats.t.ppf(0.5 + 0.5 * SHOW_LEVEL, n - 1)) * se if n >= 2 \
                else float("nan")
            change = float(signature.change[k, j])
            rows.append({"feature": name, "level": float(eta), "base": float(signature.base[j]),
                         "change": change, "low": change - half, "high": change + half,
                         "determined": n})
    return rows


def listed_levels(signature):
    return "eta = " + ", ".join(f"{v:g}" for v in signature.levels)


def _unit_scale(feature):
    """Display unit and scale of a feature: MPa for stresses, GPa for moduli."""
    if not feature.endswith("_pa"):
        return "1", 1.0
    return ("GPa", 1e9) if "young" in feature or "modulus" in feature else ("MPa", 1e6)


def wide_table(signatures, every=False):
    """Markdown lines: per feature (finite base) the change [interval] of every level of
    every signature, bold where the interval excludes 0, "(n)" when fewer seeds
    determine it, "n/d" when none does."""
    import math

    columns, cells, base = [], {}, {}
    for signature in signatures:
        for row in signature_rows(signature, every):
            key = (signature.effect, row["level"])
            if key not in columns:
                columns.append(key)
            cells.setdefault(row["feature"], {})[key] = (row, signature.seeds)
            base[row["feature"]] = row["base"]
    lines = ["| feature (unit) | base | " + " | ".join(f"{e} {v:g}" for e, v in columns)
             + " |", "|---|---|" + "---|" * len(columns)]
    for feature, row in cells.items():
        if not math.isfinite(base[feature]):
            continue
        unit, scale = _unit_scale(feature)
        out = []
        for key in columns:
            r, seeds = row.get(key, (None, 0))
            if r is None or not math.isfinite(r["change"]):
                out.append("n/d")
                continue
            bold = "**" if r["low"] > 0 or r["high"] < 0 else ""
            out.append(f"{bold}{r['change'] / scale:+.3g}{bold} [{r['low'] / scale:+.3g}, "
                       f"{r['high'] / scale:+.3g}]"
                       + (f" ({r['determined']})" if r["determined"] < seeds else ""))
        lines.append(f"| {feature} ({unit}) | {base[feature] / scale:.4g} | "
                     + " | ".join(out) + " |")
    return lines


def cmd_show(args):
    from bpmpipe.effects.signature import read_signature

    if args.wide:
        print("\n".join(wide_table([read_signature(p) for p in args.files], args.all)))
        return 0
    for path in args.files:
        signature = read_signature(path)
        rows = signature_rows(signature, args.all)
        if args.json:
            print_json({"effect": signature.effect, "rows": rows})
            continue
        retuned = signature.attrs.get("retune", {})
        listed = {key: ", ".join(f"{v:.4f}" for v in retuned.get(key, []))
                  for key in ("strength_factor", "modulus_factor")}
        print(f"{signature.effect} ({signature.kind}) at {listed_levels(signature)}, "
              f"{signature.seeds} paired seeds; re-tuned: strengths x {listed['strength_factor']}"
              f", moduli x {listed['modulus_factor']}")
        if args.markdown:
            print("| feature | eta | base | change | 95 % interval | seeds |")
            print("|---|---|---|---|---|---|")
        for r in rows:
            cells = (r["feature"], f"{r['level']:g}", f"{r['base']:.4g}", f"{r['change']:+.3g}",
                     f"[{r['low']:+.3g}, {r['high']:+.3g}]", str(r["determined"]))
            print("| " + " | ".join(cells) + " |" if args.markdown else "  ".join(cells))
    return 0


def unmoved_features(signatures):
    """The independent features with a finite base that no signature of ``signatures``
    moves: at every level the 95 % interval of the change holds 0 (or the change is not
    determined)."""
    import math

    moved, seen = set(), []
    for signature in signatures:
        for row in signature_rows(signature):
            if not math.isfinite(row["base"]):
                continue
            if row["feature"] not in seen:
                seen.append(row["feature"])
            if row["low"] > 0 or row["high"] < 0:
                moved.add(row["feature"])
    return [name for name in seen if name not in moved]


def cmd_separability(args):
    from bpmpipe.effects.registry import PHYSICAL
    from bpmpipe.effects.signature import on_target_signatures
    from bpmpipe.gap.diagnose import TARGET_FEATURES, read_signatures
    from bpmpipe.gap.separability import separability, signature_noise
    from bpmpipe.gap.thresholds import DETECTION_NORM

    if args.replicates < 1:
        raise InputError("--replicates", args.replicates, "at least 1 lab specimen per test")
    if args.plot is not None and Path(args.plot).suffix != ".png":
        raise InputError("--plot", args.plot, "a .png file name")
    if not Path(args.folder).is_dir():
        raise InputError("DIR", args.folder, "a folder of signature files (*.nc)")
    # judged at the largest level each signature holds with its targets, as the
    # diagnosis uses them
    signatures, left_out = on_target_signatures(read_signatures(args.folder))
    # a measured interaction (a+b) is a term of its pair's fit, not an effect to separate
    signatures = [s for s in signatures if "+" not in s.effect]
    physical = [s for s in signatures if s.kind == PHYSICAL]
    if len(physical) < 2:
        raise InputError("DIR", args.folder, "a folder holding the signatures of at least "
                         f"2 physical effects (it has {len(physical)})")
    without = [s.effect for s in physical if "values" not in s.attrs]
    if without:
        raise InputError("DIR", args.folder, "signature files with their per-seed values "
                         f"(those of {', '.join(without)} have none: written by hand?)")
    noise = signature_noise(physical, [s for s in signatures if s.kind != PHYSICAL],
                            args.replicates)
    pairs = separability(physical, noise)
    unmoved = [n for n in unmoved_features(physical) if n not in TARGET_FEATURES]
    if args.plot:
        from bpmpipe.gap.plots import plot_signature_map
        from bpmpipe.gap.where import independent_names

        shown = [n for n in independent_names(list(noise)) if n not in TARGET_FEATURES]
        plot_signature_map(signatures, noise, shown, args.plot)
    if args.json:
        print_json({"folder": str(args.folder), "replicates": args.replicates,
                    "detection_norm": DETECTION_NORM, "unmoved": unmoved,
                    "levels_left_out": left_out, "pairs": pairs})
        return 0
    for note in left_out:
        print(f"{note['what']}: {note['reason']}")
    print("features no physical effect moves (95 % interval holds 0 at every level; "
          f"the targets {', '.join(TARGET_FEATURES)} are held by re-tuning): "
          f"{', '.join(unmoved) or 'none'}")
    sets = [" + ".join(r["tests"]) for r in pairs[0]["by_tests"]] if pairs else []
    if args.markdown:
        print("\n| pair (largest levels) | " + " | ".join(sets) + " | told apart by |")
        print("|---|" + "---|" * (len(sets) + 1))
    for pair in pairs:
        a, b = pair["effects"]
        cells = [f"{r['miss_first']:.1f} / {r['miss_second']:.1f}"
                 + (" apart" if r["told_apart"] else "") for r in pair["by_tests"]]
        by = " + ".join(pair["told_apart_by"]) if pair["told_apart_by"] else "none"
        label = f"{a} {pair['levels'][0]:g}, {b} {pair['levels'][1]:g}"
        if args.markdown:
            print(f"| {label} | " + " | ".join(cells) + f" | {by} |")
        else:
            print(f"{label}: told apart by {by}; misses (norm, {b} mimicking {a} / "
                  f"{a} mimicking {b}; apart at >= {DETECTION_NORM:g}): "
                  + "; ".join(f"{s} {c}" for s, c in zip(sets, cells, strict=True)))
    return 0


def _prepare(args, suffix):
    """Checked options: the calibrated model, seeds, tests, store and output path."""
    from bpmpipe.cli.ranks import one_rank_only
    from bpmpipe.effects.measure import CalibratedModel
    from bpmpipe.effects.runs import check_seeds, parse_tests

    # the runs are serial; N ranks would each repeat every run (Snakemake parallelises
    # over effects instead)
    one_rank_only(f"effect {args.effect_command}")
    check_out(args.out, "--out")
    if Path(args.out).suffix != suffix:
        raise InputError("--out", args.out, f"a {suffix} file name")
    tests = parse_tests(args.tests)
    if args.seeds < 2:
        raise InputError("--seeds", args.seeds, "at least 2 paired seeds (default 5)")
    check_workers(args.workers)
    model = CalibratedModel.from_campaign(args.campaign)
    seeds = check_seeds(model.seeds(args.seeds, args.first_seed))
    cache = args.cache if args.cache is not None else Path(args.out).parent
    store = model.store(cache, None if args.quiet else say, args.workers)
    return model, seeds, tests, store


def _pair_setting(args):
    """The two (effect, level) of ``--effects`` and ``--levels``, checked."""
    from bpmpipe.effects.runs import parse_setting

    setting = parse_setting(args.effects, args.levels)
    if len(setting) != 2:
        raise InputError("--effects", args.effects, "two effect names, comma-separated")
    return setting


def _record(args, model, seeds, tests):
    """What every output records besides the versions."""
    return {"campaign": str(model.layout.root), "tests": ",".join(t.label for t in tests),
            "seed_origin": ("fresh from --first-seed" if args.first_seed is not None
                            else "the campaign's own seeds (its specimens reused)"),
            "pick_json": json.dumps(model.pick, sort_keys=True)}


def cmd_signature(args):
    from bpmpipe.data.provenance import provenance
    from bpmpipe.effects.measure import measure_signature
    from bpmpipe.effects.registry import effect
    from bpmpipe.effects.runs import parse_level
    from bpmpipe.effects.signature import write_signature

    entry = effect(args.effect)
    levels = [parse_level(text) for text in args.levels.split(",")]
    for eta in levels:
        entry.check_level(eta)
    model, seeds, tests, store = _prepare(args, ".nc")
    record = _record(args, model, seeds, tests)
    signature = measure_signature(model, store, entry.name, levels, seeds, tests,
                                  None if args.quiet else say, attrs=record)
    write_signature(signature, args.out, {**provenance(model.params, seed=seeds[0]),
                                          "seed_list": ",".join(map(str, seeds)), **record})
    if not args.quiet:
        say(f"signature {entry.name}: {len(store.simulated)} runs simulated, the rest read "
            f"from {store.root}; wrote {args.out}")
    if args.json:
        print_json({"out": str(args.out), "effect": entry.name,
                    "levels": signature.levels.tolist(), "seeds": seeds,
                    "simulated": len(store.simulated),
                    "retune": signature.attrs["retune"],
                    "change": {f: signature.change[:, j].tolist()
                               for j, f in enumerate(signature.features)}})
    return 0


def cmd_base(args):
    from bpmpipe.data.atomic import write_text_atomic
    from bpmpipe.data.jsonable import plain
    from bpmpipe.data.provenance import provenance
    from bpmpipe.effects.measure import measure_base
    from bpmpipe.effects.runs import feature_names

    model, seeds, tests, store = _prepare(args, ".json")
    base = measure_base(model, store, seeds, tests)
    summary = {"seeds": seeds, "targets": base.targets, "features": feature_names(tests),
               "values": base.values.tolist(), "simulated": len(store.simulated),
               **_record(args, model, seeds, tests),
               "provenance": provenance(model.params, seed=seeds[0])}
    write_text_atomic(args.out, json.dumps(plain(summary), indent=1) + "\n")
    if args.json:
        print_json(summary)
    return 0


def cmd_interaction(args):
    import numpy as np

    from bpmpipe.data.provenance import provenance
    from bpmpipe.effects.measure import measure_interaction
    from bpmpipe.effects.signature import write_signature

    setting = _pair_setting(args)
    model, seeds, tests, store = _prepare(args, ".nc")
    record = _record(args, model, seeds, tests)
    signature = measure_interaction(model, store, setting, seeds, tests, attrs=record)
    write_signature(signature, args.out, {**provenance(model.params, seed=seeds[0]),
                                          "seed_list": ",".join(map(str, seeds)), **record})
    if not args.quiet:
        say(f"interaction {signature.effect} at {args.levels}: {len(store.simulated)} runs "
            f"simulated, the rest read from {store.root}; wrote {args.out}")
    if args.json:
        se = np.sqrt(np.diagonal(signature.change_cov[0]))
        print_json({"out": str(args.out), "effect": signature.effect,
                    "levels": signature.attrs["interaction_levels"], "seeds": seeds,
                    "simulated": len(store.simulated),
                    "interaction": {f: {"change": float(c), "se": float(e)} for f, c, e in
                                    zip(signature.features, signature.change[0], se,
                                        strict=True)}})
    return 0


def cmd_additivity(args):
    from bpmpipe.data.atomic import write_text_atomic
    from bpmpipe.data.jsonable import plain
    from bpmpipe.data.provenance import provenance
    from bpmpipe.effects import retune
    from bpmpipe.effects.additivity import additivity
    from bpmpipe.effects.measure import measure_base
    from bpmpipe.effects.runs import feature_names, measure_setting
    from bpmpipe.effects.signature import independent_flags

    setting = _pair_setting(args)
    model, seeds, tests, store = _prepare(args, ".json")
    base = measure_base(model, store, seeds, tests)
    runs = {}
    # re-tuned as a signature's levels are, so the single effects' runs are theirs
    for key, part in (("first", setting[:1]), ("second", setting[1:]), ("joint", setting)):
        runs[key] = measure_setting(store, model.params, part, seeds, tests,
                                    wanted=base.targets, tolerances=model.tolerances,
                                    probe_seeds=retune.PROBE_SEEDS)
    features = feature_names(tests)
    independent = [f for f, keep in zip(features, independent_flags(features), strict=True)
                   if keep]
    result = additivity(features, independent, base.values, runs["first"].values,
                        runs["second"].values, runs["joint"].values)
    result.update({
        "effects": [name for name, _ in setting], "levels": [eta for _, eta in setting],
        "seeds": seeds, **_record(args, model, seeds, tests),
        "retune": {key: {"strength_factor": r.strength_factor,
                         "modulus_factor": r.modulus_factor,
                         "target_errors": r.target_errors, "rounds": r.rounds}
                   for key, r in runs.items()},
        "provenance": provenance(model.params, seed=seeds[0])})
    write_text_atomic(args.out, json.dumps(plain(result), indent=1) + "\n")
    if not args.quiet:
        verdict = {True: "add", False: "do not add", None: "cannot tell (no feature)"}
        say(f"additivity {args.effects} at {args.levels}: chi^2 {result['chi_square']:.1f} "
            f"on {result['df']} features, sign-flip p {result['p_sign_flip']:.3g}: the "
            f"signatures {verdict[result['additive']]}")
    if args.json:
        print_json(result)
    return 0
