"""The ``specimen check`` and ``convergence`` commands: how uniform a specimen is, and
at which resolution a campaign's calibration holds (docs/specimens.md)."""

import json
import math

from bpmpipe.cli.options import check_out, print_json
from bpmpipe.errors import InputError


def register(sub):
    """Add ``specimen check`` and ``convergence`` to the ``bpmpipe`` subparsers."""
    s = sub.add_parser("specimen", help="inspect specimen files")
    actions = s.add_subparsers(dest="action", required=True)
    c = actions.add_parser("check", help="coordination, overlap and porosity profiles along "
                           "the axis and the radius of a specimen file, with a verdict")
    c.add_argument("file", metavar="FILE", help="specimen file (.nc, from bpmpipe genesis)")
    c.add_argument("--plot", metavar="PNG", help="picture of the profiles to write")
    c.add_argument("--json", action="store_true", help="print the profiles and the verdict "
                   "as one JSON object")
    c.set_defaults(func=cmd_specimen_check)

    v = sub.add_parser("convergence", help="run a campaign's calibrated parameters at "
                       "several resolutions on several seeds: UCS, E, nu, BTS against "
                       "resolution with intervals")
    v.add_argument("--campaign", required=True, metavar="DIR",
                   help="the campaign folder results/<campaign> (reads optimum.json and "
                        "config/physics.yaml)")
    v.add_argument("--resolutions", default="10,13.5,17,20", metavar="R1,R2,...",
                   help="specimen resolutions (default 10,13.5,17,20)")
    v.add_argument("--seeds", type=int, default=3, metavar="N",
                   help="packing seeds per resolution (default 3)")
    v.add_argument("--first-seed", type=int, default=None, metavar="S",
                   help="first seed (default: after the campaign's own seeds)")
    v.add_argument("--out", metavar="JSON", help="result file (default "
                   "<campaign>/convergence/convergence.json)")
    v.add_argument("--plot", metavar="PNG", help="figure (default beside --out)")
    v.add_argument("--json", action="store_true", help="print the result as JSON")
    v.add_argument("--quiet", action="store_true", help="no progress lines")
    v.set_defaults(func=cmd_convergence)


def cmd_specimen_check(args):
    from bpmpipe.specimen.check import profiles, verdict
    from bpmpipe.specimen.io import load_specimen

    check_out(args.plot, "--plot")
    specimen = load_specimen(args.file)
    prof = profiles(specimen)
    result = verdict(prof)
    if args.plot:
        from bpmpipe.specimen.plots import plot_profiles

        plot_profiles(args.plot, [prof], [f"seed {specimen.attrs.get('seed', '?')}"],
                      f"{args.file}: {specimen.count} balls, resolution "
                      f"{specimen.attrs.get('resolution', '?')}")
    if args.json:
        print_json({"file": str(args.file), **result,
                    "profiles": {k: (v.tolist() if hasattr(v, "tolist") else v)
                                 for k, v in prof.items()}})
        return 0
    print(f"{args.file}: {specimen.count} balls, interior coordination "
          f"{result['coordination_interior']:.2f}")
    print(f"  worst height slice: coordination {result['coordination_worst']:+.1%}, mean "
          f"contact overlap {result['overlap_worst']:+.1%} off the interior; ends seated on "
          f"{result['seated_coverage_min']:.0%} of their area")
    print("  verdict: " + ("uniform" if result["uniform"] else
                           "NOT uniform: " + "; ".join(result["reasons"])))
    return 0


def _resolutions(text):
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError("--resolutions", text, "comma-separated numbers >= 6") from None
    if not values or any(not math.isfinite(v) or v < 6.0 for v in values):
        raise InputError("--resolutions", text, "comma-separated numbers >= 6")
    return values


def cmd_convergence(args):
    from pathlib import Path

    from bpmpipe.campaign.convergence import (
        convergence_path,
        plot_convergence,
        run_convergence,
    )
    from bpmpipe.campaign.layout import CampaignLayout
    from bpmpipe.data.atomic import write_text_atomic
    from bpmpipe.data.jsonable import plain

    resolutions = _resolutions(args.resolutions)
    if args.seeds < 2:
        raise InputError("--seeds", args.seeds, "at least 2 (an interval needs two seeds)")
    layout = CampaignLayout(args.campaign)
    if not Path(args.campaign).is_dir():
        raise InputError("--campaign", args.campaign, "no such folder (results/<campaign>)")
    out = Path(args.out or convergence_path(layout))
    plot = Path(args.plot) if args.plot else out.with_suffix(".png")
    check_out(str(out), "--out")
    check_out(str(plot), "--plot")
    say = None if args.quiet else (lambda text: print(text, flush=True))
    result = run_convergence(layout, resolutions, args.seeds, first_seed=args.first_seed,
                             progress=say)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out, json.dumps(plain(result), indent=1) + "\n")
    plot_convergence(result, plot)
    if args.json:
        print_json(result)
    else:
        print(result["statement"])
    return 0
