"""The blind benchmark of the gap diagnosis on the DEM (``bpmpipe gap-benchmark``):
pseudo-lab cases drawn from a seed after the method is fixed, each made by
``synth-lab`` with its mechanisms withheld and diagnosed by ``bpmpipe gap``, then scored
against the answer key.

A benchmark folder holds::

    plan.json            what may be public: the seed, the case ids, the sizes, every
                         effect's detection threshold (no answers)
    key/cases.json       the answer key: each case's mechanisms, levels, family member,
                         raw flag and data seed; key/<case>.json synth-lab's own keys,
                         key/<case>.json.runs/ the runs that made the data
    data/<case>/lab.yaml the pseudo-lab data (raw machine records beside them)
    diagnosis/<case>/    gap.json and gap_map.png of the diagnosis
    runs/                the diagnosis' runs, shared: the calibrated model on the same
                         fresh seeds serves every case
    benchmark.json       the scores (:func:`bpmpipe.gap.score.score` and the shrink)

How the cases are drawn (:func:`draw_cases`), from ``numpy.random.default_rng([PLAN_SALT,
seed])``:

* effect cases: single effects and pairs of the physical effects whose signatures the
  library holds, round robin, levels uniform between the effect's detection threshold
  (:func:`detection_thresholds`) and its largest measured level, never equal to a level a
  signature was measured at;
* controls: no mechanism;
* out-of-library cases: a mechanism only ``synth-lab`` has
  (:data:`bpmpipe.gap.synth.OUT_OF_LIBRARY`), for which the right verdict is
  ``unexplained``;
* the base factors of every case are a member of the campaign's solution family drawn at
  random (the pick is one member), so the data's model differs from the diagnosing one
  in its base factors too;
* every other case (in a shuffled order) is brought in as raw machine records.

The diagnosis of a case runs under :class:`KeyGuard`: any Python-level open or listing
of a path under ``key/`` raises, so the diagnosis provably reads nothing of the answer.
"""

import json
import sys
import time
import warnings
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from bpmpipe.data.atomic import write_text_atomic
from bpmpipe.data.jsonable import plain
from bpmpipe.effects.registry import NUMERICAL
from bpmpipe.effects.signature import on_target_signatures
from bpmpipe.errors import FileInputError, InputError
from bpmpipe.gap.thresholds import DETECTION_POWER

#: salt of the case draws: the cases of seed S are fixed by S alone
PLAN_SALT = 20261221
#: points of the level grid the threshold is searched on, per effect
THRESHOLD_GRID = 50
#: simulated data sets per level of that grid: a power of 0.8 to within 0.028 sd from
#: the trials, plus the error of the one 199-draw null all levels share; the first level
#: whose estimate reaches 0.8 is taken, so a flat power curve puts the threshold a few
#: grid steps early or late (heterogeneity on the CI campaign: 0.48-0.56 over seeds)
THRESHOLD_TRIALS = 200
#: a drawn level closer than this fraction of the largest level to a measured level is
#: drawn again ("never equal to a level its signature was measured at")
LEVEL_CLEARANCE = 0.02
#: levels of the out-of-library mechanisms: uniform in this fraction of their largest
OUT_OF_LIBRARY_RANGE = (0.4, 1.0)
#: the default sizes: effect cases (of which pairs), controls, out-of-library cases
DEFAULT_SIZES = {"effect_cases": 30, "pairs": 10, "controls": 10, "out_of_library": 4}


@dataclass(frozen=True)
class Case:
    """One benchmark case (its answer: keep it in the key folder).

    Attributes
    ----------
    ident : str
        ``c000``, ``c001``, ... in draw order.
    mechanisms : tuple of (str, float)
        What ``synth-lab`` switches on; empty for a control.
    in_library : bool
    member : int
        Row of the campaign's ``family.csv`` whose factors make the data (-1: the pick).
    raw : bool
        Data brought in as raw machine records.
    data_seed : int
        ``synth-lab --seed``.
    """

    ident: str
    mechanisms: tuple
    in_library: bool
    member: int
    raw: bool
    data_seed: int

    def truth(self):
        """The answer in :func:`bpmpipe.gap.score.score`'s form."""
        return {"effects": dict(self.mechanisms), "in_library": self.in_library}


def diagnostic_noise(base_values, names, replicates, artefacts=()):
    """Per feature the sd of a lab-minus-model difference of means as the diagnosis
    sees it (:mod:`bpmpipe.gap.where`): the model's seed variance times (1 / replicates
    + 1 / seeds), from the base runs ``base_values`` (S, F) on the diagnosis' seeds,
    plus the model-form variance of the numerical ``artefacts`` (not the solution
    family's: that needs the family's runs, which a separability check does not make,
    so its noise is the diagnosis' less that term)."""
    from bpmpipe.gap.where import model_form_variance

    values = np.asarray(base_values, float)
    seeds = values.shape[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a feature NaN on every seed
        var = np.nanvar(values, axis=0, ddof=1)
    form = model_form_variance(names, list(artefacts))[0]
    sd = np.sqrt(var * (1.0 / replicates + 1.0 / seeds) + form)
    return dict(zip(names, sd, strict=True))


def diagnostic_residual(base_values, names, replicates, artefacts=(), family=None):
    """The noise of a lab-minus-model residual as the diagnosis sees it
    (:class:`bpmpipe.gap.residual.Residual`, value 0), from the base runs
    ``base_values`` (S, F) on the diagnosis' seeds: lab replicates that scatter like
    the model's seeds, ``replicates`` of them, the seeds' shrunk covariance, and the
    model-form variance of the numerical ``artefacts`` and of the solution ``family``
    (feature -> variance, :func:`bpmpipe.gap.repick.family_spread`); over the features
    of ``names`` determined on every seed and with some noise (the others are returned
    apart)."""
    from bpmpipe.gap.residual import Residual
    from bpmpipe.gap.shrinkage import shrunk_covariance
    from bpmpipe.gap.where import family_of, model_form_variance

    values = np.asarray(base_values, float)
    form = model_form_variance(list(names), list(artefacts))[0] + family_of(family,
                                                                          list(names))
    finite = np.all(np.isfinite(values), axis=0)
    spread = np.where(finite, np.var(np.where(finite, values, 0.0), axis=0, ddof=1), 0.0)
    # a feature equal on every seed with no model-form term has no noise to judge by
    # (the diagnosis leaves it out too)
    keep = [k for k in range(len(names)) if finite[k] and spread[k] + form[k] > 0.0]
    kept = tuple(names[k] for k in keep)
    f = len(kept)
    residual = Residual(kept, np.zeros(f), spread[keep], np.full(f, float(replicates)),
                        np.ones(f, bool), shrunk_covariance(values[:, keep]), len(values),
                        form[keep])
    return residual, [n for n in names if n not in kept]


def attributable(signatures, names):
    """Those of ``names`` the attribution can use: not a function of others
    (:func:`bpmpipe.gap.where.independent_names`) and determined by every signature of
    ``signatures`` (:meth:`~bpmpipe.effects.signature.Signature.determines`), as the
    diagnosis requires."""
    from bpmpipe.gap.where import independent_names

    return [n for n in independent_names(names)
            if all(sig.determines(n) for sig in signatures)]


def detection_thresholds(signatures, residual, seed=0, grid=THRESHOLD_GRID,
                         trials=THRESHOLD_TRIALS):
    """Per physical effect of ``signatures`` the smallest level at which the
    diagnosis' gap test (:func:`bpmpipe.gap.attribute.gap_power`) finds the effect's
    change significant with probability :data:`DETECTION_POWER`, over the noise and
    features of ``residual`` (:func:`diagnostic_residual`); ``None`` when it does not
    by its largest measured level.

    The change is the measured signature, linear between its levels, on ``grid``
    levels each, ``trials`` simulated data sets per level.  The power is that of the
    test, not of a norm: a norm (the former rule, 4 noise sds) ignores how many
    features the test spreads it over and counts the signature's own noise as change
    (13 features measured on 5 seeds reach a norm of about 3.2 with no effect at all).
    """
    from bpmpipe.gap.attribute import gap_power

    names = list(residual.names)
    out = {}
    for sig in signatures:
        levels = np.linspace(0.0, sig.max_level, grid + 1)[1:]
        rows = np.array([sig.select(names).at(eta)[0] for eta in levels])
        power = gap_power(residual, signatures, rows, seed=seed, trials=trials)
        reached = np.flatnonzero(power >= DETECTION_POWER)
        out[sig.effect] = float(levels[reached[0]]) if len(reached) else None
    return out


def _draw_level(rng, low, high, measured):
    span = high - low
    for _ in range(1000):
        eta = float(rng.uniform(low, high))
        if all(abs(eta - m) > LEVEL_CLEARANCE * high for m in measured):
            return eta
    raise InputError("benchmark levels", f"[{low:g}, {high:g}]", "a range wider than "
                     f"the clearance {LEVEL_CLEARANCE:g} x largest level around the "
                     f"measured levels {list(measured)} (span {span:g})")


def draw_cases(seed, thresholds, signatures, family_size, *, effect_cases, pairs,
               controls, out_of_library):
    """The cases of benchmark ``seed`` (see the module docstring).

    Parameters
    ----------
    thresholds : dict
        Effect -> detection threshold (effects with ``None`` are not drawn).
    signatures : dict
        Effect -> its :class:`~bpmpipe.effects.signature.Signature`.
    family_size : int
        Rows of the campaign's family (0: every case uses the pick).

    Returns
    -------
    list of Case
    """
    from bpmpipe.gap.synth import OUT_OF_LIBRARY

    drawable = sorted(e for e, t in thresholds.items() if t is not None)
    if effect_cases and not drawable:
        raise InputError("signatures", ",".join(sorted(thresholds)) or "none",
                         "at least one physical effect detectable at this data size")
    if pairs > effect_cases or (pairs and len(drawable) < 2):
        raise InputError("--pairs", pairs, f"at most --effect-cases ({effect_cases}), "
                         "with at least 2 detectable effects")
    rng = np.random.default_rng([PLAN_SALT, seed])

    def level(name):
        sig = signatures[name]
        return _draw_level(rng, thresholds[name], sig.max_level, sig.levels)

    every_pair = [(a, b) for i, a in enumerate(drawable) for b in drawable[i + 1:]]
    drawn = []
    for k in range(effect_cases - pairs):
        name = drawable[k % len(drawable)]
        drawn.append((((name, level(name)),), True))
    for k in range(pairs):
        a, b = every_pair[k % len(every_pair)]
        drawn.append((((a, level(a)), (b, level(b))), True))
    drawn += [((), True)] * controls
    outside = sorted(OUT_OF_LIBRARY)
    for k in range(out_of_library):
        name = outside[k % len(outside)]
        low, high = (f * OUT_OF_LIBRARY[name].max_level for f in OUT_OF_LIBRARY_RANGE)
        drawn.append((((name, float(rng.uniform(low, high))),), False))
    order = rng.permutation(len(drawn))
    raw = rng.permutation(len(drawn)) < len(drawn) // 2
    members = rng.integers(-1, family_size, len(drawn)) if family_size else \
        np.full(len(drawn), -1)
    return [Case(f"c{n:03d}", drawn[k][0], drawn[k][1], int(members[n]), bool(raw[n]),
                 int(seed) * 1000 + n) for n, k in enumerate(order)]


class KeyGuard:
    """While active, any Python-level ``open``, ``os.listdir`` or ``os.scandir`` of a
    path under ``folder`` raises :class:`PermissionError` (a :pep:`578` audit hook; one
    hook per process, switched by the guarded folder).  C libraries (netCDF) open files
    without an audit event: the key folder holds the data's runs as netCDF, so those are
    also never passed to the diagnosis (it gets the data set's path only)."""

    _folder = None
    _installed = False

    def __init__(self, folder):
        self.folder = Path(folder).resolve()

    @classmethod
    def _hook(cls, event, args):
        if cls._folder is None or event not in ("open", "os.listdir", "os.scandir"):
            return
        target = args[0] if args else None
        if isinstance(target, int) or target is None:
            return
        path = Path(target.decode() if isinstance(target, bytes) else target)
        try:
            inside = path.resolve().is_relative_to(cls._folder)
        except (OSError, ValueError):
            return
        if inside:
            raise PermissionError(f"the diagnosis tried to read the answer key: {path}")

    @classmethod
    def _guard(cls, folder):
        if not cls._installed:
            sys.addaudithook(cls._hook)
            cls._installed = True
        cls._folder = folder

    def __enter__(self):
        self._guard(self.folder)
        return self

    def __exit__(self, *exc):
        self._guard(None)
        return False


@dataclass(frozen=True)
class BenchmarkLayout:
    """The files of a benchmark folder (see the module docstring)."""

    root: Path

    @property
    def plan(self):
        return self.root / "plan.json"

    @property
    def key(self):
        return self.root / "key"

    @property
    def cases(self):
        return self.key / "cases.json"

    def case_key(self, ident):
        return self.key / f"{ident}.json"

    def data(self, ident):
        return self.root / "data" / ident / "lab.yaml"

    def diagnosis(self, ident):
        return self.root / "diagnosis" / ident

    def gap(self, ident):
        return self.diagnosis(ident) / "gap.json"

    def synth_wall(self, ident):
        """Wall seconds of making the case's data."""
        return self.key / f"{ident}.wall.json"

    def case_wall(self, ident):
        """Wall seconds of diagnosing the case (written last)."""
        return self.diagnosis(ident) / "wall.json"

    @property
    def runs(self):
        return self.root / "runs"

    @property
    def result(self):
        return self.root / "benchmark.json"

    @property
    def confusion_figure(self):
        return self.root / "confusion.png"


def _signature_tests(signatures):
    """The virtual tests every physical signature was measured with, from the feature
    prefixes (``ucs``, ``bts``, ``triaxial_<s>MPa``)."""

    labels = None
    for sig in signatures:
        mine = {n.split(":")[0] for n in sig.features}
        labels = mine if labels is None else labels & mine
    return [_test_of_label(label)
            for label in sorted(labels or (), key=lambda s: (s != "ucs", s))]


def _test_of_label(label):
    """The virtual test of a feature prefix: ``ucs``, ``bts`` or ``triaxial_<s>MPa``
    (the inverse of :attr:`~bpmpipe.effects.runs.VirtualTest.label`)."""
    from bpmpipe.effects.runs import VirtualTest

    if label.startswith("triaxial_"):
        return VirtualTest("triaxial", float(label.removeprefix("triaxial_")
                                             .removesuffix("MPa")) * 1e6)
    return VirtualTest(label)


def plan(model, signatures, out, *, seed, replicates=3, seeds=5, own_resolution=False,
         progress=None, **sizes):
    """Run the base model on the diagnosis' fresh seeds, compute every physical effect's
    detection threshold, draw the cases of ``seed`` and write ``plan.json`` and the
    answer key.  Returns the public plan."""
    from bpmpipe.campaign.convergence import campaign_seeds
    from bpmpipe.data.provenance import provenance
    from bpmpipe.effects.runs import feature_names, measure_setting
    from bpmpipe.gap.diagnose import SEED_OFFSET, TARGET_FEATURES
    from bpmpipe.gap.repick import family_spread, read_family

    start = time.perf_counter()
    started = time.time()
    sizes = {**DEFAULT_SIZES, **{k: v for k, v in sizes.items() if v is not None}}
    for name, count in sizes.items():
        if count < 0:
            raise InputError(f"--{name.replace('_', '-')}", count, ">= 0")
    if sum(sizes[k] for k in ("effect_cases", "controls", "out_of_library")) == 0:
        raise InputError("--effect-cases", 0, "at least one case in all")
    layout = BenchmarkLayout(Path(out))
    signatures, left_out = on_target_signatures(signatures)
    # a measured pair's signature is not a mechanism to draw
    physical = {s.effect: s for s in signatures if s.kind != NUMERICAL and "+" not in s.effect}
    tests = _signature_tests(list(physical.values()))
    if not tests:
        raise InputError("--signatures", "none", "at least one physical effect's signature")
    first = max(campaign_seeds(model.layout), default=0) + SEED_OFFSET
    fresh = list(range(first, first + seeds))
    store = model.store(layout.runs, progress)
    base = measure_setting(store, model.params, (), fresh, tests)
    names = feature_names(tests)
    artefacts = [s for s in signatures if s.kind == NUMERICAL]
    features = attributable(list(physical.values()),
                            [n for n in names if n not in TARGET_FEATURES])
    columns = [names.index(n) for n in features]
    # the diagnosis' family term: the same members on the same packings (their runs are
    # the cases' too)
    family_var, family_record = family_spread(model, store, tests, fresh, base, features,
                                              columns)
    noise, undetermined = diagnostic_residual(base.values[:, columns], features, replicates,
                                              artefacts, family_var)
    thresholds = detection_thresholds(list(physical.values()), noise, seed=seed)
    family = read_family(model.layout)[2]
    cases = draw_cases(seed, thresholds, physical, len(family), **sizes)
    resolution = model.params["specimen.resolution"] if own_resolution else None
    key = {"seed": seed, "resolution": resolution, "family": family,
           "cases": [asdict(c) for c in cases]}
    public = {"seed": seed, "cases": [c.ident for c in cases], "sizes": sizes,
              "replicates": replicates, "seeds": seeds, "tests": [t.label for t in tests],
              "own_resolution": own_resolution, "detection_power": DETECTION_POWER,
              "threshold_features": list(noise.names),
              "threshold_undetermined": undetermined, "signature_levels_left_out": left_out,
              "threshold_family": family_record["members"],
              "thresholds": thresholds,
              "not_drawn": sorted(e for e, t in thresholds.items() if t is None),
              "campaign": str(model.layout.root),
              "plan_wall_s": time.perf_counter() - start,
              "started_utc": _first_start(layout, plain(key), started),
              "provenance": provenance(model.params, seed=seed)}
    layout.key.mkdir(parents=True, exist_ok=True)
    write_text_atomic(layout.cases, json.dumps(plain(key), indent=1) + "\n")
    write_text_atomic(layout.plan, json.dumps(plain(public), indent=1) + "\n")
    return public


def _first_start(layout, key, started):
    """When the benchmark began (UTC, to the second): a plan made again with the same
    answer key (Snakemake re-plans when a rule's code or parameters change; the cases and
    their cached runs stay) keeps the first plan's start, so ``wall_s`` spans the whole
    benchmark, not the time since the last re-plan."""
    if layout.plan.exists() and layout.cases.exists():
        earlier = json.loads(layout.plan.read_text()).get("started_utc")
        if earlier and json.loads(layout.cases.read_text()) == key:
            return earlier
    return datetime.fromtimestamp(started, UTC).isoformat(timespec="seconds")


def _read_json(path, role):
    if not Path(path).exists():
        raise FileInputError(role, str(path), "missing: run the benchmark's plan first")
    return json.loads(Path(path).read_text())


def _started(public, layout):
    """The benchmark's start as a POSIX time (plans written before ``started_utc`` was
    recorded: the plan file's time less its own wall time)."""
    if "started_utc" in public:
        return datetime.fromisoformat(public["started_utc"]).timestamp()
    return layout.plan.stat().st_mtime - public["plan_wall_s"]


def _case_of(entry):
    return Case(entry["ident"], tuple((m[0], float(m[1])) for m in entry["mechanisms"]),
                entry["in_library"], entry["member"], entry["raw"], entry["data_seed"])


def run_case(model, signatures, out, ident, *, progress=None):
    """Make case ``ident``'s data (``synth-lab``) and diagnose it (``bpmpipe gap``) under
    :class:`KeyGuard`; a case whose ``gap.json`` exists is left as it is.  Returns the
    diagnosis' result."""
    from dataclasses import replace

    from bpmpipe.gap.diagnose import diagnose
    from bpmpipe.gap.synth import synth_lab
    from bpmpipe.params import resolve

    layout = BenchmarkLayout(Path(out))
    public = _read_json(layout.plan, "plan.json")
    key = _read_json(layout.cases, "key/cases.json")
    by_id = {e["ident"]: e for e in key["cases"]}
    if ident not in by_id:
        raise InputError("--case", ident, f"one of {public['cases'][0]} .. "
                         f"{public['cases'][-1]}")
    if layout.gap(ident).exists():
        return json.loads(layout.gap(ident).read_text())
    start = time.perf_counter()
    case = _case_of(by_id[ident])
    maker = model
    if case.member >= 0:
        member = key["family"][case.member]
        maker = replace(model, params=resolve(member.items(), base=model.params),
                        pick=member)
    tests = [_test_of_label(label) for label in public["tests"]]
    if not layout.data(ident).exists():
        synth_lab(maker, case.mechanisms, tests, replicates=public["replicates"],
                  seed=case.data_seed, out=layout.data(ident), key=layout.case_key(ident),
                  resolution=key["resolution"], raw=case.raw, progress=progress)
        write_text_atomic(layout.synth_wall(ident), json.dumps(
            {"synth_s": time.perf_counter() - start}) + "\n")
    made = time.perf_counter()
    # the diagnosis gets the data set's path only, and runs with the key folder guarded
    with KeyGuard(layout.key):
        result = diagnose(layout.data(ident), model, signatures, layout.diagnosis(ident),
                          seeds=public["seeds"], seed=public["seed"], runs=layout.runs,
                          progress=progress)
    write_text_atomic(layout.case_wall(ident), json.dumps(
        {"diagnosis_s": time.perf_counter() - made}) + "\n")
    return result


def _median(values):
    return float(np.median(values)) if values else None


def _shrinks(measured):
    """(held-out shrink, overall shrink) of a gap.json shrink block: the held-out one
    only where the level was fitted on the UCS features and the held-out tests showed a
    gap beyond noise; None for what was not measured."""
    measured = measured or {}
    overall = (measured.get("overall") or {}).get("shrink")
    held_out = measured.get("fitted_on", "").startswith("the UCS features") \
        and measured.get("held_out_gap", False) and measured.get("shrink") is not None
    return (float(measured["shrink"]) if held_out else None,
            None if overall is None else float(overall))


def _beats(pairs):
    """``fraction`` and ``n`` of the (named, runner-up) shrinks, both measured, where
    the named effect's is the larger."""
    both = [(a, b) for a, b in pairs if a is not None and b is not None]
    return {"fraction": sum(a > b for a, b in both) / len(both) if both else None,
            "n": len(both)}


def score_benchmark(out):
    """Score every diagnosed case of the benchmark in ``out`` against the answer key;
    write ``benchmark.json`` and ``confusion.png``.

    Beyond :func:`bpmpipe.gap.score.score`: ``median_shrink`` (held-out, over the effect
    cases whose named effect was added and re-simulated) and ``shrink_n``,
    ``median_shrink_all`` and ``shrink_all_n`` (held out or not); the runner-up's
    ``median_runner_up_shrink``, ``runner_up_n``, ``median_runner_up_shrink_all``, and
    ``above_runner_up`` (``_all``): how often the named effect shrinks the gap more,
    where both were measured; ``raw_cases``,
    ``missing`` (cases not yet diagnosed), ``wall_s`` and ``serial_wall_s``."""
    from bpmpipe.gap.score import score

    layout = BenchmarkLayout(Path(out))
    public = _read_json(layout.plan, "plan.json")
    key = _read_json(layout.cases, "key/cases.json")
    scored, missing, shrinks = [], [], []
    start = _started(public, layout)
    serial_s, last_end = public["plan_wall_s"], start + public["plan_wall_s"]
    for entry in key["cases"]:
        case = _case_of(entry)
        if not layout.gap(case.ident).exists():
            missing.append(case.ident)
            continue
        for wall in (layout.synth_wall(case.ident), layout.case_wall(case.ident)):
            if wall.exists():
                serial_s += sum(json.loads(wall.read_text()).values())
                last_end = max(last_end, wall.stat().st_mtime)
        result = json.loads(layout.gap(case.ident).read_text())
        scored.append({"truth": case.truth(), "result": result})
        named = _shrinks(result.get("shrink"))
        if case.in_library and case.mechanisms and named[1] is not None:
            shrinks.append((*named, *_shrinks(result.get("runner_up_shrink"))))
    if not scored:
        raise InputError("benchmark", str(out), "at least one diagnosed case to score")
    scores = score(scored)
    scores.update({
        "seed": public["seed"], "own_resolution": public["own_resolution"],
        "tests": public["tests"], "replicates": public["replicates"],
        "seeds": public["seeds"], "thresholds": public["thresholds"],
        "not_drawn": public["not_drawn"],
        "raw_cases": sum(bool(e["raw"]) for e in key["cases"]),
        # over the effect cases whose named effect was added and re-simulated: held out
        # (level fitted on the UCS features, shrink measured on the other tests', where
        # those showed a gap beyond noise) and over every diagnostic feature (in sample)
        "median_shrink": _median([s[0] for s in shrinks if s[0] is not None]),
        "shrink_n": sum(s[0] is not None for s in shrinks),
        "median_shrink_all": _median([s[1] for s in shrinks]),
        "shrink_all_n": len(shrinks),
        # the same for the runner-up (the ranking's next single effect, added and
        # re-simulated the same way on the same packings), and how often the named
        # effect's shrink beats it where both were measured
        "median_runner_up_shrink": _median([s[2] for s in shrinks if s[2] is not None]),
        "runner_up_n": sum(s[2] is not None for s in shrinks),
        "median_runner_up_shrink_all": _median([s[3] for s in shrinks
                                                if s[3] is not None]),
        "above_runner_up": _beats([(s[0], s[2]) for s in shrinks]),
        "above_runner_up_all": _beats([(s[1], s[3]) for s in shrinks]),
        "missing": missing,
        # from the first plan's start to the last case's end (pauses of a resumed
        # benchmark included), and the sum of the plan's and every case's own wall time
        "wall_s": last_end - start,
        "serial_wall_s": serial_s})
    from bpmpipe.gap.confusion import plot_confusion

    plot_confusion(scores["confusion"], layout.confusion_figure)
    write_text_atomic(layout.result, json.dumps(plain(scores), indent=1) + "\n")
    return scores


def run_benchmark(model, signatures, out, *, seed, progress=None, **options):
    """Plan (unless planned), run every case not yet diagnosed, score; resumable."""
    layout = BenchmarkLayout(Path(out))
    if layout.plan.exists() and layout.cases.exists():
        public = _read_json(layout.plan, "plan.json")
        if public["seed"] != seed:
            raise InputError("--seed", seed, f"the seed of the benchmark planned in {out} "
                             f"({public['seed']}), or another --out")
    else:
        public = plan(model, signatures, out, seed=seed, progress=progress, **options)
    for n, ident in enumerate(public["cases"], start=1):
        if progress:
            progress(f"gap-benchmark: case {ident} ({n}/{len(public['cases'])})")
        run_case(model, signatures, out, ident, progress=progress)
    return score_benchmark(out)
