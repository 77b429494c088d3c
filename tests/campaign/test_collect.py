"""The campaign dataset: contents, CF attributes, netCDF round trip, stale-file detection."""

import numpy as np
import pytest
import xarray as xr
from synthetic import campaign_config, write_synthetic_campaign, write_synthetic_run

from bpmpipe.campaign.collect import collect_runs, read_dataset, write_dataset
from bpmpipe.campaign.design import read_design
from bpmpipe.errors import InputError


@pytest.fixture
def collected(tmp_path, default_config):
    campaign = campaign_config(default_config)
    layout = write_synthetic_campaign(tmp_path / "synthetic", campaign, failed_run="a03")
    design = read_design(layout.design)
    paths = {run_id: layout.run(run_id) for run_id in design["run_id"]}
    return campaign, layout, design, collect_runs(design, paths, campaign="synthetic")


def test_dataset_has_one_entry_per_design_run(collected):
    campaign, _, design, ds = collected
    assert list(ds["run"].values) == list(design["run_id"])
    assert ds.sizes["strain"] == 201
    for name in campaign.factors:
        np.testing.assert_array_equal(ds[name].values, design[name].values)
        np.testing.assert_array_equal(ds["coded." + name].values, design["coded." + name].values)
    np.testing.assert_array_equal(ds["seed"].values, design["seed"].values)
    assert set(ds["point_type"].values) == {"factorial", "axial", "centre"}


def test_failed_run_is_kept_with_its_reason(collected):
    ds = collected[3].set_index(run="run")
    failed = ds.sel(run="a03")
    assert failed["status"].item() == "failed"
    assert failed["exit_code"].item() == 3
    assert "kinetic energy diverged" in failed["failure_message"].item()
    assert np.isnan(failed["ucs_pa"].item())
    assert np.all(np.isnan(failed["curve_axial_stress"].values))
    assert (ds["status"] == "done").sum().item() == ds.sizes["run"] - 1


def test_every_variable_has_units_and_long_name(collected):
    ds = collected[3]
    for name, variable in ds.variables.items():
        assert "units" in variable.attrs, name
        assert "long_name" in variable.attrs, name
    assert ds["ucs_pa"].attrs["units"] == "Pa"
    assert ds["bond.friction_angle"].attrs["units"] == "deg"
    assert ds["curve_axial_stress"].attrs["units"] == "Pa"
    # a comparable curve feature (bpmpipe.lab.comparable) is a response of the dataset
    assert ds["toe_fraction"].attrs["long_name"].startswith("strain intercept")


def test_provenance_is_kept_per_run(collected):
    ds = collected[3]
    for name in ("config_hash", "bpmpipe_version", "git_commit", "host", "created_utc"):
        assert all(len(str(v)) > 0 for v in ds[name].values), name
    assert set(ds["ranks"].values) == {1}


def test_curves_follow_each_run_up_to_its_end_then_nan(collected):
    ds = collected[3]
    done = ds.isel(run=0)
    stress = done["curve_axial_stress"].values
    strain = ds["strain"].values
    final = 1.4 * done["ucs_pa"].item() / done["young_pa"].item()
    inside = strain <= final * (1 - 1e-9)
    assert np.all(np.isfinite(stress[inside]))
    assert np.all(np.isnan(stress[strain > final * (1 + 1e-9)]))
    assert np.nanmax(stress) == pytest.approx(done["ucs_pa"].item(), rel=0.02)


def test_dataset_round_trips_through_netcdf_unchanged(collected, tmp_path):
    ds = collected[3]
    path = write_dataset(ds, tmp_path / "campaign.nc")
    back = read_dataset(path)
    xr.testing.assert_identical(back, ds)
    for name in ds.variables:
        assert back[name].dtype.kind == ds[name].dtype.kind, name


def test_stale_run_file_is_detected(collected):
    campaign, layout, design, _ = collected
    row = design.iloc[0]
    settings = {name: float(row[name]) for name in campaign.factors}
    settings["bond.cohesion"] *= 1.5
    write_synthetic_run(layout.run(row["run_id"]), campaign, settings, int(row["seed"]),
                        np.random.default_rng(0))
    paths = {run_id: layout.run(run_id) for run_id in design["run_id"]}
    with pytest.raises(InputError, match="stale file"):
        collect_runs(design, paths, campaign="synthetic")


def test_missing_run_file_is_named(collected):
    _, layout, design, _ = collected
    paths = {run_id: layout.run(run_id) for run_id in design["run_id"][1:]}
    with pytest.raises(InputError, match=design["run_id"].iloc[0]):
        collect_runs(design, paths, campaign="synthetic")
