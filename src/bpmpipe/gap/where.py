"""Where the model departs from the lab: a standardized discrepancy per feature.

For each feature f (Kennedy & O'Hagan 2001: lab = model + discrepancy + noise; the
discrepancy is tested against the noise of both sides and the model-form uncertainty,
as in the implausibility of history matching, Craig et al. 1997, Vernon et al. 2010)

    z_f = (lab mean - model mean) / sqrt(v_lab / n_lab + v_model / n_seeds + v_form),

v_lab the replicates' variance (or a stated sd^2), v_model the variance over the model's
seeds, v_form the model-form term, the sum of two independent errors:

* the numerical artefacts (resolution, loading rate, ...): artefact a could have moved
  the feature by up to m_af = max |signature change| over its levels in [0, L_a] (L_a
  its plausible level, by default its largest measured one); that largest change is
  taken as one standard deviation of an independent error, so v_art = sum_a m_af^2.
  The signatures' own sampling noise is left in m_af on purpose: it also stands for
  what the artefacts do away from the pick, where no signature was measured (debiased,
  a false gap of z -6.8 came out on a control's BTS: docs/gap.md, *Limits*).
* the solution family (:func:`family_variance`): the targets do not identify the base
  factors, so the rock may be any member of the family as well as the pick; the
  members' changes from the pick, paired on the same packings, give
  v_fam = mean_m max(0, d_mf^2 - var d_mf): the parameter uncertainty of a calibrated
  prediction (Kennedy & O'Hagan 2001).

The two-sided p of z is read from Student's t with the Welch-Satterthwaite degrees of
freedom of the two estimated variances (the model-form term and a stated sd count as
known), so that three replicates and five seeds are not read as a normal z.  The
features are tested together with Holm's step-down correction (Holm 1979), which holds
the family-wise error rate at ``alpha`` under any dependence between the features.
"""

import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import t as student_t

from bpmpipe.data.jsonable import plain
from bpmpipe.effects.registry import NUMERICAL
from bpmpipe.errors import InputError
from bpmpipe.gap.residual import Residual
from bpmpipe.gap.shrinkage import shrunk_covariance
from bpmpipe.gap.thresholds import ALPHA
from bpmpipe.lab.comparable import BY_NAME, independent

#: curve stages in the order a compression curve passes them
STAGES = ("toe", "linear", "pre-peak", "crack growth", "peak", "post-peak")


def split_name(name):
    """(test prefix or None, comparable feature name) of ``"test:feature"`` or
    ``"feature"``."""
    prefix, _, base = name.rpartition(":")
    return (prefix or None), base


def test_of(name):
    """The test that gives feature ``name``: its prefix, else the comparable's tests."""
    prefix, base = split_name(name)
    return prefix or "|".join(BY_NAME[base].tests)


def independent_names(names):
    """Those of ``names`` that are not functions of others from the same test
    (:func:`bpmpipe.lab.comparable.independent`, per test prefix)."""
    groups = {}
    for name in names:
        prefix, base = split_name(name)
        groups.setdefault(prefix, []).append(base)
    kept = {(prefix, base) for prefix, bases in groups.items()
            for base in independent(bases)}
    return [n for n in names if split_name(n) in kept]


def holm(p):
    """Holm's step-down adjusted p-values (Holm 1979): with p sorted increasingly,
    p~_(i) = max_{j <= i} min(1, (m - j + 1) p_(j))."""
    p = np.asarray(p, float)
    m = len(p)
    order = np.argsort(p, kind="stable")
    stepped = np.minimum(1.0, (m - np.arange(m)) * p[order])
    adjusted = np.empty(m)
    adjusted[order] = np.maximum.accumulate(stepped)
    return adjusted


def model_form_variance(names, artefacts, levels=None):
    """v_art per feature: sum over the artefacts of the square of the largest change
    their signature makes within [0, plausible level] (module docstring).

    Parameters
    ----------
    names : sequence of str
    artefacts : sequence of bpmpipe.effects.signature.Signature
        Numerical artefacts only.
    levels : dict, optional
        Plausible level per artefact name; default its largest measured level.

    Returns
    -------
    variance : ndarray (F,)
    covered : list of list of str
        Per feature, the artefacts whose signature holds it.
    """
    levels = levels or {}
    variance = np.zeros(len(names))
    covered = [[] for _ in names]
    for sig in artefacts:
        if sig.kind != NUMERICAL:
            raise InputError("artefacts", sig.effect,
                             "only numerical artefacts make the model-form term")
        level = min(levels.get(sig.effect, sig.max_level), sig.max_level)
        nodes = [sig.at(eta)[0] for eta in (*sig.levels[sig.levels < level], level)]
        # a feature the artefact's runs could not determine (NaN change) gets nothing
        # from it and is not counted as covered by it
        finite = np.where(np.isfinite(nodes), np.abs(nodes), np.nan)
        determined = np.any(np.isfinite(finite), axis=0)
        largest = np.max(np.nan_to_num(finite, nan=0.0), axis=0)
        for i, name in enumerate(names):
            if name in sig.features and determined[sig.features.index(name)]:
                variance[i] += largest[sig.features.index(name)] ** 2
                covered[i].append(sig.effect)
    return variance, covered


def family_variance(changes):
    """v_fam per feature: the mean over the family's members of the squared mean change
    from the pick, less its sampling variance (floored at 0; module docstring).

    Parameters
    ----------
    changes : sequence of array (S, F)
        Per member, its features less the pick's on the same packings (paired), NaN
        where either side did not give the feature.

    Returns
    -------
    ndarray (F,)
        0 for a feature no member determined (on at least 2 packings).
    """
    changes = [np.asarray(c, float) for c in changes]
    if not changes:
        return np.zeros(0)
    excess = np.zeros(changes[0].shape[1])
    members = np.zeros(changes[0].shape[1])
    for change in changes:
        n = np.sum(np.isfinite(change), axis=0)
        ok = n >= 2
        with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a feature NaN on every seed
            mean = np.nanmean(change, axis=0)
            noise = np.nanvar(change, axis=0, ddof=1) / n
        excess += np.where(ok, np.clip(np.nan_to_num(mean ** 2 - noise), 0.0, None), 0.0)
        members += ok
    return np.divide(excess, members, out=np.zeros_like(excess), where=members > 0)


def family_of(family, names):
    """The family variance of each of ``names`` from the mapping ``family`` (0 where it
    has none), checked: finite, >= 0, and every key a feature of ``names``."""
    if family is None:
        return np.zeros(len(names))
    if not hasattr(family, "items"):
        raise InputError("family", type(family).__name__, "a mapping feature name -> "
                         "variance (bpmpipe.gap.repick.family_spread)")
    unknown = sorted(set(family) - set(names))
    if unknown:
        raise InputError("family", ", ".join(map(str, unknown)),
                         "features of the lab data or the model")
    for name, value in family.items():
        try:
            ok = np.isfinite(float(value)) and float(value) >= 0.0
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise InputError(f"family[{name}]", value, "a variance, finite and >= 0")
    return np.array([float(family.get(n, 0.0)) for n in names])


def _lab_variance(row):
    """(variance of one measurement, count, replicated, degrees of freedom) or a reason."""
    n = row.get("n") or 1
    sd = row.get("sd")
    if sd is None or not np.isfinite(sd):
        return ("a single replicate with no stated sd" if n <= 1
                else f"{n} replicates but no sd")
    stated = bool(row.get("sd_stated", n <= 1))
    return float(sd) ** 2, int(n), not stated, (np.inf if stated else n - 1.0)


@dataclass
class GapMap:
    """Per-feature discrepancies (see the module docstring).

    Attributes
    ----------
    rows : list of dict
        Per concluded feature: ``feature``, ``test``, ``stage``, ``lab_mean``,
        ``model_mean``, ``difference``, ``var_lab``, ``var_model``, ``var_form`` (the
        model-form term: ``var_artefacts`` + ``var_family``), ``form_from`` (the
        artefacts, and ``solution family``, that made it), ``z``, ``df``, ``p``,
        ``p_adjusted``, ``significant``, ``function_of_others``.
    cannot_conclude : list of dict
        ``{feature, reason}`` for every feature that could not be tested.
    residual : Residual or None
        Lab - model over the non-redundant concluded features, for the attribution.
    alpha : float
    correction : str
    """

    rows: list
    cannot_conclude: list
    residual: Residual | None
    alpha: float = ALPHA
    correction: str = "Holm (step-down, family-wise error rate)"
    attrs: dict = field(default_factory=dict)

    def significant(self):
        """Names of the features whose Holm-adjusted p is below ``alpha``."""
        return [r["feature"] for r in self.rows if r["significant"]]

    def by_stage(self):
        """Per curve stage: its features, the largest |z| and the significant ones."""
        out = {}
        for stage in STAGES:
            rows = [r for r in self.rows if r["stage"] == stage]
            if rows:
                out[stage] = {"features": [r["feature"] for r in rows],
                              "max_abs_z": max(abs(r["z"]) for r in rows),
                              "significant": [r["feature"] for r in rows if r["significant"]]}
        return out

    def to_json(self):
        """A JSON-able dict (``rows``, ``by_stage``, ``cannot_conclude``, ...)."""
        return plain({"correction": self.correction, "alpha": self.alpha,
                      "rows": self.rows, "by_stage": self.by_stage(),
                      "significant": self.significant(),
                      "cannot_conclude": self.cannot_conclude,
                      "residual_features": list(self.residual.names) if self.residual
                      else [], **self.attrs})


def discrepancy(lab, model_names, model_seeds, artefacts=(), artefact_levels=None,
                alpha=ALPHA, family=None):
    """The standardized lab-model discrepancy of every feature, Holm-corrected.

    Parameters
    ----------
    lab : mapping
        Feature name -> ``{"mean", "sd", "n"}`` (sd of one replicate; ``n`` replicates;
        ``sd_stated`` True when ``sd`` is a stated measurement sd rather than the
        replicates' scatter; with ``n`` = 1 or missing a given sd counts as stated).
    model_names : sequence of str
        The model's feature names, the columns of ``model_seeds``.
    model_seeds : array (seeds, F)
        The features of the calibrated model on each fresh seed (NaN where a seed did
        not give a feature).
    artefacts : sequence of Signature
        The numerical artefacts' signatures, for the model-form term.
    artefact_levels : dict, optional
        Plausible level per artefact (default: its largest measured level).
    alpha : float
    family : mapping, optional
        Feature name -> the solution family's variance (:func:`family_variance`);
        default none.

    Returns
    -------
    GapMap
    """
    model_names = list(model_names)
    seeds = np.asarray(model_seeds, float)
    if seeds.ndim != 2 or seeds.shape[1] != len(model_names):
        raise InputError("model_seeds", np.shape(seeds),
                         f"must be (seeds, {len(model_names)}), one column per model feature")
    if not 0.0 < alpha < 1.0:
        raise InputError("alpha", alpha, "must be in (0, 1)")
    names = list(dict.fromkeys([*lab, *model_names]))
    artefact_var, form_from = model_form_variance(names, artefacts, artefact_levels)
    family_var = family_of(family, names)
    form_var = artefact_var + family_var
    form_from = [[*sources, "solution family"] if v > 0.0 else sources
                 for sources, v in zip(form_from, family_var, strict=True)]
    rows, cannot = [], []
    for i, name in enumerate(names):
        prefix, base = split_name(name)
        if base not in BY_NAME:
            cannot.append({"feature": name, "reason": "not a comparable feature "
                           "(bpmpipe.lab.comparable)"})
            continue
        row = lab.get(name)
        if name not in model_names:
            cannot.append({"feature": name, "reason": "absent from the model's features"})
            continue
        if row is None or row.get("mean") is None or not np.isfinite(row["mean"]):
            cannot.append({"feature": name, "reason": "absent from the lab data"})
            continue
        lab_noise = _lab_variance(row)
        if isinstance(lab_noise, str):
            cannot.append({"feature": name, "reason": lab_noise})
            continue
        v_lab, n_lab, _, df_lab = lab_noise
        column = seeds[:, model_names.index(name)]
        column = column[np.isfinite(column)]
        if len(column) < 2:
            cannot.append({"feature": name, "reason": f"{len(column)} model seed(s) gave "
                           "it: the model's scatter needs at least 2"})
            continue
        v_model = column.var(ddof=1) / len(column)
        total = v_lab / n_lab + v_model + form_var[i]
        if total <= 0.0:
            cannot.append({"feature": name, "reason": "no uncertainty on either side "
                           "(zero scatter in lab and model, no model-form term)"})
            continue
        spread = (v_lab / n_lab) ** 2 / df_lab + v_model ** 2 / (len(column) - 1)
        df = total ** 2 / spread if spread > 0 else np.inf
        difference = row["mean"] - column.mean()
        z = difference / np.sqrt(total)
        rows.append({"feature": name, "test": test_of(name), "stage": BY_NAME[base].stage,
                     "lab_mean": float(row["mean"]), "model_mean": float(column.mean()),
                     "difference": float(difference), "var_lab": v_lab / n_lab,
                     "var_model": float(v_model), "var_form": float(form_var[i]),
                     "var_artefacts": float(artefact_var[i]),
                     "var_family": float(family_var[i]),
                     "form_from": form_from[i], "z": float(z), "df": float(df),
                     "p": float(2.0 * student_t.sf(abs(z), df))})
    for row, adjusted in zip(rows, holm([r["p"] for r in rows]), strict=True):
        row["p_adjusted"] = float(adjusted)
        row["significant"] = bool(adjusted < alpha)
    concluded = [r["feature"] for r in rows]
    kept = independent_names(concluded)
    for r in rows:
        r["function_of_others"] = r["feature"] not in kept
    residual = _residual(lab, model_names, seeds, kept, form_var, names, cannot)
    return GapMap(rows, cannot, residual, alpha)


def _residual(lab, model_names, seeds, kept, form_var, names, cannot):
    """The Residual over ``kept``, on the seeds that gave every one of them."""
    if not kept:
        return None
    columns = seeds[:, [model_names.index(n) for n in kept]]
    complete = columns[np.all(np.isfinite(columns), axis=1)]
    if len(complete) < 2:
        cannot.append({"feature": ", ".join(kept), "reason": "fewer than 2 model seeds "
                       "gave all of these features: no joint covariance for attribution"})
        return None
    noise = [_lab_variance(lab[n]) for n in kept]
    # on the complete seeds alone a feature may have no scatter left at all (a discrete
    # feature such as the stress at the largest tangent, equal on the seeds that remain)
    total = (np.array([v[0] / v[1] for v in noise]) + complete.var(axis=0, ddof=1)
             + form_var[[names.index(n) for n in kept]])
    if not np.all(total > 0):
        for n in np.array(kept)[~(total > 0)]:
            cannot.append({"feature": str(n), "reason": "no uncertainty on the model seeds "
                           "that gave every attributed feature, nor in the lab or the model "
                           "form: left out of the attribution"})
        return _residual(lab, model_names, seeds, [n for n, t in zip(kept, total, strict=True)
                                                   if t > 0], form_var, names, cannot)
    return Residual(tuple(kept),
                    np.array([lab[n]["mean"] for n in kept]) - complete.mean(axis=0),
                    np.array([v[0] for v in noise]), np.array([v[1] for v in noise], float),
                    np.array([v[2] for v in noise]), shrunk_covariance(complete),
                    len(complete), form_var[[names.index(n) for n in kept]])
