"""The campaign subcommands of ``bpmpipe`` (what the Snakemake rules run).

:func:`register` adds them to the ``bpmpipe`` parser; each sets ``func`` to a function
of the parsed arguments that returns the exit code.  Stage commands read exactly
the files given on their command line (the rule's ``{input}``) and write the files given
(``{output}``; a stage with many outputs is given one, and writes the others beside it as
:class:`~bpmpipe.campaign.layout.CampaignLayout` names them), so the Snakemake DAG knows
what every step reads.  Their options carry the parts of the configuration the stage
depends on, so Snakemake reruns a stage exactly when those change.  ``runs`` and
``status`` take the campaign folder (``results/<campaign>``) and look at whatever is
in it; ``run`` starts the campaign (:mod:`bpmpipe.campaign.launch`).  Bad input raises
:class:`~bpmpipe.errors.InputError` or :class:`~bpmpipe.errors.FileInputError` (exit
code 2 from the ``bpmpipe`` entry point).
"""

import argparse
import json
import sys
from pathlib import Path

import yaml

from bpmpipe.campaign import launch
from bpmpipe.campaign.layout import (
    BASE_TEST,
    DERIVED_RESPONSES,
    OTHER_TESTS,
    RESPONSES,
    TEST_RESPONSES,
    TEST_SHAPES,
    CampaignLayout,
    failure_record,
)
from bpmpipe.data.atomic import write_text_atomic
from bpmpipe.errors import FileInputError, InputError


def register(subparsers):
    """Add the campaign subcommands to the ``bpmpipe`` subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers()``; the caller runs ``args.func(args)``.
    """
    raw = argparse.RawDescriptionHelpFormatter

    def stage(name, help_text, func, description=None):
        parser = subparsers.add_parser(name, help=help_text, description=description or
                                       help_text, formatter_class=raw)
        parser.add_argument("campaign_dir", metavar="CAMPAIGN_DIR",
                            help="the campaign folder, results/<campaign>")
        parser.set_defaults(func=func)
        return parser

    p = subparsers.add_parser(
        "write-config", formatter_class=raw,
        help="write a configuration mapping given as JSON to a YAML file",
        description="Write a mapping (JSON text) to a YAML file, atomically.  The campaign "
                    "stores the parts of its configuration that a stage depends on this way "
                    "(config/physics.yaml, config/specimen.yaml, config/campaign.yaml).")
    p.add_argument("--json", required=True, metavar="TEXT", help="the mapping, as JSON")
    p.add_argument("--out", required=True, metavar="FILE", help="YAML file to write")
    p.set_defaults(func=cmd_write_config)

    def command(name, help_text, func, description=None):
        parser = subparsers.add_parser(name, help=help_text, description=description or
                                       help_text, formatter_class=raw)
        parser.set_defaults(func=func)
        return parser

    p = command("design", "write the CCD table of a campaign (design.csv)", cmd_design)
    p.add_argument("--out", required=True, metavar="FILE", help="design table to write")
    p.add_argument("--factor", action="append", required=True, type=_factor_range,
                   metavar="NAME=LOW:HIGH",
                   help="a factor and its range in natural units (SI; angles in degrees), "
                        "e.g. bond.cohesion=1e8:2.5e8; repeat per factor, in design order")
    p.add_argument("--fraction", choices=("full", "half"), default="half",
                   help="factorial core: full 2^k or half 2^(k-1) (default half)")
    p.add_argument("--alpha", default="rotatable",
                   choices=("rotatable", "orthogonal", "face-centred", "face-centered"),
                   help="axial-distance rule (default rotatable)")
    p.add_argument("--levels", choices=("factorial", "axial"), default="axial",
                   help="LOW:HIGH are the coded -1/+1 levels (factorial) or the -alpha/+alpha "
                        "extremes (axial, default)")
    p.add_argument("--center-points", type=int, default=6, metavar="N",
                   help="centre replicates (default 6)")
    p.add_argument("--base-seed", type=int, default=1, metavar="S",
                   help="packing seed of the factorial core (default 1)")
    p.add_argument("--blocks", type=int, default=1, metavar="B",
                   help="packings carrying the factorial and axial runs, each with a centre "
                        "run: factorial core on S, axial pairs spread over S+1..S+B-1; the "
                        "other centre runs on fresh seeds (default 1)")
    p.add_argument("--shared-centre-seed", action="store_true",
                   help="put the centre replicates on the base seed too (no pure error)")

    p = subparsers.add_parser(
        "simulate", formatter_class=raw,
        help="one virtual test of a campaign (UCS, BTS or triaxial), its outcome recorded",
        description="Run `bpmpipe ucs`, `bts` or `triaxial` (under MPI_LAUNCHER -n RANKS "
                    "when RANKS > 1) and "
                    "record the outcome: a run file when done; a failure run file (status "
                    "failed, exit code, message) when the simulation fails (exit 3), so the "
                    "campaign goes on; otherwise <out>.failed.json and a non-zero exit, so "
                    "the run is retried when the campaign is run again.")
    p.add_argument("--config", required=True, metavar="FILE",
                   help="physics configuration (config/physics.yaml)")
    p.add_argument("--specimen", required=True, metavar="FILE", help="specimen file")
    p.add_argument("--seed", required=True, type=int, metavar="S",
                   help="packing seed of the specimen (recorded as specimen.seed)")
    p.add_argument("--set", action="append", type=_set_pair, default=[], metavar="KEY=VALUE",
                   help="a per-run parameter by dotted name in SI units (angles in degrees), "
                        "e.g. bond.cohesion=1.5e8; repeatable")
    p.add_argument("--out", required=True, metavar="FILE", help="run file to write (.nc)")
    p.add_argument("--ranks", type=int, default=1, metavar="N",
                   help="MPI ranks of the test (default 1: no launcher)")
    p.add_argument("--mpi-launcher", default="mpiexec", metavar="CMD",
                   help="MPI launcher used when RANKS > 1 (default mpiexec)")
    p.add_argument("--label", metavar="TEXT", help="run id for messages (default: file name)")
    p.add_argument("--test", choices=tuple(TEST_RESPONSES), default=BASE_TEST,
                   help="the virtual test (default ucs; bts needs a disc specimen; triaxial "
                        "runs at the config's test.confining_stress)")
    p.set_defaults(func=cmd_simulate)

    p = command("collect", "gather the design runs into one dataset (campaign.nc)",
                cmd_collect)
    p.add_argument("--design", required=True, metavar="FILE", help="design table (design.csv)")
    p.add_argument("--runs", required=True, nargs="+", metavar="FILE",
                   help="the run file of every design run (runs/<run id>.nc; a failed "
                        "simulation's failure run file counts)")
    for test in OTHER_TESTS:
        p.add_argument(f"--{test}-runs", nargs="+", default=[], metavar="FILE",
                       help=f"the {test} test of every design run (runs/{test}/<run id>.nc), "
                            "when the campaign runs one (design.tests)")
    p.add_argument("--out", required=True, metavar="FILE", help="dataset to write "
                   "(<campaign>/campaign.nc; the campaign is named after its folder)")
    p.add_argument("--strain-points", type=int, default=201, metavar="N",
                   help="points of the common axial-strain grid of the curves (default 201)")

    for name, help_text, func in (
        ("fit", "fit the response surfaces (tables, models, fit figures)", cmd_fit),
        ("sensitivity", "standardized effects, effect and contour plots, factor importance",
         cmd_sensitivity),
    ):
        p = command(name, help_text, func)
        p.add_argument("--dataset", required=True, metavar="FILE",
                       help="campaign dataset (campaign.nc)")
        p.add_argument("--summary", required=True, metavar="FILE",
                       help=f"summary to write ({name}/summary.json); the other outputs are "
                            "written beside it, named as the campaign layout names them")
        p.add_argument("--transform", action="append", type=_response_value(str), default=[],
                       metavar="RESPONSE=NAME",
                       help="response transform: none, log or boxcox; responses "
                            + ", ".join(RESPONSES) + " (default none)")
        p.add_argument("--no-eliminate", action="store_true",
                       help="keep the full quadratic model (no backward elimination)")
        p.add_argument("--p-to-remove", type=float, default=0.05, metavar="P",
                       help="elimination threshold p-value, in (0, 1) (default 0.05)")
        p.add_argument("--derived", action="append", default=[],
                       choices=tuple(DERIVED_RESPONSES), metavar="RESPONSE",
                       help="a derived response to fit too, e.g. ci_ratio (sigma_ci / UCS; a "
                            "campaign fits it when it is a target); repeatable")

    p = command("optimize", "calibrate: factor settings that hit the targets (optimum.json)",
                cmd_optimize)
    p.add_argument("--design", required=True, metavar="FILE", help="design table (design.csv)")
    p.add_argument("--models", required=True, nargs="+", metavar="FILE",
                   help="the response surfaces, one per response (models/<response>.json)")
    p.add_argument("--out", required=True, metavar="FILE", help="optimum.json to write")
    p.add_argument("--family", required=True, metavar="FILE", help="family.csv to write")
    p.add_argument("--target", action="append", required=True,
                   type=_response_value(float), metavar="RESPONSE=VALUE",
                   help="lab target: ucs=<Pa>, young=<Pa>, poisson=<1>; repeatable")
    p.add_argument("--weight", action="append", type=_response_value(float), default=[],
                   metavar="RESPONSE=W", help="weight of a target (default 1)")
    p.add_argument("--target-sd", action="append", type=_response_value(float), default=[],
                   metavar="RESPONSE=SD",
                   help="lab sd of a target: its residual is scaled by it, a miss by more is "
                        "a conflict (default: relative errors, no conflict test)")
    p.add_argument("--diagnostic", action="append", type=_set_pair, default=[],
                   metavar="FEATURE=VALUE",
                   help="a lab feature not fitted, recorded in the split for the gap "
                        "diagnosis; repeatable")
    p.add_argument("--validation-tolerance", action="append", type=_response_value(float),
                   default=[], metavar="RESPONSE=T",
                   help="equivalence margin / target of the validation, e.g. ucs=0.05")
    p.add_argument("--replicates", default=None, metavar="N|power",
                   help="validation seeds of the pick: a number, or `power` (the fewest "
                        "whose equivalence test has --power); none: no validation plan")
    p.add_argument("--validation-seeds", nargs="*", type=int, default=[], metavar="S",
                   help="the fresh seeds reserved for validation, in order")
    p.add_argument("--power", type=float, default=0.8, metavar="P",
                   help="power the validation is sized for (default 0.8)")
    p.add_argument("--alpha", type=float, default=0.05, metavar="A",
                   help="level of each one-sided test of the equivalence test (default 0.05)")
    p.add_argument("--extreme-replicates", type=int, default=0, metavar="N",
                   help="validation seeds of each of the family's two extremes (default 0: "
                        "not validated)")
    p.add_argument("--rule", default="closest-to-centre",
                   help="choice among the family: closest-to-centre, min-<factor>, "
                        "max-<factor> (default closest-to-centre)")
    p.add_argument("--search", choices=("factorial", "axial"), default="factorial",
                   help="search box: coded -1..+1 (factorial, default) or -alpha..+alpha")
    p.add_argument("--tolerance", type=float, default=1e-3, metavar="T",
                   help="largest relative error that counts as a hit (default 0.001)")
    p.add_argument("--starts", type=int, default=32, metavar="N",
                   help="optimiser starts (default 32)")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="seed of the Latin-hypercube starts (default 0)")
    p.add_argument("--level", type=float, default=0.95, metavar="L",
                   help="coverage of the prediction intervals (default 0.95)")

    p = command("validate", "compare validation runs with the prediction (validation.json)",
                cmd_validate)
    p.add_argument("--optimum", required=True, metavar="FILE", help="optimum.json")
    p.add_argument("--models", required=True, nargs="+", metavar="FILE",
                   help="the response surfaces, one per response (models/<response>.json)")
    p.add_argument("--seeds", nargs="*", type=int, default=[], metavar="S",
                   help="seeds of the validation runs (none when the targets were not "
                        "reachable)")
    p.add_argument("--runs", nargs="*", default=[], metavar="FILE",
                   help="the validation run of each seed of --seeds, in the same order")
    for test in OTHER_TESTS:
        p.add_argument(f"--{test}-runs", nargs="*", default=[], metavar="FILE",
                       help=f"the {test} test of each seed of --seeds, in the same order, "
                            "when the campaign runs one (design.tests)")
    p.add_argument("--dataset", metavar="FILE",
                   help="campaign dataset (campaign.nc): refit the surfaces with the "
                        "validation runs added")
    p.add_argument("--extreme-runs", nargs="*", default=[], metavar="FILE",
                   help="the validation runs of the family's two extremes, in the order of "
                        "the plan in optimum.json (low then high, each over its seeds)")
    p.add_argument("--out", required=True, metavar="FILE", help="validation.json to write")
    p.add_argument("--tolerance", action="append", type=_response_value(float), default=[],
                   metavar="RESPONSE=T",
                   help="acceptance bound on |mean / target - 1|, e.g. ucs=0.05")
    p.add_argument("--alpha", type=float, default=0.05, metavar="A",
                   help="level of each one-sided test of the equivalence test (default 0.05)")
    p.add_argument("--power", type=float, default=0.8, metavar="P",
                   help="power the number of validation seeds is sized for (default 0.8)")

    p = command("report", "write the self-contained HTML report (report.html)", cmd_report,
                description="Write the report.  --inputs are exactly the files it reads "
                            "(bpmpipe.campaign.report.report_inputs lists them for the "
                            "campaign folder of --out and the validation seeds); any other "
                            "list is an error.")
    p.add_argument("--out", required=True, metavar="FILE", help="<campaign>/report.html")
    p.add_argument("--seeds", nargs="*", type=int, default=[], metavar="S",
                   help="seeds of the validation runs (none when the targets were not "
                        "reachable)")
    p.add_argument("--inputs", required=True, nargs="+", metavar="FILE",
                   help="every file the report reads")

    p = stage("runs", "list every run: id, point type, factors, status, UCS [MPa], "
                      "E [GPa], nu, wall time [s]", cmd_runs)
    p.add_argument("--format", choices=("table", "csv", "json"), default="table",
                   help="output format (default table)")

    p = stage("status", "how much of a campaign is done, what failed, what remains",
              cmd_status)
    p.add_argument("--json", action="store_true", help="print one JSON object")

    p = command("init", "write a campaign config for a rock from its lab data", cmd_init,
                description="Write a commented campaign config (merged over "
                            "config/config.yaml) whose factor ranges are centred on the lab "
                            "targets by the model's measured scaling (UCS ~ k1 sigma_c, "
                            "E ~ k2 E_bar; bpmpipe.campaign.rockconfig).  UCS and E are the "
                            "targets (--targets adds poisson, ci_ratio, bts or sigma1; bts "
                            "and sigma1 add a Brazilian or triaxial test to every design "
                            "run); every other lab feature is "
                            "diagnostic.  Run it with `python -m bpmpipe.campaign run "
                            "--configfile OUT`.")
    p.add_argument("--lab", required=True, metavar="FILE",
                   help="lab data set (format bpmpipe-lab/1, e.g. config/lab/lac_du_bonnet.yaml)")
    p.add_argument("--out", required=True, metavar="FILE", help="campaign config to write")
    p.add_argument("--name", metavar="NAME", help="campaign name (default: from the rock)")
    p.add_argument("--size", choices=("default", "ci"), default="default",
                   help="specimen size of the scaling; ci also writes the CI size's settings "
                        "(run with --workflow-profile profiles/ci)")
    p.add_argument("--scaling", type=_scaling, metavar="K1,K2",
                   help="UCS/sigma_c and E/E_bar instead of the measured ones of --size")
    p.add_argument("--targets", type=lambda text: [t for t in text.split(",") if t],
                   default=["ucs", "young"], metavar="NAMES",
                   help="comma-separated features to fit (default ucs,young; may add poisson, "
                        "ci_ratio, bts and sigma1, the triaxial peak)")
    p.add_argument("--force", action="store_true", help="overwrite OUT")

    p = command("run", "run the campaign (Snakemake), one at a time in this folder",
                cmd_run, description=launch.__doc__)
    p.add_argument("snakemake_args", nargs=argparse.REMAINDER, metavar="SNAKEMAKE_ARGUMENTS",
                   help="passed on to Snakemake, e.g. --workflow-profile profiles/ci (after "
                        "`--` when the first is an option: `bpmpipe run -- -j 2`; "
                        "`python -m bpmpipe.campaign run` needs no `--`)")


def cmd_write_config(args):
    """Write ``--json`` as YAML to ``--out``."""
    try:
        mapping = json.loads(args.json)
    except ValueError as error:
        raise InputError("--json", args.json, f"JSON text ({error})") from None
    if not isinstance(mapping, dict):
        raise InputError("--json", args.json, "a JSON object")
    text = ("# written by `bpmpipe write-config` from the campaign configuration; "
            "do not edit\n" + yaml.safe_dump(mapping, sort_keys=False))
    write_text_atomic(args.out, text)
    return 0


def cmd_design(args):
    """Write ``design.csv``."""
    from bpmpipe.campaign.design import design_table, write_design

    factors = dict(args.factor)
    if len(factors) != len(args.factor):
        raise InputError("--factor", [name for name, _ in args.factor], "each factor once")
    table = design_table(factors, fraction=args.fraction, alpha=args.alpha, levels=args.levels,
                         center_points=args.center_points, base_seed=args.base_seed,
                         centre_replicate_seeds=not args.shared_centre_seed,
                         blocks=args.blocks)
    write_design(table, args.out)
    print(f"design: {len(table)} runs -> {args.out}", file=sys.stderr)
    return 0


def cmd_simulate(args):
    """One virtual test with its outcome recorded."""
    from bpmpipe.campaign.simulate import run_parameters_of, run_test, virtual_test_command

    if args.ranks < 1:
        raise InputError("--ranks", args.ranks, "a whole number >= 1")
    settings = dict(args.set)
    settings["specimen.seed"] = args.seed
    if args.test != BASE_TEST:  # the physics file's shape is the UCS test's
        settings["specimen.shape"] = TEST_SHAPES[args.test]
    params = run_parameters_of(args.config, settings)
    command = virtual_test_command(config=args.config, specimen=args.specimen,
                                   settings=settings, out=args.out, ranks=args.ranks,
                                   launcher=args.mpi_launcher, test=args.test)
    return run_test(command, out=args.out, failure_record=failure_record(args.out),
                    params=params, seed=args.seed, ranks=args.ranks,
                    label=args.label or Path(args.out).stem, test=args.test)


def cmd_collect(args):
    """Write ``campaign.nc``."""
    from bpmpipe.campaign.collect import collect_runs, write_dataset
    from bpmpipe.campaign.design import read_design

    design = read_design(args.design)

    def by_run_id(option, files):
        paths = {}
        for path in files:
            run_id = Path(path).stem
            if run_id in paths or run_id not in set(design["run_id"]):
                raise InputError(option, path, "one run file per design run, named "
                                 "<run id>.nc (a run id of the design, once)")
            paths[run_id] = path
        return paths

    test_runs = {test: by_run_id(f"--{test}-runs", getattr(args, f"{test}_runs"))
                 for test in OTHER_TESTS if getattr(args, f"{test}_runs")}
    dataset = collect_runs(design, by_run_id("--runs", args.runs),
                           campaign=Path(args.out).absolute().parent.name,
                           strain_points=args.strain_points, test_runs=test_runs)
    write_dataset(dataset, args.out)
    failed = int((dataset["status"] != "done").sum())
    print(f"collect: {dataset.sizes['run']} runs ({failed} failed) -> {args.out}",
          file=sys.stderr)
    return 0


def _fits(args, summary):
    """The fits of ``--dataset``, and the layout that names ``--summary`` ``summary``."""
    from bpmpipe.campaign.collect import read_dataset
    from bpmpipe.campaign.fit import fit_campaign

    layout = CampaignLayout.containing(args.summary, summary)
    dataset = read_dataset(args.dataset)
    fits = fit_campaign(dataset, transforms=dict(args.transform),
                        eliminate=not args.no_eliminate, p_to_remove=args.p_to_remove,
                        derived=args.derived)
    return layout, fits


def cmd_fit(args):
    """Write the fit tables, model files, fit figures and ``fit/summary.json``."""
    from bpmpipe.campaign.fit import write_fit_outputs

    layout, fits = _fits(args, "fit_summary")
    summary = write_fit_outputs(fits, layout)
    for response, entry in summary.items():
        stats = entry["statistics"]
        print(f"fit {response}: R2 {stats['r_squared']:.4f}, adj {stats['adj_r_squared']:.4f}, "
              f"pred {stats['pred_r_squared']}, {stats['n_terms']} terms, "
              f"{len(entry['excluded_runs'])} runs left out", file=sys.stderr)
    return 0


def cmd_sensitivity(args):
    """Write the sensitivity figures, effect tables and ``sensitivity/summary.json``."""
    from bpmpipe.campaign.fit import write_sensitivity_outputs

    layout, fits = _fits(args, "sensitivity_summary")
    summary = write_sensitivity_outputs(fits, layout)
    for response, entry in summary.items():
        if "seed_paper" in entry:
            print(f"sensitivity: {entry['seed_paper']['statement']}", file=sys.stderr)
        else:
            top = entry["ranked_factors"][0]
            print(f"sensitivity {response}: strongest {top['factor']} (|t| {top['abs_t']:.3g})",
                  file=sys.stderr)
    return 0


def cmd_optimize(args):
    """Write ``optimum.json`` and ``family.csv``."""
    from bpmpipe.campaign.optimize import optimize_campaign, write_optimum

    plan = None
    if args.replicates is not None:
        replicates = args.replicates if args.replicates == "power" else _whole(
            "--replicates", args.replicates)
        plan = {"tolerances": dict(args.validation_tolerance), "replicates": replicates,
                "seeds": args.validation_seeds, "power": args.power, "alpha": args.alpha,
                "extremes": args.extreme_replicates > 0,
                "extreme_replicates": args.extreme_replicates}
    record = optimize_campaign(args.models, args.design, targets=dict(args.target),
                               weights=dict(args.weight), target_sd=dict(args.target_sd),
                               diagnostic={k: float(v) for k, v in args.diagnostic},
                               rule=args.rule, search=args.search,
                               tolerance=args.tolerance, starts=args.starts, seed=args.seed,
                               level=args.level, plan=plan)
    write_optimum(record, args.family, args.out)
    print(f"optimize: {record['message']}", file=sys.stderr)
    return 0


def cmd_validate(args):
    """Write ``validation.json``."""
    from bpmpipe.campaign.optimize import read_models
    from bpmpipe.campaign.validate import validation_summary

    if len(args.runs) != len(args.seeds) or len(set(args.seeds)) != len(args.seeds):
        raise InputError("--runs", " ".join(args.runs),
                         f"one run file per seed of --seeds ({len(args.seeds)} distinct)")
    runs = {seed: [(BASE_TEST, path)] for seed, path in zip(args.seeds, args.runs, strict=True)}
    for test in OTHER_TESTS:
        paths = getattr(args, f"{test}_runs")
        if paths and len(paths) != len(args.seeds):
            raise InputError(f"--{test}-runs", " ".join(paths),
                             f"one {test} run file per seed of --seeds ({len(args.seeds)})")
        for seed, path in zip(args.seeds if paths else [], paths, strict=True):
            runs[seed].append((test, path))
    models = read_models(args.models)
    dataset = None
    if args.dataset:
        from bpmpipe.campaign.collect import read_dataset

        dataset = read_dataset(args.dataset)
    summary = validation_summary(args.optimum, runs, dict(args.tolerance), models,
                                 alpha=args.alpha, power=args.power,
                                 extreme_runs=args.extreme_runs, dataset=dataset)
    write_text_atomic(args.out, json.dumps(summary, indent=2) + "\n")
    if not summary["validated"]:
        print(f"validate: not validated: {summary['reason']}", file=sys.stderr)
    for response, entry in summary["responses"].items():
        print(f"validate {response}: predicted {entry['predicted']:.4g}, mean "
              f"{entry['mean']}, relative error to target {entry['relative_error']}, "
              f"within tolerance {entry['within_tolerance']}, equivalence (TOST) "
              f"{entry['equivalent']}, seeds its power needs {entry['replicates_for_power']}",
              file=sys.stderr)
    return 0


def cmd_report(args):
    """Write ``report.html``."""
    from bpmpipe.campaign.report import recorded_responses, report_input_files, write_report

    layout = CampaignLayout.containing(args.out, "report")
    expected = report_input_files(layout, args.seeds, recorded_responses(layout))
    given = {str(Path(path)) for path in args.inputs}
    if given != {str(Path(path)) for path in expected}:
        missing = sorted(set(map(str, expected)) - given)
        extra = sorted(given - set(map(str, expected)))
        raise InputError("--inputs", f"missing {missing}, unexpected {extra}",
                         "exactly the files the report reads (report_inputs)")
    write_report(layout, args.seeds, args.out)
    print(f"report: {args.out}", file=sys.stderr)
    return 0


def cmd_init(args):
    """Write a campaign config for the rock of ``--lab``."""
    from bpmpipe.campaign.rockconfig import write_rock_config

    write_rock_config(args.lab, args.out, force=args.force, name=args.name, size=args.size,
                      scaling=args.scaling, targets=args.targets)
    print(f"init: campaign config -> {args.out}; run it with "
          f"`python -m bpmpipe.campaign run --configfile {args.out}`"
          + (" --workflow-profile profiles/ci" if args.size == "ci" else ""), file=sys.stderr)
    return 0


def _scaling(text):
    """``K1,K2`` of ``--scaling``."""
    try:
        k1, k2 = (float(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected K1,K2 (two numbers), got {text!r}") from None
    return k1, k2


def cmd_run(args):
    """Run the campaign's Snakemake under the folder's campaign lock."""
    arguments = list(args.snakemake_args)
    if arguments[:1] == ["--"]:
        arguments = arguments[1:]
    return launch.launch(arguments)


def cmd_runs(args):
    """Print every run of a campaign."""
    from bpmpipe.campaign.tracking import format_run_table, run_table

    table = run_table(args.campaign_dir)
    if args.format == "csv":
        print(table.to_csv(index=False), end="")
    elif args.format == "json":
        print(table.to_json(orient="records"))
    else:
        print(format_run_table(table))
    return 0


def cmd_status(args):
    """Print how much of a campaign is done."""
    from bpmpipe.campaign.tracking import campaign_status, format_status

    status = campaign_status(args.campaign_dir)
    print(json.dumps(status) if args.json else format_status(status))
    return 0


def _set_pair(text):
    """``key=value`` of ``--set``."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    key, value = text.split("=", 1)
    return key.strip(), value.strip()


def _whole(option, text):
    """A whole number >= 1 given as text, or :class:`InputError` naming the option."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise InputError(option, text, "a whole number >= 1 or `power`")
    return value


def _factor_range(text):
    """``name=low:high`` of ``--factor``, as (name, (low, high))."""
    name, separator, bounds = text.partition("=")
    low, colon, high = bounds.partition(":")
    try:
        if not (separator and colon):
            raise ValueError
        return name.strip(), (float(low), float(high))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected NAME=LOW:HIGH with numbers LOW < HIGH, got {text!r}") from None


def _response_value(kind):
    """Parser of ``response=value`` options, with the response checked."""

    def parse(text):
        name, separator, value = text.partition("=")
        name = name.strip()
        if not separator or name not in RESPONSES:
            raise argparse.ArgumentTypeError(
                f"expected RESPONSE=VALUE with RESPONSE one of {', '.join(RESPONSES)}, "
                f"got {text!r}")
        try:
            return name, kind(value.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: {value!r} is not a "
                                             f"{kind.__name__}") from None

    return parse


def main(argv=None):
    """``python -m bpmpipe.campaign <subcommand>``: parse ``argv`` and run one campaign
    subcommand; return its exit code.

    The Snakemake rules run the campaign subcommands this way, so the workflow depends
    only on the campaign subcommands; the same subcommands are part of ``bpmpipe``
    itself through :func:`register`.  Exit codes: 0 success, 2 bad input (one line
    naming the parameter and what is allowed), 130 interrupted; ``simulate`` passes on
    the exit code of an unfinished test.
    """
    parser = argparse.ArgumentParser(
        prog="python -m bpmpipe.campaign",
        description="The steps of a bpmpipe calibration campaign (run by the Snakefile) and "
                    "its progress commands.  Units are SI (angles in degrees).")
    register(parser.add_subparsers(dest="command", required=True))
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["run"] and argv[1:2] not in (["--"], ["-h"], ["--help"]):
        argv = ["run", "--", *argv[1:]]  # everything after `run` is Snakemake's
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (InputError, FileInputError) as error:
        print(f"bpmpipe {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"bpmpipe {args.command}: interrupted", file=sys.stderr)
        return 130
