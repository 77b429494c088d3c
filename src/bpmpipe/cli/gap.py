"""``bpmpipe gap`` (the sim-to-real gap of a campaign on lab data), ``bpmpipe
synth-lab`` (pseudo-lab data whose effect is withheld) and ``bpmpipe gap-benchmark``
(the diagnosis scored blind on cases drawn from a seed).  See docs/gap.md.

Options are checked before any run starts: bad input is one line naming the option,
exit 2, nothing written.
"""

from pathlib import Path

from bpmpipe.cli.options import (
    add_workers_option,
    check_out,
    check_workers,
    print_json,
    say,
)
from bpmpipe.errors import InputError
from bpmpipe.gap.benchmark import DEFAULT_SIZES


def register(sub):
    """Add ``bpmpipe gap`` and ``bpmpipe synth-lab`` to the parser."""
    gap = sub.add_parser("gap", help="where a calibrated campaign departs from lab data, "
                         "which effect best explains it, how far it shrinks (docs/gap.md)")
    gap.add_argument("--lab", required=True, metavar="DATA", help="lab data set (.yaml)")
    gap.add_argument("--campaign", required=True, metavar="DIR",
                     help="campaign results folder (results/<campaign>)")
    gap.add_argument("--signatures", metavar="DIR", default=None,
                     help="folder of the library's signature files (default "
                          "<campaign>/signatures, made by `snakemake signatures`)")
    gap.add_argument("--out", required=True, metavar="DIR",
                     help="folder for gap.json, gap.html, gap_map.png, "
                          "overlay_<test>.png and the runs")
    gap.add_argument("--seeds", type=int, default=5, metavar="N",
                     help="fresh packings of the model (default 5)")
    gap.add_argument("--seed", type=int, default=0, metavar="S",
                     help="seed of the bootstraps (default 0)")
    add_workers_option(gap)
    gap.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    gap.add_argument("--json", action="store_true", help="print gap.json on stdout")
    gap.set_defaults(func=cmd_gap)

    synth = sub.add_parser("synth-lab", help="pseudo-lab data of a campaign's model with "
                           "hidden mechanisms; the answer key written apart")
    synth.add_argument("--campaign", required=True, metavar="DIR",
                       help="campaign results folder (results/<campaign>)")
    synth.add_argument("--effect", action="append", default=[], metavar="NAME",
                       help="a mechanism (repeat for a pair); none: a control")
    synth.add_argument("--level", action="append", default=[], type=float, metavar="X",
                       help="its level eta (one per --effect)")
    synth.add_argument("--tests", default="ucs,bts", metavar="LIST",
                       help="ucs, bts, triaxial:<sigma_3 in Pa>, comma-separated")
    synth.add_argument("--replicates", type=int, default=3, metavar="N",
                       help="specimens per test (default 3)")
    synth.add_argument("--seed", type=int, required=True, metavar="S",
                       help="chooses the packings and the noise")
    synth.add_argument("--resolution", type=float, default=None, metavar="R",
                       help="specimen resolution (default the campaign's / 1.1)")
    synth.add_argument("--raw", action="store_true",
                       help="UCS and triaxial curves logged through a testing machine and "
                            "brought in by the importer of `bpmpipe lab import`")
    synth.add_argument("--out", required=True, metavar="DATA", help="data set to write (.yaml)")
    synth.add_argument("--key", required=True, metavar="FILE",
                       help="answer key to write (.json), outside the data set's folder")
    synth.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    synth.set_defaults(func=cmd_synth_lab)

    bench = sub.add_parser("gap-benchmark", help="the gap diagnosis scored blind on "
                           "pseudo-lab cases drawn from a seed (resumable; docs/gap.md)")
    bench.add_argument("--campaign", required=True, metavar="DIR",
                       help="campaign results folder (results/<campaign>)")
    bench.add_argument("--signatures", metavar="DIR", default=None,
                       help="folder of the library's signature files (default "
                            "<campaign>/signatures)")
    bench.add_argument("--seed", type=int, required=True, metavar="S",
                       help="draws the cases (fixed by S alone)")
    bench.add_argument("--out", required=True, metavar="DIR",
                       help="benchmark folder (plan, key, data, diagnoses, scores)")
    for option, help_text in (("effect-cases", "cases with library effects"),
                              ("pairs", "of which pairs of effects"),
                              ("controls", "cases with no effect"),
                              ("out-of-library", "cases with a mechanism the library "
                                                 "lacks")):
        name = option.replace("-", "_")
        bench.add_argument(f"--{option}", type=int, default=None, metavar="N",
                           help=f"{help_text} (default {DEFAULT_SIZES[name]})")
    bench.add_argument("--replicates", type=int, default=3, metavar="N",
                       help="lab specimens per test of each case (default 3)")
    bench.add_argument("--seeds", type=int, default=5, metavar="N",
                       help="fresh packings of the diagnosing model (default 5)")
    bench.add_argument("--own-resolution", action="store_true",
                       help="make the data at the campaign's own resolution (what the "
                            "model mismatch costs, compared with the default)")
    step = bench.add_mutually_exclusive_group()
    step.add_argument("--plan-only", action="store_true",
                      help="draw the cases and write the plan and key, then stop")
    step.add_argument("--case", metavar="ID", default=None,
                      help="make and diagnose one planned case (c000, ...), then stop")
    step.add_argument("--score-only", action="store_true",
                      help="score the cases diagnosed so far")
    bench.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    bench.add_argument("--json", action="store_true",
                       help="print the scores as one JSON object")
    bench.set_defaults(func=cmd_gap_benchmark)


def cmd_gap(args):
    from bpmpipe.effects.measure import CalibratedModel
    from bpmpipe.gap.diagnose import diagnose, read_signatures

    if args.seeds < 2:
        raise InputError("--seeds", args.seeds, "at least 2 fresh packings")
    check_workers(args.workers)
    if not Path(args.lab).is_file():
        raise InputError("--lab", args.lab, "an existing lab data set (.yaml)")
    model = CalibratedModel.from_campaign(args.campaign)
    folder = Path(args.signatures) if args.signatures else model.layout.root / "signatures"
    signatures = read_signatures(folder) if folder.is_dir() else []
    result = diagnose(args.lab, model, signatures, args.out, seeds=args.seeds,
                      seed=args.seed, progress=None if args.quiet else say,
                      workers=args.workers)
    if not args.quiet:
        say(f"gap: verdict {result['verdict']}; wrote {Path(args.out) / 'gap.json'}")
    if args.json:
        print_json(result)
    return 0


def cmd_synth_lab(args):
    from bpmpipe.effects.measure import CalibratedModel
    from bpmpipe.effects.runs import parse_tests
    from bpmpipe.gap.synth import check_key_path, mechanism, synth_lab, synth_seeds

    if len(args.effect) != len(args.level):
        raise InputError("--level", args.level, f"one level per --effect ({len(args.effect)})")
    for name, eta in zip(args.effect, args.level, strict=True):
        mechanism(name).check_level(eta)
        if eta == 0:
            raise InputError("--level", eta, "> 0 (leave the effect out for a control)")
    if len(set(args.effect)) != len(args.effect):
        raise InputError("--effect", ",".join(args.effect), "each mechanism once")
    tests = parse_tests(args.tests)
    synth_seeds(args.seed, args.replicates)
    check_out(args.out, "--out")
    check_out(args.key, "--key")
    check_key_path(args.key, args.out)
    model = CalibratedModel.from_campaign(args.campaign)
    synth_lab(model, list(zip(args.effect, args.level, strict=True)), tests,
              replicates=args.replicates, seed=args.seed, out=args.out, key=args.key,
              resolution=args.resolution, raw=args.raw, progress=None if args.quiet else say)
    return 0


def cmd_gap_benchmark(args):
    from bpmpipe.effects.measure import CalibratedModel
    from bpmpipe.gap import benchmark
    from bpmpipe.gap.confusion import confusion_text
    from bpmpipe.gap.diagnose import read_signatures

    for option in ("replicates", "seeds"):
        if getattr(args, option) < (1 if option == "replicates" else 2):
            raise InputError(f"--{option}", getattr(args, option),
                             "at least 1" if option == "replicates" else "at least 2")
    if args.seed < 0:
        raise InputError("--seed", args.seed, ">= 0")
    progress = None if args.quiet else say
    if args.score_only:
        scores = benchmark.score_benchmark(args.out)
    else:
        model = CalibratedModel.from_campaign(args.campaign)
        folder = Path(args.signatures) if args.signatures else \
            model.layout.root / "signatures"
        if not folder.is_dir():
            raise InputError("--signatures", str(folder), "a folder of signature files "
                             "(`make signatures` writes <campaign>/signatures)")
        signatures = read_signatures(folder)
        sizes = {name: getattr(args, name) for name in DEFAULT_SIZES}
        if args.plan_only or args.case:
            layout = benchmark.BenchmarkLayout(Path(args.out))
            if not layout.plan.exists():
                benchmark.plan(model, signatures, args.out, seed=args.seed,
                               replicates=args.replicates, seeds=args.seeds,
                               own_resolution=args.own_resolution, progress=progress,
                               **sizes)
            if args.case:
                benchmark.run_case(model, signatures, args.out, args.case,
                                   progress=progress)
            return 0
        scores = benchmark.run_benchmark(
            model, signatures, args.out, seed=args.seed, replicates=args.replicates,
            seeds=args.seeds, own_resolution=args.own_resolution, progress=progress,
            **sizes)
    if args.json:
        print_json(scores)
    else:
        print(confusion_text(scores["confusion"]))
        low, high = scores["top1_wilson95"]
        print(f"top-1 {scores['top1_accuracy']:.3f} (Wilson 95 % {low:.3f}-{high:.3f}) "
              f"over {scores['effect_cases']} effect cases; false alarms "
              f"{scores['false_alarm_rate']:.3f} over {scores['controls']} controls; "
              f"unexplained {scores['unexplained_rate']:.3f} over "
              f"{scores['out_of_library']} out-of-library cases; eta coverage "
              f"{scores['eta_coverage']:.3f} (n {scores['eta_coverage_n']}); median "
              f"held-out shrink {scores['median_shrink']} (runner-up "
              f"{scores['median_runner_up_shrink']}); wall {scores['wall_s']:.0f} s")
    return 0
