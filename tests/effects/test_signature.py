"""The signature estimate from paired runs, its netCDF file and the additivity check:
exact answers on constructed values (no simulation)."""

import math

import numpy as np
import pytest
import xarray as xr

from bpmpipe.effects.additivity import additivity, interaction
from bpmpipe.effects.signature import (
    SIGNATURE_KIND,
    Signature,
    estimate,
    independent_flags,
    on_target,
    on_target_signatures,
    paired_changes,
    read_signature,
    write_signature,
)
from bpmpipe.errors import FileInputError

FEATURES = ["ucs:peak_pa", "ucs:young_pa", "ucs:sigma_cd_pa"]


def _values(rng, seeds=5):
    """(3 states, seeds, 3 features): a packing term shared by the states of a seed."""
    packing = rng.normal(0.0, 10.0, (1, seeds, 3))
    shift = np.array([[0.0, 0.0, 0.0], [1.0, -2.0, 3.0], [2.0, -4.0, 6.0]])[:, None, :]
    noise = rng.normal(0.0, 0.5, (3, seeds, 3))
    return packing + shift + noise


def test_paired_changes_are_the_mean_and_covariance_of_the_per_seed_differences():
    values = _values(np.random.default_rng(1))
    change, cov, determined = paired_changes(values)
    diff = values[1:] - values[:1]
    np.testing.assert_allclose(change, diff.mean(axis=1), rtol=0, atol=1e-12)
    for level in range(2):
        np.testing.assert_allclose(cov[level], np.cov(diff[level], rowvar=False) / 5,
                                   rtol=1e-12, atol=0)
    assert (determined == 5).all()
    # the packing term (sd 10) cancels: the change is within the noise of its shift
    assert abs(change[0, 0] - 1.0) < 1.5


def test_a_feature_undeterminable_on_a_seed_is_left_out_of_the_covariance():
    values = _values(np.random.default_rng(2))
    values[2, 1, 2] = np.nan  # sigma_cd not determinable on seed 2 at level 2
    change, cov, determined = paired_changes(values)
    d = values[2, :, 2] - values[0, :, 2]
    ok = np.isfinite(d)
    assert determined[1].tolist() == [5, 5, 4]
    assert change[1, 2] == pytest.approx(d[ok].mean(), abs=1e-12)
    assert cov[1, 2, 2] == pytest.approx(d[ok].var(ddof=1) / 4, rel=1e-12)
    assert cov[1, 2, 0] == cov[1, 0, 2] == 0.0
    full = values[2, :, :2] - values[0, :, :2]
    np.testing.assert_allclose(cov[1, :2, :2], np.cov(full, rowvar=False) / 5, rtol=1e-12)
    signature = estimate("platen_friction", "physical", FEATURES, [0.25, 0.5], values,
                         [1, 2, 3, 4, 5])
    assert signature.attrs["partial"] == {"ucs:sigma_cd_pa": [5, 4]}


def test_the_signature_of_identical_states_is_zero():
    values = _values(np.random.default_rng(3))
    same = np.stack([values[0]] * 3)
    change, cov, _ = paired_changes(same)
    assert (change == 0.0).all() and (cov == 0.0).all()


def test_netcdf_round_trip(tmp_path):
    values = _values(np.random.default_rng(4))
    values[1, 3, 2] = np.nan
    attrs = {"campaign": "results/x", "retune": {"strength_factor": [0.9, 0.8],
                                                  "modulus_factor": [1.0, 0.99],
                                                  "rounds": [1, 2]}}
    written = estimate("platen_friction", "physical", FEATURES, [0.25, 0.5], values,
                       [1, 2, 3, 4, 5], attrs)
    path = tmp_path / "s.nc"
    write_signature(written, path, {"bpmpipe_version": "test", "seed": 1})
    read = read_signature(path)
    assert read.effect == "platen_friction" and read.kind == "physical"
    assert read.features == tuple(FEATURES)
    for name in ("levels", "change", "change_cov", "base"):
        np.testing.assert_array_equal(getattr(read, name), getattr(written, name))
    np.testing.assert_array_equal(read.attrs["values"], values)
    assert read.attrs["seed_list"] == [1, 2, 3, 4, 5]
    assert read.attrs["retune"]["strength_factor"] == [0.9, 0.8]
    assert read.attrs["partial"] == {"ucs:sigma_cd_pa": [4, 5]}
    assert read.attrs["campaign"] == "results/x"
    mean, _ = read.at(0.375)
    np.testing.assert_allclose(mean, 0.5 * (written.change[0] + written.change[1]))
    assert not list(tmp_path.glob("*.tmp"))


def test_the_reader_refuses_what_is_not_a_signature(tmp_path):
    with pytest.raises(FileInputError, match="no such file"):
        read_signature(tmp_path / "missing.nc")
    other = tmp_path / "other.nc"
    xr.Dataset(attrs={"kind": "bpmpipe run"}).to_netcdf(other)
    with pytest.raises(FileInputError, match="not a 'bpmpipe signature' file"):
        read_signature(other)
    values = _values(np.random.default_rng(5))
    good = estimate("loading_rate", "numerical", FEATURES, [1.0, 2.0], values, [1, 2, 3, 4, 5])
    path = tmp_path / "s.nc"
    write_signature(good, path, {})
    ds = xr.load_dataset(path)
    ds["change_cov"][0, 0, 1] = ds["change_cov"][0, 0, 1] + 1.0
    broken = tmp_path / "asymmetric.nc"
    ds.to_netcdf(broken)
    with pytest.raises(FileInputError, match="not symmetric"):
        read_signature(broken)
    assert ds.attrs["kind"] == SIGNATURE_KIND


def test_functions_of_other_features_are_marked_per_test():
    names = ["ucs:toe_fraction", "ucs:strain_at_peak", "ucs:peak_pa", "ucs:young_pa",
             "ucs:secant_over_tangent", "triaxial_10MPa:secant_over_tangent"]
    assert independent_flags(names) == [1, 1, 1, 1, 0, 1]


def test_additive_effects_give_no_interaction_and_a_large_p():
    rng = np.random.default_rng(6)
    base = rng.normal(0.0, 10.0, (5, 3))
    first, second = base + [1.0, 0.0, 2.0], base + [0.0, 3.0, 1.0]
    joint = base + [1.0, 3.0, 3.0] + rng.normal(0.0, 0.3, (5, 3))
    result = additivity(FEATURES, FEATURES, base, first, second, joint)
    np.testing.assert_allclose(interaction(base, first, second, joint), joint - base
                               - [1.0, 3.0, 3.0], atol=1e-12)
    assert result["df"] == 3
    assert result["p_sign_flip"] > 0.05 and result["additive"]


def test_a_consistent_interaction_is_found_at_the_smallest_p_five_seeds_resolve():
    rng = np.random.default_rng(7)
    base = rng.normal(0.0, 10.0, (5, 3))
    first, second = base + 1.0, base + 2.0
    joint = base + 3.0 + [5.0, 0.0, 0.0] + rng.normal(0.0, 0.1, (5, 3))
    result = additivity(FEATURES, FEATURES, base, first, second, joint)
    assert result["features"]["ucs:peak_pa"]["interaction"] == pytest.approx(5.0, abs=0.2)
    assert result["features"]["ucs:peak_pa"]["p"] < 1e-4
    assert result["not_additive"] == ["ucs:peak_pa"]
    # every seed's interaction is positive: only it and its mirror are as extreme
    assert result["p_sign_flip"] == pytest.approx(2 / 32)
    assert not result["additive"]
    assert math.isfinite(result["p_chi_square"]) and result["p_chi_square"] < 1e-6


def _retuned(ucs_errors, young_errors):
    levels = [0.25, 0.5, 1.0][: len(ucs_errors)]
    k = len(levels)
    return Signature("interlocking", "physical", ("ucs:poisson",), levels,
                     np.arange(1, k + 1, dtype=float)[:, None], np.full((k, 1, 1), 1e-4),
                     np.zeros(1), 5, {"retune": {"ucs_error": ucs_errors,
                                                 "young_error": young_errors},
                                      "tolerance_ucs": 0.05, "tolerance_young": 0.03})


def test_a_signature_ends_below_its_first_level_that_missed_the_targets():
    # interlocking at CI size: eta 1 kept UCS -14.5 % and E +8.0 % after re-tuning
    sig, note = on_target(_retuned([-0.04998, -0.015, -0.145], [-0.006, 0.012, 0.080]))
    assert list(sig.levels) == [0.25, 0.5] and sig.max_level == 0.5
    assert sig.change.shape == (2, 1) and sig.change_cov.shape == (2, 1, 1)
    assert note["what"] == "interlocking"
    assert "from 1 up left out" in note["reason"] and "UCS -14.5 %" in note["reason"]
    # every level held: unchanged, no note; no re-tuning record (a hand-made one): too
    whole = _retuned([0.01, -0.02, 0.049], [0.0, 0.029, -0.03])
    same, note = on_target(whole)
    assert same is whole and note is None
    bare = Signature("flaws", "physical", ("ucs:poisson",), [0.5], np.ones((1, 1)),
                     np.ones((1, 1, 1)), np.zeros(1), 5)
    same, note = on_target(bare)
    assert same is bare and note is None
    # the first level missed (E 4 % off against 3 %): nothing usable, said so
    none, note = on_target(_retuned([0.0, 0.0], [0.04, 0.0]))
    assert none is None and "from 0.25 up" in note["reason"]
    kept, notes = on_target_signatures([whole, _retuned([0.0, 0.0], [0.04, 0.0])])
    assert len(kept) == 1 and kept[0] is whole and len(notes) == 1


def test_a_signature_file_read_back_ends_where_its_retuning_missed(tmp_path):
    # the re-tuning record comes back from the file's attrs as it went in
    written = _retuned([-0.04998, -0.015, -0.145], [-0.006, 0.012, 0.080])
    path = tmp_path / "interlocking.nc"
    write_signature(written, path, {"bpmpipe_version": "test", "seed": 1})
    trimmed, note = on_target(read_signature(path))
    assert list(trimmed.levels) == [0.25, 0.5] and "eta 1: UCS -14.5 %" in note["reason"]
    # a numerical artefact is kept whole: it makes the model-form term
    artefact = _retuned([0.0, 0.2], [0.0, 0.0])
    artefact.kind = "numerical"
    same, note = on_target(artefact)
    assert same is artefact and note is None
