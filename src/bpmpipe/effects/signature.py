"""An effect's signature: the change it makes in the comparable features.

A signature is measured (by the signature runs) at a few levels eta_1 < ... < eta_K of
one effect, on paired seeds: the same packings at eta = 0 and at each level, so that the
packing scatter cancels in the per-seed difference.  Per level it holds the mean change
of every feature over the seeds and the covariance of that mean (the seeds' sample
covariance of the differences / the number of seeds).

Between measured levels, and between 0 and the first, the signature is interpolated
linearly through (0, 0), which is where it is exact; it is never extrapolated past the
largest measured level.

A feature that is not determinable on some seed (NaN at eta = 0 or at the level) has
its change averaged over the seeds where it is, its variance from those seeds, and no
covariance with other features: it is left out of the covariance (``partial`` lists
it, with ``determined`` the count per level).  Files: :func:`write_signature` and
:func:`read_signature` (netCDF, atomic, with provenance; layout in docs/signatures.md).
"""

import json
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from bpmpipe.data.atomic import atomic_path
from bpmpipe.data.netcdf import check_format, load_netcdf, netcdf_attrs
from bpmpipe.effects.registry import PHYSICAL
from bpmpipe.errors import FileInputError, InputError

#: what a signature file says it is, and the layout version this code writes and reads
SIGNATURE_KIND = "bpmpipe signature"
SIGNATURE_VERSION = 1
#: what errors about a signature file call it
SIGNATURE_FILE = "signature file"


@dataclass
class Signature:
    """The measured signature of one effect (or a ``+``-joined pair of effects).

    Attributes
    ----------
    effect : str
        The effect's name in :data:`bpmpipe.effects.registry.EFFECTS`, or ``"a+b"``.
    kind : str
        ``"physical"`` or ``"numerical"``.
    features : tuple of str
        Feature names of :mod:`bpmpipe.lab.comparable` (with a test prefix where the
        same feature comes from several tests, e.g. ``"triaxial_10MPa:peak_pa"``).
    levels : ndarray (K,)
        The measured levels, increasing, all > 0.
    change : ndarray (K, F)
        Mean change of each feature from eta = 0, over the paired seeds.
    change_cov : ndarray (K, F, F)
        Covariance of that mean change (sample covariance of the per-seed differences
        divided by the number of seeds).
    base : ndarray (F,)
        Mean of each feature at eta = 0 over the same seeds.
    seeds : int
        Number of paired seeds.
    attrs : dict
        Provenance (campaign, tests, seeds, versions).
    """

    effect: str
    kind: str
    features: tuple
    levels: np.ndarray
    change: np.ndarray
    change_cov: np.ndarray
    base: np.ndarray
    seeds: int
    attrs: dict = field(default_factory=dict)

    def __post_init__(self):
        self.levels = np.asarray(self.levels, float)
        self.change = np.asarray(self.change, float)
        self.change_cov = np.asarray(self.change_cov, float)
        self.base = np.asarray(self.base, float)
        k, f = len(self.levels), len(self.features)
        if k == 0 or np.any(self.levels <= 0) or np.any(np.diff(self.levels) <= 0):
            raise InputError("levels", self.levels.tolist(), "must be > 0 and increasing")
        if self.change.shape != (k, f) or self.change_cov.shape != (k, f, f):
            raise InputError("change", self.change.shape,
                             f"must be ({k}, {f}) with covariance ({k}, {f}, {f})")

    @property
    def max_level(self):
        return float(self.levels[-1])

    def determines(self, name):
        """True when the signature holds feature ``name`` with a finite change and
        variance at every level (its runs determined it)."""
        if name not in self.features:
            return False
        k = self.features.index(name)
        return bool(np.all(np.isfinite(self.change[:, k]))
                    and np.all(np.isfinite(self.change_cov[:, k, k])))

    def at(self, eta):
        """Mean change and its covariance at level ``eta`` in [0, largest level].

        Linear between the bracketing levels (eta = 0 has change 0 and no uncertainty);
        the covariance combines the brackets' as (1 - t)^2 C_a + t^2 C_b, treating their
        errors as independent.

        Raises
        ------
        InputError
            ``eta`` outside [0, largest measured level].
        """
        if not 0.0 <= eta <= self.max_level:
            raise InputError(f"eta of {self.effect}", eta,
                             f"must be in [0, {self.max_level:g}], the measured levels "
                             "(a signature is never extrapolated)")
        f = len(self.features)
        levels = np.concatenate([[0.0], self.levels])
        change = np.concatenate([np.zeros((1, f)), self.change])
        cov = np.concatenate([np.zeros((1, f, f)), self.change_cov])
        upper = min(int(np.searchsorted(levels, eta, side="left")), len(levels) - 1)
        upper = max(upper, 1)
        lower = upper - 1
        t = (eta - levels[lower]) / (levels[upper] - levels[lower])
        mean = (1.0 - t) * change[lower] + t * change[upper]
        covariance = (1.0 - t) ** 2 * cov[lower] + t ** 2 * cov[upper]
        return mean, covariance

    def select(self, names):
        """This signature restricted to the features ``names`` (in that order)."""
        index = [self.features.index(n) for n in names]
        return Signature(self.effect, self.kind, tuple(names), self.levels,
                         self.change[:, index], self.change_cov[:, index][:, :, index],
                         self.base[index], self.seeds, dict(self.attrs))


def on_target(signature):
    """``signature`` over its levels up to the last one whose re-tuning held the
    calibration targets, and why the others were left out.

    A signature is the change of the diagnostic features *with the targets held*
    (:mod:`bpmpipe.effects.retune`); a level whose re-tuned runs still miss UCS or E by
    more than the campaign's tolerance (``attrs['retune']``, ``tolerance_ucs``,
    ``tolerance_young``) measures the effect mixed with a miscalibration (at CI size,
    interlocking at eta = 1 kept UCS -14 % and E +8 % after its rounds, with a Poisson
    ratio that fell back from 0.50 to 0.27), and the levels above it would be
    interpolated across it.  So the signature ends below the first such level.  Numerical
    artefacts are kept whole: they make the model-form term, which trimming would shrink.
    The trimmed signature keeps the file's attrs (per-seed values of every level) for
    its provenance; it is for fitting, not for writing back.

    Returns
    -------
    signature : Signature or None
        Unchanged when every level held the targets, or when the file has no re-tuning
        record; None when its first level did not.
    note : dict or None
        ``{"what": effect, "reason": ...}`` naming the levels left out and the misses.
    """
    retuned = signature.attrs.get("retune")
    if signature.kind != PHYSICAL or not isinstance(retuned, dict) \
            or "ucs_error" not in retuned:
        return signature, None
    tolerance = {"ucs": float(signature.attrs.get("tolerance_ucs", np.inf)),
                 "young": float(signature.attrs.get("tolerance_young", np.inf))}
    errors = {k: np.asarray(retuned[f"{k}_error"], float) for k in tolerance}
    held = np.ones(len(signature.levels), bool)
    for k, tol in tolerance.items():
        held &= np.abs(errors[k][:len(held)]) <= tol * (1.0 + 1e-9)
    first_miss = int(np.argmin(held)) if not held.all() else len(held)
    if first_miss == len(held):
        return signature, None

    def error(k, j):
        e = errors[k][j]
        return f"{100 * e:+.1f} %" if np.isfinite(e) else "not determined"

    misses = "; ".join(f"eta {signature.levels[j]:g}: UCS {error('ucs', j)}, E "
                       f"{error('young', j)}" for j in range(len(held)) if not held[j])
    reason = (f"levels from {signature.levels[first_miss]:g} up left out: re-tuning "
              f"missed the targets (tolerances UCS {100 * tolerance['ucs']:g} %, E "
              f"{100 * tolerance['young']:g} %) at {misses}, so the signature ends "
              f"below {signature.levels[first_miss]:g}")
    note = {"what": signature.effect, "reason": reason}
    if first_miss == 0:
        return None, note
    keep = slice(0, first_miss)
    trimmed = Signature(signature.effect, signature.kind, signature.features,
                        signature.levels[keep], signature.change[keep],
                        signature.change_cov[keep], signature.base, signature.seeds,
                        dict(signature.attrs))
    return trimmed, note


def on_target_signatures(signatures):
    """:func:`on_target` over a library: the usable signatures and the notes."""
    kept, notes = [], []
    for sig in signatures:
        trimmed, note = on_target(sig)
        if trimmed is not None:
            kept.append(trimmed)
        if note is not None:
            notes.append(note)
    return kept, notes


def paired_changes(values):
    """Per level, the mean change over the paired seeds, its covariance, and the count
    of seeds on which each feature is determined.

    Parameters
    ----------
    values : ndarray (K + 1, S, F)
        Features per state (eta = 0 first, then each level), seed and feature.

    Returns
    -------
    change : ndarray (K, F)
        Mean over the seeds of (value at the level - value at eta = 0), over the seeds
        where both are determined (NaN with none).
    change_cov : ndarray (K, F, F)
        Covariance of that mean: the sample covariance of the per-seed differences
        divided by the number of seeds, over the seeds where every feature is
        determined; a feature undeterminable on some seed gets only its own variance
        (from its seeds, NaN with fewer than two) and no covariance.
    determined : ndarray (K, F) of int
        Seeds on which each feature's difference is determined.
    """
    values = np.asarray(values, float)
    diff = values[1:] - values[:1]
    ok = np.isfinite(diff)
    determined = ok.sum(axis=1)
    k, _, f = diff.shape
    change = np.full((k, f), np.nan)
    cov = np.zeros((k, f, f))
    for level in range(k):
        for j in range(f):
            d = diff[level, ok[level, :, j], j]
            if len(d):
                change[level, j] = d.mean()
            cov[level, j, j] = d.var(ddof=1) / len(d) if len(d) >= 2 else np.nan
        full = ok[level].all(axis=0) & (determined[level] >= 2)
        if full.any():
            d = diff[level][:, full]
            block = np.atleast_2d(np.cov(d, rowvar=False, ddof=1)) / d.shape[0]
            cov[level][np.ix_(full, full)] = block
    return change, cov, determined


def estimate(effect, kind, features, levels, values, seeds, attrs=None):
    """A :class:`Signature` from the features of paired runs (:func:`paired_changes`).

    ``values`` is (K + 1, S, F): eta = 0 first; ``seeds`` the S paired seeds.  The
    per-seed values, the counts and the features left out of the covariance go into
    ``attrs`` (``values``, ``determined``, ``partial``, ``seed_list``).
    """
    values = np.asarray(values, float)
    change, cov, determined = paired_changes(values)
    counts = np.isfinite(values[0]).sum(axis=0)
    base = np.where(counts > 0, np.nansum(values[0], axis=0) / np.maximum(counts, 1), np.nan)
    n = len(seeds)
    partial = {name: [int(c) for c in determined[:, j]]
               for j, name in enumerate(features) if (determined[:, j] < n).any()}
    record = {**(attrs or {}), "values": values, "determined": determined,
              "partial": partial, "seed_list": [int(s) for s in seeds]}
    return Signature(effect, kind, tuple(features), levels, change, cov, base, n, record)


def independent_flags(features):
    """1 for each ``<test>:<feature>`` that is not a function of other features of the
    same test here (:func:`bpmpipe.lab.comparable.independent`), else 0."""
    from bpmpipe.lab.comparable import BY_NAME, independent

    by_test = {}
    for name in features:
        test, _, bare = name.rpartition(":")
        by_test.setdefault(test, []).append(bare)
    keep = set()
    for test, names in by_test.items():
        kept = independent([n for n in names if n in BY_NAME])
        keep |= {f"{test}:{n}" if test else n for n in kept}
    return [int(name in keep) for name in features]


#: attrs of a Signature stored as variables, not as netCDF attributes
_ARRAY_ATTRS = ("values", "determined", "partial", "seed_list", "retune")


def write_signature(signature, path, provenance):
    """Write ``signature`` to a netCDF file atomically.

    Parameters
    ----------
    signature : Signature
        With ``attrs`` from :func:`estimate` (``values``, ``determined``,
        ``seed_list``) and, optionally, ``retune`` (per level: ``strength_factor``,
        ``modulus_factor``, ``ucs_error``, ``young_error``, ``rounds``, ``probe_seeds``:
        the seeds its as-is round ran on; a file without it ran that round on every seed).
    path : str or Path
    provenance : dict
        From :func:`bpmpipe.data.provenance.provenance`, plus what the caller records
        (campaign, tests, seed origin).
    """
    from bpmpipe.lab.comparable import BY_NAME

    a = signature.attrs
    features = list(signature.features)
    bare = [name.split(":", 1)[-1] for name in features]
    se = np.sqrt(np.diagonal(signature.change_cov, axis1=1, axis2=2))
    data = {
        "change": (("level", "feature"), signature.change,
                   {"long_name": "mean change from eta = 0 over the paired seeds"}),
        "change_se": (("level", "feature"), se,
                      {"long_name": "standard error of the mean change"}),
        "change_cov": (("level", "feature", "feature_b"), signature.change_cov,
                       {"long_name": "covariance of the mean change (seeds' sample "
                        "covariance / seeds; 0 off the diagonal for a partial feature)"}),
        "base": (("feature",), signature.base, {"long_name": "mean at eta = 0"}),
        "units": (("feature",), np.array([BY_NAME[b].unit if b in BY_NAME else "1"
                                          for b in bare], dtype=object)),
        "independent": (("feature",), np.array(independent_flags(features), np.int8),
            {"long_name": "1: counts as evidence of its own; 0: a function of other "
             "features here (bpmpipe.lab.comparable.independent)"}),
    }
    if "values" in a:
        data["value"] = (("state", "seed", "feature"), np.asarray(a["values"], float),
                         {"long_name": "feature per state (eta = 0, then each level) "
                          "and paired seed"})
        data["determined"] = (("level", "feature"), np.asarray(a["determined"], np.int32),
                              {"long_name": "seeds on which the change is determined"})
    for key, values in a.get("retune", {}).items():
        data[f"retune_{key}"] = (("level",), np.asarray(values, float))
    coords = {"level": signature.levels, "feature": np.array(features, dtype=object),
              "feature_b": np.array(features, dtype=object)}
    if "values" in a:
        coords["state"] = np.concatenate([[0.0], signature.levels])
        coords["seed"] = np.asarray(a["seed_list"], np.int64)
    plain = {k: v for k, v in a.items() if k not in _ARRAY_ATTRS}
    attrs = {**netcdf_attrs(SIGNATURE_KIND, SIGNATURE_VERSION),
             "title": f"bpmpipe signature of {signature.effect}",
             "effect": signature.effect, "effect_kind": signature.kind,
             "seeds": int(signature.seeds),
             "partial_json": json.dumps(a.get("partial", {})),
             "covariance_note": ("features of partial_json (seeds determined per level) "
                                 "are undeterminable on some seed: their change is the "
                                 "mean over the seeds that determine it, their variance "
                                 "from those seeds, and they have no covariance with "
                                 "other features"),
             "attrs_json": json.dumps(plain, sort_keys=True, default=str),
             **{k: v for k, v in provenance.items() if v is not None}}
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")


def read_signature(path):
    """Read and check a signature file.

    Returns
    -------
    Signature
        ``attrs`` holds the caller's record, ``values``, ``determined``, ``partial``,
        ``seed_list``, ``retune``, ``independent`` (feature names) and ``file`` (the
        file's global attributes).

    Raises
    ------
    FileInputError
        Missing, unreadable, another kind of file or a newer layout, variables missing,
        shapes that disagree, a change that is not finite where it is determined, or a
        covariance that is not symmetric.
    """
    ds = load_netcdf(path, SIGNATURE_FILE)
    check_format(ds, path, SIGNATURE_FILE, SIGNATURE_KIND, SIGNATURE_VERSION)
    missing = [v for v in ("change", "change_cov", "base") if v not in ds]
    if missing or "effect" not in ds.attrs:
        raise FileInputError(SIGNATURE_FILE, path, "not a signature file: missing "
                             + ", ".join(missing or ["the effect attribute"]))
    features = tuple(str(f) for f in ds["feature"].values)
    cov = ds["change_cov"].values
    if cov.shape[1:] != (len(features), len(features)):
        raise FileInputError(SIGNATURE_FILE, path, "covariance shape does not match the "
                             "features")
    finite = np.isfinite(cov)
    if not np.allclose(np.where(finite, cov, 0.0), np.where(finite, cov, 0.0)
                       .transpose(0, 2, 1), rtol=1e-12, atol=0.0):
        raise FileInputError(SIGNATURE_FILE, path, "covariance is not symmetric")
    record = json.loads(ds.attrs.get("attrs_json", "{}"))
    record["partial"] = json.loads(ds.attrs.get("partial_json", "{}"))
    if "value" in ds:
        record["values"] = ds["value"].values
        record["determined"] = ds["determined"].values
        record["seed_list"] = [int(s) for s in ds["seed"].values]
        bad = np.isnan(ds["change"].values) & (ds["determined"].values > 0)
        if bad.any():
            raise FileInputError(SIGNATURE_FILE, path, "a change is NaN where seeds "
                                 "determine it")
    record["retune"] = {name[len("retune_"):]: ds[name].values.tolist()
                        for name in ds.data_vars if name.startswith("retune_")}
    record["independent"] = [f for f, i in zip(features, ds["independent"].values,
                                               strict=True) if i]
    record["file"] = dict(ds.attrs)
    try:
        return Signature(str(ds.attrs["effect"]), str(ds.attrs["effect_kind"]), features,
                         ds["level"].values, ds["change"].values, cov, ds["base"].values,
                         int(ds.attrs["seeds"]), record)
    except InputError as error:
        raise FileInputError(SIGNATURE_FILE, path, str(error)) from None
