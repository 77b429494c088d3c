"""The runs of a signature: the calibrated model on paired seeds, with effects at levels,
re-tuned to the calibration targets, each run cached as a file of its own.

A *setting* is a list of (effect, eta) pairs switched on together (one pair for a
signature, two for an additivity check, none for the base model).  For a setting
:func:`measure_setting`

1. runs the UCS test with the effects on, on every paired seed, and takes the mean UCS
   and E over the seeds;
2. scales the strengths and moduli (:mod:`bpmpipe.effects.retune`) so that those means
   return to the base model's on the same seeds, reruns, and repeats once more when a
   target is still off by more than the campaign's tolerance (what was reached is
   recorded either way);
3. runs every requested test at the re-tuned parameters and reads its comparable
   features (:mod:`bpmpipe.lab.comparable`), named ``<test>:<feature>``.

Numerical artefacts are re-tuned like physical effects: a signature is the change an
effect leaves once the targets are kept, which is what a calibrated model that carried
the artefact would show (docs/signatures.md).

Every run is a run file (:func:`bpmpipe.data.runfile.write_run`, atomic) named by the
test, the seed and the hash of every parameter, under ``<cache>/runs/<test>/``; a run
whose file exists is read, not redone, so an interrupted signature resumes where it
stopped and signatures of one campaign share their base runs.  A run that becomes
unphysical is cached as a failure run file and gives NaN features.
"""

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bpmpipe.campaign.simulate import write_failed_run
from bpmpipe.data.provenance import config_hash, provenance
from bpmpipe.data.runfile import read_run, write_run
from bpmpipe.effects import retune
from bpmpipe.effects.registry import effect
from bpmpipe.errors import FileInputError, InputError, SimulationError
from bpmpipe.lab.comparable import for_test
from bpmpipe.params import resolve

#: the virtual tests a signature can run, with the specimen shape each needs
TEST_SHAPES = {"ucs": "cylinder", "bts": "disc", "triaxial": "cylinder"}
#: the run-file variable holding a feature where it is not the feature's own name
RESPONSE_OF = {("ucs", "peak_pa"): "ucs_pa", ("triaxial", "peak_pa"): "deviator_peak_pa"}
#: the parameters a specimen genesis reads (its file is shared by every run on it)
SPECIMEN_PREFIXES = ("specimen.", "material.")


@dataclass(frozen=True)
class VirtualTest:
    """One virtual test of a signature: its kind and, for a triaxial test, sigma_3 (Pa)."""

    kind: str
    confining: float | None = None

    @property
    def label(self):
        """``ucs``, ``bts`` or ``triaxial_<sigma3 in MPa>MPa`` (the feature prefix)."""
        if self.kind != "triaxial":
            return self.kind
        return f"triaxial_{self.confining / 1e6:g}MPa"

    @property
    def shape(self):
        return TEST_SHAPES[self.kind]

    def settings(self):
        """The parameters this test sets on a run."""
        out = {"specimen.shape": self.shape}
        if self.kind == "triaxial":
            out["test.confining_stress"] = self.confining
        return out

    def features(self):
        """Names of its comparable features, ``<label>:<feature>``."""
        return [f"{self.label}:{f.name}" for f in for_test(self.kind)]

    def values(self, responses):
        """Its comparable features from a run's responses (NaN where undeterminable)."""
        out = []
        for f in for_test(self.kind):
            value = responses.get(RESPONSE_OF.get((self.kind, f.name), f.name), math.nan)
            out.append(math.nan if value is None else float(value))
        return out


def parse_tests(text):
    """``ucs,bts,triaxial:1e7`` -> a list of :class:`VirtualTest` (no duplicates).

    Raises
    ------
    InputError
        Naming ``--tests``: an unknown test, a triaxial test without a confining stress
        in Pa >= 0, or a test given twice.
    """
    allowed = "comma-separated ucs, bts, triaxial:<sigma_3 in Pa>, e.g. ucs,triaxial:1e7"
    tests = []
    for item in (part.strip() for part in str(text).split(",")):
        kind, _, confining = item.partition(":")
        if kind not in TEST_SHAPES or (kind == "triaxial") != bool(confining):
            raise InputError("--tests", item, allowed)
        sigma3 = None
        if kind == "triaxial":
            try:
                sigma3 = float(confining)
            except ValueError:
                raise InputError("--tests", item, allowed) from None
            if not math.isfinite(sigma3) or sigma3 < 0.0:
                raise InputError("--tests", item, "sigma_3 must be a number of Pa >= 0")
        tests.append(VirtualTest(kind, sigma3))
    labels = [t.label for t in tests]
    if len(set(labels)) != len(labels):
        raise InputError("--tests", text, "each test once")
    return tests


def feature_names(tests):
    """Every feature of ``tests``, in order."""
    return [name for test in tests for name in test.features()]


def parse_setting(names, levels):
    """Effects and levels (two sequences, or comma-separated texts) -> a setting: a
    tuple of (name, eta), each level checked against the effect's range and > 0.

    Raises
    ------
    InputError
        An unknown effect, an effect given twice, a level that is not a number, 0 or
        outside the effect's range, or as many levels as effects not given.
    """
    names = [n.strip() for n in names.split(",")] if isinstance(names, str) else list(names)
    texts = levels.split(",") if isinstance(levels, str) else list(levels)
    if len(names) != len(texts):
        raise InputError("--levels", ",".join(map(str, texts)),
                         f"one level per effect ({len(names)})")
    if len(set(names)) != len(names):
        raise InputError("--effects", ",".join(names), "each effect once")
    setting = []
    for name, text in zip(names, texts, strict=True):
        entry = effect(name)
        eta = parse_level(text)
        entry.check_level(eta)
        setting.append((name, eta))
    return tuple(setting)


def parse_level(text):
    """A level eta > 0 from text; :class:`InputError` naming ``--levels`` otherwise."""
    try:
        eta = float(text)
    except (TypeError, ValueError):
        raise InputError("--levels", text, "a number > 0") from None
    if not eta > 0.0 or not math.isfinite(eta):
        raise InputError("--levels", text, "a level > 0 (eta = 0 is the base model, "
                         "measured with every signature)")
    return eta


#: the default levels of a signature, as fractions of the effect's largest level
DEFAULT_LEVEL_FRACTIONS = (0.5, 1.0)


def default_levels(name):
    """The levels of ``name``'s signature unless given: half its largest and its largest."""
    return [fraction * effect(name).max_level for fraction in DEFAULT_LEVEL_FRACTIONS]


def apply_setting(params, setting):
    """The parameters of a run of ``params`` with every (effect, eta) of ``setting`` on;
    an effect is a name of the library or an :class:`~bpmpipe.effects.registry.Effect`
    of its own (the mechanisms only pseudo-lab data have, :mod:`bpmpipe.gap.synth`)."""
    out = dict(params)
    for entry, eta in setting:
        out = (effect(entry) if isinstance(entry, str) else entry).at(out, eta)
    return out


def setting_name(setting):
    """``effect@eta`` pairs joined by ``+`` (``base`` for none)."""
    return "+".join(f"{getattr(entry, 'name', entry)}@{eta:g}"
                    for entry, eta in setting) or "base"


@dataclass
class RunStore:
    """The cached runs and specimens of signatures, under one folder.

    Attributes
    ----------
    root : Path
        ``<root>/runs/<test>/s<seed>_<hash>.nc`` and ``<root>/specimens/``.
    campaign_specimen : callable, optional
        ``seed -> path`` of the campaign's specimen file of that seed, reused when its
        ``config_hash`` is that of the run's specimen parameters.
    progress : callable, optional
        Receives a line per run.
    workers : int
        Processes that simulate the missing runs of one batch at once
        (:meth:`prefetch`); 1: every run in this process, one after the other.
    simulated : list
        Run files made by this store (not read from the cache), in order.
    """

    root: Path
    campaign_specimen: object = None
    progress: object = None
    workers: int = 1
    simulated: list = field(default_factory=list)

    def __post_init__(self):
        self.root = Path(self.root)

    def say(self, text):
        if self.progress is not None:
            self.progress(text)

    def run_path(self, test, params):
        """The run file of ``test`` at ``params`` (with the test's own settings)."""
        params = resolve(test.settings().items(), base=params)
        return self.root / "runs" / test.label / \
            f"s{params['specimen.seed']}_{config_hash(params)}.nc"

    def specimen(self, params):
        """The specimen of ``params``: the campaign's when it matches, else a cached or
        new genesis (written atomically)."""
        from bpmpipe.specimen.genesis import make_specimen
        from bpmpipe.specimen.io import load_specimen, save_specimen

        specimen_params = {k: v for k, v in params.items() if k.startswith(SPECIMEN_PREFIXES)}
        key = config_hash(specimen_params)
        seed = params["specimen.seed"]
        if self.campaign_specimen is not None:
            candidate = Path(self.campaign_specimen(seed))
            if candidate.exists() and _file_hash(candidate) == key:
                return load_specimen(candidate)
        path = self.root / "specimens" / f"{params['specimen.shape']}_s{seed}_{key}.nc"
        if path.exists():
            return load_specimen(path)
        self.say(f"signature: genesis of a {params['specimen.shape']} on seed {seed}")
        specimen = make_specimen(params)
        save_specimen(specimen, path, provenance(specimen_params, seed=seed))
        return specimen

    def prefetch(self, jobs):
        """Simulate the runs of ``jobs`` (``(test, params)`` pairs) not cached yet,
        :attr:`workers` processes at a time, so that :meth:`run` then reads them.

        One process takes every run of one packing seed (they share its specimens: one
        genesis each, never two processes making the same file).  A run is the same
        file whichever process made it: each is a serial simulation of its parameters.
        With one worker, or fewer than two seeds to run, nothing happens here and
        :meth:`run` simulates as it goes.
        """
        from concurrent.futures import ProcessPoolExecutor
        from multiprocessing import get_context

        if self.workers < 2:
            return
        by_seed = {}
        for test, params in jobs:
            if not self.run_path(test, params).exists():
                by_seed.setdefault(params["specimen.seed"], []).append((test, params))
        if len(by_seed) < 2:
            return
        # spawn, not fork: the parent may hold BLAS or numba threads a fork would copy
        # mid-flight
        with ProcessPoolExecutor(min(self.workers, len(by_seed)),
                                 mp_context=get_context("spawn")) as pool:
            for seed, made in zip(by_seed, pool.map(
                    _run_batch, [(self.root, self.campaign_specimen, batch)
                                 for batch in by_seed.values()]), strict=True):
                self.simulated += made
                self.say(f"signature: seed {seed}: {len(made)} run(s) simulated in a "
                         "worker process")

    def run(self, test, params):
        """The responses of ``test`` at ``params`` (a cached run, or a new one).

        Returns
        -------
        dict
            Response name -> value (NaN for a run that became unphysical).
        """
        path = self.run_path(test, params)
        params = resolve(test.settings().items(), base=params)
        if not path.exists():
            self._simulate(test, params, path)
            self.simulated.append(path)
        return _responses(path)

    def _simulate(self, test, params, path):
        from bpmpipe.lab.bts import run_bts
        from bpmpipe.lab.triaxial import run_triaxial
        from bpmpipe.lab.ucs import run_ucs

        runner = {"ucs": run_ucs, "bts": run_bts, "triaxial": run_triaxial}[test.kind]
        seed = params["specimen.seed"]
        try:
            # a packing that cannot be made is a lost specimen, like a run that blew up
            result = runner(self.specimen(params), params)
        except SimulationError as error:
            write_failed_run(path, params=params, seed=seed, ranks=1,
                             exit_code=SimulationError.exit_code, message=str(error))
            self.say(f"signature: {test.label} on seed {seed} failed as a simulation: "
                     f"{error}")
            return
        write_run(path, curves=result.curves, responses=result.responses, params=params,
                  provenance=provenance(params, seed=seed),
                  breaks=result.model.gathered_breaks(), test=test.kind)


def _run_batch(task):
    """Worker of :meth:`RunStore.prefetch`: run ``(test, params)`` pairs into the
    store at ``root``; returns the files it made."""
    root, campaign_specimen, batch = task
    store = RunStore(root, campaign_specimen)
    for test, params in batch:
        store.run(test, params)
    return store.simulated


def _file_hash(path):
    """The ``config_hash`` attribute of a specimen file (None if it has none)."""
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return ds.attrs.get("config_hash")
    except (OSError, ValueError) as error:
        raise FileInputError("specimen file", path, f"unreadable ({error})") from None


def _responses(path):
    ds = read_run(path)
    if ds.attrs.get("status", "done") != "done":
        return {}
    return {name: float(ds[name]) for name in ds.data_vars if ds[name].ndim == 0}


@dataclass
class SettingResult:
    """What :func:`measure_setting` measured for one setting.

    Attributes
    ----------
    values : ndarray (S, F)
        Per paired seed, every feature (NaN where not determinable).
    targets : dict
        Mean ``ucs`` and ``young`` over the seeds at the final parameters.
    strength_factor, modulus_factor : float
        The re-tuning scale factors of the final parameters (1 for the base model).
    target_errors : dict
        Remaining relative error of each target, from the base model's mean.
    rounds : int
        Re-tuning rounds run (0 for the base model).
    params : dict
        The final (re-tuned) parameters, seed aside.
    probe_seeds : int
        Paired seeds the first ("as is") round ran on (all of them for the base model).
    """

    values: np.ndarray
    targets: dict
    strength_factor: float = 1.0
    modulus_factor: float = 1.0
    target_errors: dict = field(default_factory=dict)
    rounds: int = 0
    params: dict = field(default_factory=dict)
    probe_seeds: int = 0


def _ucs_by_seed(store, params, seeds, label):
    """UCS and E of the UCS runs at ``params``: ``{target: {seed: value}}``, the seeds
    that determine it only."""
    ucs_test = VirtualTest("ucs")
    found = {name: {} for name in retune.TARGETS}
    store.prefetch([(ucs_test, {**params, "specimen.seed": seed}) for seed in seeds])
    for seed in seeds:
        r = store.run(ucs_test, {**params, "specimen.seed": seed})
        for name, variable in retune.TARGETS.items():
            value = r.get(variable, math.nan)
            if math.isfinite(value):
                found[name][seed] = value
        store.say(f"signature: {label} seed {seed}: UCS "
                  f"{r.get('ucs_pa', math.nan) / 1e6:.2f} MPa, E "
                  f"{r.get('young_pa', math.nan) / 1e9:.2f} GPa")
    return found


def _ucs_targets(store, params, seeds, label):
    """Mean UCS and E over the seeds (NaN-free seeds only) of UCS runs at ``params``."""
    found = _ucs_by_seed(store, params, seeds, label)
    if not all(found.values()):
        raise SimulationError(f"{label}: no seed gave a UCS and E to re-tune on")
    return {name: float(np.mean(list(v.values()))) for name, v in found.items()}


def _paired_targets(store, base_params, params, seeds, label):
    """Mean UCS and E at ``params`` and of the base model, each target over the seeds
    that determine it on both (a paired ratio): ``(reached, aim)``."""
    made = _ucs_by_seed(store, params, seeds, label)
    base = _ucs_by_seed(store, base_params, seeds, "base (probe seeds)")
    reached, aim = {}, {}
    for name in retune.TARGETS:
        both = [seed for seed in seeds if seed in made[name] and seed in base[name]]
        if not both:
            raise SimulationError(f"{label}: no probe seed gave a {name} both with the "
                                  f"setting and without")
        reached[name] = float(np.mean([made[name][seed] for seed in both]))
        aim[name] = float(np.mean([base[name][seed] for seed in both]))
    return reached, aim


def _as_is(store, base_params, params, seeds, probe_seeds, wanted, name):
    """The first round of a setting: ``(strength factor, reached, aim, seeds run)``.

    On the first ``probe_seeds`` seeds, paired with the base model on them; on every
    seed, against ``wanted``, when no probe seed pairs (or no probe is asked for); with
    stronger bonds (:func:`_probe_strength`) when no seed reads as is.
    """
    probe = list(seeds)[:probe_seeds] if probe_seeds else list(seeds)
    if len(probe) < len(seeds):
        try:
            return (1.0, *_paired_targets(store, base_params, params, probe,
                                          f"{name} (as is)"), probe)
        except SimulationError:
            store.say(f"signature: {name}: the probe seeds give no pair; as is on every "
                      "seed")
    try:
        return 1.0, _ucs_targets(store, params, seeds, f"{name} (as is)"), wanted, list(seeds)
    except SimulationError:
        start, reached = _probe_strength(store, params, seeds, name)
        return start, reached, wanted, list(seeds)


def _probe_strength(store, params, seeds, name):
    """The first of :data:`bpmpipe.effects.retune.STRENGTH_PROBES` whose strengthened
    model gives a UCS and E, and those targets; a setting none of them makes readable
    fails with a :class:`SimulationError`."""
    for factor in retune.STRENGTH_PROBES:
        try:
            return factor, _ucs_targets(store, retune.scaled(params, factor, 1.0), seeds,
                                        f"{name} strengths x {factor:g}")
        except SimulationError:
            continue
    raise SimulationError(f"{name}: no seed gave a UCS and E to re-tune on, as is or "
                          f"with strengths x {', '.join(f'{f:g}' for f in retune.STRENGTH_PROBES)}")


def measure_setting(store, base_params, setting, seeds, tests, *, wanted=None,
                    tolerances=None, probe_seeds=None):
    """Run ``tests`` on ``seeds`` at ``setting``, re-tuned to ``wanted`` (see the module
    docstring).

    Parameters
    ----------
    store : RunStore
    base_params : dict
        The calibrated model's resolved parameters.
    setting : tuple of (str, float)
        From :func:`parse_setting`; empty for the base model (then nothing is re-tuned).
    seeds : sequence of int
        The paired packing seeds.
    tests : sequence of VirtualTest
    wanted : dict, optional
        The base model's mean ``ucs`` and ``young`` on the same seeds (required with a
        setting).
    tolerances : dict
        Relative tolerance per target; a round beyond the first is run only when a
        target is off by more.
    probe_seeds : int, optional
        Run the first ("as is") round of a setting on the first ``probe_seeds`` seeds
        only, against the base model's mean on those same seeds (the paired ratio; see
        :data:`bpmpipe.effects.retune.PROBE_SEEDS`).  Every re-tuned round runs on all
        ``seeds``.  Default: all of them.

    Returns
    -------
    SettingResult
    """
    name = setting_name(setting)
    params = apply_setting(base_params, setting)
    if not setting:
        reached = _ucs_targets(store, params, seeds, f"{name} (as is)")
        result = SettingResult(np.empty((0, 0)), reached, params=params,
                               probe_seeds=len(seeds))
    else:
        # the base's runs on the probe seeds are the base job's: read, not re-run
        start, reached, aim, probed = _as_is(store, base_params, params, seeds,
                                             probe_seeds, wanted, name)
        strength, modulus = start, 1.0
        result = SettingResult(np.empty((0, 0)), reached, start, 1.0,
                               retune.target_errors(reached, aim), 0,
                               retune.scaled(params, start, 1.0), len(probed))
        for round_ in range(1, 2 + retune.EXTRA_ROUNDS):
            strength, modulus = retune.next_factors(strength, modulus, reached, aim)
            aim = wanted
            tuned = retune.scaled(params, strength, modulus)
            try:
                reached = _ucs_targets(store, tuned, seeds, f"{name} re-tuned ({round_})")
            except SimulationError:
                # the scaling left the readable range: keep the last readable round
                store.say(f"signature: {name}: re-tuning round {round_} gave no UCS and E "
                          f"on any seed; the last readable round is recorded as reached")
                break
            errors = retune.target_errors(reached, wanted)
            result = SettingResult(np.empty((0, 0)), reached, strength, modulus, errors,
                                   round_, tuned, len(probed))
            store.say(f"signature: {name} re-tuning round {round_}: strengths x "
                      f"{strength:.4f}, moduli x {modulus:.4f}; UCS {errors['ucs']:+.2%}, "
                      f"E {errors['young']:+.2%} from the base model")
            if retune.within(errors, tolerances):
                break
        else:
            store.say(f"signature: {name}: the targets are still off by more than the "
                      f"tolerance after {result.rounds} rounds (UCS "
                      f"{result.target_errors['ucs']:+.2%}, E "
                      f"{result.target_errors['young']:+.2%}); recorded as reached")
        if result.rounds == 0 and result.probe_seeds < len(seeds):
            # the kept round is the as-is one, read on the probe seeds only: its targets
            # and errors are recorded over every seed, as every other round's are
            result.targets = _ucs_targets(store, result.params, seeds,
                                          f"{name} (kept round, every seed)")
            result.target_errors = retune.target_errors(result.targets, wanted)
    store.prefetch([(test, {**result.params, "specimen.seed": seed})
                    for seed in seeds for test in tests])
    rows = []
    for seed in seeds:
        row = []
        for test in tests:
            row += test.values(store.run(test, {**result.params, "specimen.seed": seed}))
        rows.append(row)
    result.values = np.array(rows, float).reshape(len(seeds), len(feature_names(tests)))
    return result


def check_seeds(seeds):
    """Refuse fewer than two paired seeds (no covariance) or repeated seeds."""
    if len(seeds) < 2 or len(set(seeds)) != len(seeds):
        raise InputError("--seeds", len(seeds), "at least 2 distinct paired seeds (5 or more "
                         "for a signature worth using)")
    return list(seeds)
