"""The virtual-test commands: ``genesis``, ``ucs``, ``bts``, ``triaxial``, ``envelope``.

The tests share one runner, :func:`run_virtual_test`: the same specimen and parameter
options, the same run file, curve plot and pictures, a summary line or one JSON object
on stdout with ``--json`` (NaN written as null), bad input raised as
:class:`~bpmpipe.errors.InputError` / :class:`~bpmpipe.errors.FileInputError` before
anything is written.
"""

from bpmpipe import params as parameters
from bpmpipe.cli.options import (
    DEFAULT_RESTART_EVERY,
    check_out,
    picture_series,
    print_json,
    resolve_test_params,
    say,
    write_pictures,
)
from bpmpipe.cli.ranks import one_rank_only, world
from bpmpipe.errors import InputError


def cmd_genesis(args):
    from bpmpipe.data.provenance import provenance
    from bpmpipe.specimen.genesis import make_specimen
    from bpmpipe.specimen.io import save_specimen

    overrides = list(args.set or [])
    if args.seed is not None:
        overrides.append(("specimen.seed", args.seed))
    base = parameters.load_config_sections(args.config) if args.config else {}
    p = parameters.resolve(overrides, base=base)
    check_out(args.out, "--out")
    specimen = make_specimen(p, None if args.quiet else say)
    specimen_params = {k: v for k, v in p.items() if k.startswith(("specimen.", "material."))}
    save_specimen(specimen, args.out, provenance(specimen_params, seed=p["specimen.seed"]))
    if args.json:
        print_json({"out": str(args.out), "particles": specimen.count,
                    "bonds": len(specimen.bond_a), **specimen.attrs})
    return 0


def run_virtual_test(args, test, shape, runner, *, extra=(), decomposed=False,
                     decomposition=None):
    """Shared body of the virtual-test commands: specimen, run, run file, pictures.

    Parameters
    ----------
    args : argparse.Namespace
        With the options of :func:`~bpmpipe.cli.options.add_common_options` and
        :func:`~bpmpipe.cli.options.add_test_outputs`.
    test : str
        Command name: picture prefix, run-file test kind, messages.
    shape : {"cylinder", "disc"}
        Default ``specimen.shape``.
    runner : callable
        ``runner(specimen, params, progress, observer=..., restart=..., [resume=...],
        [domain=...])`` returning a ``TestResult`` (curves, responses, model):
        ``restart`` a file to write every ``test.restart_every`` loading steps (from
        ``--restart``), ``resume`` a :class:`~bpmpipe.lab.driver.Restart` (from
        ``--resume``).
    extra : sequence of (str, object)
        Parameter overrides after ``--set`` (from the command's own options).
    decomposed : bool
        The runner takes an MPI ``domain`` and the test runs on however many ranks it
        was started with (rank 0 writes; the others return None); otherwise more than
        one rank is refused.
    decomposition : tuple of int, optional
        ``--decomposition`` (px, py, pz), checked against the number of ranks.

    Returns
    -------
    TestResult or None
        None on the ranks other than 0.
    """
    from bpmpipe.data.provenance import provenance
    from bpmpipe.data.runfile import write_run
    from bpmpipe.specimen.genesis import make_specimen
    from bpmpipe.specimen.io import load_specimen

    if not decomposed:
        one_rank_only(test)
    p = resolve_test_params(args, shape, extra)
    for option in ("out", "plot", "restart"):
        check_out(getattr(args, option), f"--{option}")
    series = picture_series(args, test)
    if args.resume and args.specimen:
        raise InputError("--specimen", args.specimen, "give either --specimen or --resume")
    domain, rank = world(decomposition) if decomposed else (None, 0)
    progress = None if args.quiet or rank else say
    if args.restart and not p["test.restart_every"]:
        p["test.restart_every"] = DEFAULT_RESTART_EVERY
    restart_args = {"restart": args.restart}
    if args.resume:
        from bpmpipe.lab.driver import load_restart

        resume = load_restart(args.resume, p, test, domain)
        specimen, p = resume.specimen, resume.params
        restart_args["resume"] = resume
    elif args.specimen:
        specimen = load_specimen(args.specimen)
    else:
        specimen = make_specimen(p, progress)
    seed = int(specimen.attrs.get("seed", p["specimen.seed"]))
    domain_args = {"domain": domain} if decomposed else {}
    result = runner(specimen, p, progress, observer=series, **domain_args, **restart_args)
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


def cmd_ucs(args):
    from bpmpipe.lab.ucs import run_ucs

    result = run_virtual_test(args, "ucs", "cylinder", run_ucs, decomposed=True,
                              decomposition=args.decomposition)
    if result is None:
        return 0
    r = result.responses
    if args.plot:
        from bpmpipe.lab.plots import plot_ucs_curve

        plot_ucs_curve(result.curves, r, args.plot)
    if args.json:
        print_json(r)
    else:
        print(f"UCS {r['ucs_pa'] / 1e6:.2f} MPa   E {r['young_pa'] / 1e9:.2f} GPa   "
              f"nu {r['poisson']:.3f}   breaks {r['breaks_tension']}T/{r['breaks_shear']}S   "
              f"{r['steps']} steps in {r['wall_s']:.1f} s")
    return 0


def cmd_bts(args):
    from bpmpipe.lab.bts import run_bts

    result = run_virtual_test(args, "bts", "disc", run_bts, decomposed=True)
    if result is None:
        return 0
    r = result.responses
    if args.plot:
        from bpmpipe.viz.curve_plots import plot_bts_curve

        plot_bts_curve(result.curves, r, args.plot)
    if args.json:
        print_json(r)
    else:
        print(f"BTS {r['bts_pa'] / 1e6:.2f} MPa   peak load {r['peak_load_n'] / 1e3:.3f} kN   "
              f"breaks {r['breaks_tension']}T/{r['breaks_shear']}S   tensile breaks near "
              f"the loaded diameter {r['tension_near_diameter']:.0%}   {r['steps']} steps in "
              f"{r['wall_s']:.1f} s")
    return 0


def cmd_triaxial(args):
    from bpmpipe.lab.triaxial import run_triaxial

    extra = [] if args.confining is None else [("test.confining_stress", args.confining)]
    result = run_virtual_test(args, "triaxial", "cylinder", run_triaxial, extra=extra,
                              decomposed=True)
    if result is None:
        return 0
    r = result.responses
    if args.plot:
        from bpmpipe.viz.curve_plots import plot_triaxial_curve

        plot_triaxial_curve(result.curves, r, args.plot)
    if args.json:
        print_json(r)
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

    levels = [parameters.coerce("test.confining_stress", v) for v in args.confining]
    for value in levels:
        parameters.check("test.confining_stress", value)
    if len(set(levels)) < 2:
        raise InputError("--confining", args.confining, "give two or more different stresses")
    p = resolve_test_params(args, "cylinder")
    check_out(args.plot, "--plot")
    # under mpiexec every triaxial test is domain-decomposed over all ranks, each on a
    # domain of its own; rank 0 reports
    domain, rank = world()
    progress = None if args.quiet or rank else say
    specimen = load_specimen(args.specimen) if args.specimen else make_specimen(p, progress)
    peaks = []
    for sigma3 in levels:
        result = run_triaxial(specimen, {**p, "test.confining_stress": sigma3}, progress,
                              domain=domain)
        peaks.append(result.responses["sigma1_peak_pa"])
        domain = domain.fresh() if domain is not None else None
    envelope = fit_envelope(levels, peaks)
    if rank:
        return 0
    if args.plot:
        from bpmpipe.viz.curve_plots import plot_envelope

        plot_envelope(levels, peaks, envelope, args.plot)
    if args.json:
        print_json({"confining_pa": levels, "sigma1_peak_pa": peaks, **envelope.as_dict()})
    else:
        for s3, s1 in zip(levels, peaks, strict=True):
            print(f"sigma_3 {s3 / 1e6:8.3f} MPa   peak sigma_1 {s1 / 1e6:8.2f} MPa")
        print(f"Mohr-Coulomb: c {envelope.cohesion_pa / 1e6:.2f} MPa, phi "
              f"{envelope.friction_angle_deg:.2f} deg (R^2 {envelope.r2_mc:.4f})   Hoek-Brown: "
              f"sigma_ci {envelope.hb_ucs_pa / 1e6:.2f} MPa, m_i {envelope.hb_mi:.2f} "
              f"(R^2 {envelope.r2_hb:.4f})")
    return 0
