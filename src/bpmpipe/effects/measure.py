"""Measuring signatures on a campaign's calibrated model.

:class:`CalibratedModel` is what a signature starts from: the campaign's physics
(``config/physics.yaml``) with the pick of ``optimum.json`` ("natural" factor values),
the campaign's tolerances on its targets (``validation.tolerance`` of
``config/campaign.yaml``) and its specimen files.  :func:`measure_signature` runs the
base model and each level of an effect on the same paired seeds
(:func:`bpmpipe.effects.runs.measure_setting`) and estimates the signature from the
per-seed differences (:func:`bpmpipe.effects.signature.estimate`);
:func:`measure_interaction` measures how far two effects' signatures fail to add.
"""

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bpmpipe import params as parameters
from bpmpipe.campaign.convergence import calibrated_parameters, campaign_seeds
from bpmpipe.campaign.layout import CampaignLayout
from bpmpipe.data.yamlio import load_yaml
from bpmpipe.effects import retune
from bpmpipe.effects.registry import PHYSICAL, effect
from bpmpipe.effects.runs import (
    RunStore,
    check_seeds,
    feature_names,
    measure_setting,
)
from bpmpipe.effects.signature import estimate
from bpmpipe.errors import FileInputError, InputError


@dataclass(frozen=True)
class CalibratedModel:
    """A campaign's calibrated model.

    Attributes
    ----------
    layout : CampaignLayout
    params : dict
        Every parameter, resolved: the physics with the pick's factors.
    pick : dict
        The pick's factor values.
    tolerances : dict
        Target name (``ucs``, ``young``) -> relative tolerance.
    """

    layout: CampaignLayout
    params: dict
    pick: dict
    tolerances: dict

    @classmethod
    def from_campaign(cls, folder):
        """Read the calibrated model of the campaign in ``folder``.

        Raises
        ------
        InputError, FileInputError
            No such campaign, no pick (targets unreachable), or no tolerance for a
            target in its record.
        """
        layout = CampaignLayout(folder)
        if not layout.root.is_dir():
            raise FileInputError("--campaign", folder, "no such campaign folder")
        base, pick = calibrated_parameters(layout)
        params = parameters.resolve(pick, base=base)
        record = load_yaml(Path(layout.record), role="campaign record") or {}
        tolerance = (record.get("validation") or {}).get("tolerance") or {}
        missing = [name for name in retune.TARGETS if tolerance.get(name) is None]
        if missing:
            raise InputError("--campaign", str(folder), "a campaign record with "
                             f"validation.tolerance for {', '.join(missing)}")
        return cls(layout, params, dict(pick),
                   {name: float(tolerance[name]) for name in retune.TARGETS})

    def seeds(self, count, first_seed=None):
        """``count`` paired seeds: the design's packing seeds, in order (their specimens
        are reused), then seeds no run of the campaign used; or fresh ones from
        ``first_seed``."""
        if first_seed is not None:
            if first_seed < 0:
                raise InputError("--first-seed", first_seed, "a packing seed >= 0")
            return list(range(first_seed, first_seed + count))
        return campaign_signature_seeds(self.layout, count)

    def store(self, folder, progress=None, workers=1):
        """A :class:`RunStore` in ``folder`` that reuses the campaign's specimens and
        simulates with ``workers`` processes."""
        return RunStore(folder, self.layout.specimen, progress, workers)


def campaign_signature_seeds(layout, count):
    """The default paired seeds of a campaign's signatures (:meth:`CalibratedModel.seeds`):
    the design's seeds first, so the Snakefile can name their specimens before any run."""
    import pandas as pd

    design = []
    if Path(layout.design).exists():
        design = sorted({int(s) for s in pd.read_csv(layout.design)["seed"]})
    start = max(campaign_seeds(layout), default=0) + 1
    return (design + list(range(start, start + count)))[:count]


def measure_base(model, store, seeds, tests):
    """The base model's runs on ``seeds``: a :class:`~bpmpipe.effects.runs.SettingResult`."""
    return measure_setting(store, model.params, (), check_seeds(seeds), tests)


def measure_signature(model, store, name, levels, seeds, tests,
                      progress: Callable[[str], None] | None = None, attrs=None):
    """The signature of effect ``name`` at ``levels`` on ``seeds`` with ``tests``.

    Returns
    -------
    Signature
        ``attrs`` records the levels' re-tuning (``retune``: strength and modulus
        factors, remaining UCS and E errors, rounds) besides :func:`estimate`'s.
    """
    entry = effect(name)
    levels = sorted(levels)
    if not levels or levels[0] <= 0.0 or len(set(levels)) != len(levels):
        raise InputError("--levels", ",".join(f"{v:g}" for v in levels),
                         "distinct levels > 0")
    for eta in levels:
        entry.check_level(eta)
    seeds = check_seeds(seeds)
    base = measure_base(model, store, seeds, tests)
    results = []
    for eta in levels:
        if progress:
            progress(f"signature {name}: level {eta:g} on {len(seeds)} seeds")
        results.append(measure_setting(store, model.params, ((name, eta),), seeds, tests,
                                       wanted=base.targets, tolerances=model.tolerances,
                                       probe_seeds=retune.PROBE_SEEDS))
    values = np.stack([base.values] + [r.values for r in results])
    record = {**(attrs or {}), **_retune_record(model, base, results)}
    return estimate(name, entry.kind, feature_names(tests), levels, values, seeds, record)


def _retune_record(model, base, results):
    """What a signature file records of its levels' re-tuning (``retune``, per level of
    ``results``), the campaign's tolerances and the base model's targets, which
    :func:`bpmpipe.effects.signature.on_target` judges the levels by."""
    return {"retune": {"strength_factor": [r.strength_factor for r in results],
                       "modulus_factor": [r.modulus_factor for r in results],
                       "ucs_error": [r.target_errors["ucs"] for r in results],
                       "young_error": [r.target_errors["young"] for r in results],
                       "rounds": [r.rounds for r in results],
                       "probe_seeds": [r.probe_seeds for r in results]},
            "tolerance_ucs": model.tolerances["ucs"],
            "tolerance_young": model.tolerances["young"],
            "base_ucs_pa": base.targets["ucs"], "base_young_pa": base.targets["young"]}


def measure_interaction(model, store, setting, seeds, tests, attrs=None):
    """The measured interaction of two effects at one level pair: a ``+`` signature.

    On paired seeds s the base model, each effect alone and both together are run
    (each re-tuned to the targets, the singles as a signature's levels are, so their
    runs are shared with the singles' signatures at those levels); the per-seed
    interaction is i_s = v_AB - v_A - v_B + v_0 (:mod:`bpmpipe.effects.additivity`).

    Returns
    -------
    Signature
        Effect ``"a+b"``, one level, the product a b of the two levels, whose change is
        the mean interaction over the seeds and its covariance (the joint change minus
        the singles' changes; :func:`bpmpipe.gap.fit.fit_pairs` divides it by a b).  Its
        ``base`` is the singles' additive prediction v_A + v_B - v_0, and ``attrs``
        records ``interaction_effects``, ``interaction_levels`` and the joint runs'
        re-tuning (``retune``, as a signature's one level).
    """
    if len(setting) != 2:
        raise InputError("--effects", ",".join(name for name, _ in setting),
                         "two effect names, comma-separated")
    (first, a), (second, b) = sorted(setting)
    kinds = {effect(first).kind, effect(second).kind}
    if kinds != {PHYSICAL}:
        raise InputError("--effects", f"{first},{second}", "two physical effects (a "
                         "numerical artefact's interaction is not fitted)")
    seeds = check_seeds(seeds)
    base = measure_base(model, store, seeds, tests)
    runs = [measure_setting(store, model.params, part, seeds, tests, wanted=base.targets,
                            tolerances=model.tolerances, probe_seeds=retune.PROBE_SEEDS)
            for part in (((first, a),), ((second, b),), ((first, a), (second, b)))]
    additive = runs[0].values + runs[1].values - base.values
    record = {**(attrs or {}), "interaction_effects": [first, second],
              "interaction_levels": [a, b], **_retune_record(model, base, runs[2:])}
    return estimate(f"{first}+{second}", PHYSICAL, feature_names(tests), [a * b],
                    np.stack([additive, runs[2].values]), seeds, record)
