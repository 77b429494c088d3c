"""All design runs of a campaign in one xarray dataset (netCDF), dimension ``run``.

Layout of the dataset (every variable has ``units`` and ``long_name``, CF style):

coordinates along ``run``
    ``run`` (run id), ``point_type`` (factorial / axial / centre), ``seed`` (packing
    seed), each factor in natural units (``bond.tensile_strength``, unit of the
    parameter) and coded (``coded.bond.tensile_strength``).
coordinate ``strain``
    The common axial-strain grid of the curves: from 0 to the largest final strain of
    any run, :data:`DEFAULT_STRAIN_POINTS` points.
responses along ``run``
    Every response of :data:`bpmpipe.data.runfile.RESPONSE_META` that some run file
    has, and always the fitted ones (``ucs_pa``, ``young_pa``, ``poisson``): for a UCS
    test ``young_secant_pa``, ``strain_at_peak``, ``breaks_tension``, ``breaks_shear``,
    ``particles``, ``bonds``, ``steps``, ``wall_s``, ``timestep_s``, ... (NaN for a
    failed run or a response its run file lacks).
status along ``run``
    ``status`` (``done`` or ``failed``), ``exit_code`` (0 when done), ``failure_message``.
provenance along ``run``
    ``config_hash``, ``bpmpipe_version``, ``git_commit``, ``host``, ``created_utc``,
    ``ranks``.
the other tests along ``run`` (``design.tests``, e.g. the Brazilian test)
    The same status, response and provenance variables of each design run's other
    test, named by :func:`bpmpipe.campaign.layout.dataset_variable` (``bts_pa``,
    ``bts_status``, ``bts_steps``, ``bts_config_hash``, ...); their curves are not on
    the axial-strain grid and stay in the run files.
curves along ``run`` x ``strain``
    ``curve_axial_stress``, ``curve_lateral_strain``, ``curve_breaks_tension``,
    ``curve_breaks_shear``: each run's curve linearly interpolated onto the grid up to
    the run's final strain, NaN after it.
attributes
    ``campaign``, ``factors_json`` (design order), ``factor_levels_json`` (natural values
    at coded -1/+1), ``tests_json`` (the tests of every design run), ``alpha``,
    ``Conventions``, ``title``, ``created_utc``, ``bpmpipe_version``.
"""

import json
import math
from datetime import UTC, datetime

import numpy as np
import xarray as xr

import bpmpipe
from bpmpipe.campaign.design import axial_distance_of, factor_names, unit_levels_of
from bpmpipe.campaign.layout import BASE_TEST, TEST_RESPONSES, dataset_variable
from bpmpipe.data.atomic import atomic_path
from bpmpipe.data.netcdf import load_netcdf
from bpmpipe.data.runfile import CURVE_META, RESPONSE_META, read_run, run_parameters
from bpmpipe.doe.coding import CODED_PREFIX
from bpmpipe.errors import FileInputError, InputError
from bpmpipe.params import SPECS

#: number of points of the common strain grid
DEFAULT_STRAIN_POINTS = 201

#: status of a run whose run file holds a test
STATUS_DONE = "done"

#: status of a run whose run file records a failed simulation
STATUS_FAILED = "failed"

#: the curves put on the common grid (run-file variable ``curve_<name>``)
GRID_CURVES = ("axial_stress", "lateral_strain", "breaks_tension", "breaks_shear")

#: provenance attributes of a run file kept per run: name -> (dtype, long name)
PROVENANCE = {
    "config_hash": (str, "hash of every parameter of the run"),
    "bpmpipe_version": (str, "bpmpipe version that made the run"),
    "git_commit": (str, "git commit of the bpmpipe source that made the run"),
    "host": (str, "host the run ran on"),
    "created_utc": (str, "time the run file was written (UTC, ISO 8601)"),
    "ranks": (np.int64, "MPI ranks of the run"),
}

#: relative tolerance of the check that a run file was made with its design values
PARAMETER_RTOL = 1e-9


def collect_runs(design, run_paths, *, campaign, strain_points=DEFAULT_STRAIN_POINTS,
                 test_runs=None):
    """Build the campaign dataset from the design table and the run files.

    Parameters
    ----------
    design : pandas.DataFrame
        The design table (:func:`bpmpipe.campaign.design.read_design`).
    run_paths : Mapping[str, str]
        Run id -> UCS run file, for every run of the design.
    test_runs : Mapping[str, Mapping[str, str]], optional
        Test name (``bts``) -> run id -> run file of that test, for every run of the
        design.
    campaign : str
        Campaign name (an attribute of the dataset).
    strain_points : int
        Points of the common strain grid (>= 2).

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    InputError
        If a run of the design has no run file, or a run file was made with factor
        values or a seed other than its design row's (a stale file).
    FileInputError
        If a run file is unreadable.
    """
    if not (isinstance(strain_points, int) and strain_points >= 2):
        raise InputError("strain_points", strain_points, "a whole number >= 2")
    test_runs = dict(test_runs or {})
    unknown = [test for test in test_runs if test == BASE_TEST or test not in TEST_RESPONSES]
    if unknown:
        raise InputError("test_runs", ", ".join(unknown), "tests other than ucs: "
                         + ", ".join(t for t in TEST_RESPONSES if t != BASE_TEST))
    for test, paths in {BASE_TEST: run_paths, **test_runs}.items():
        missing = [run_id for run_id in design["run_id"] if run_id not in paths]
        if missing:
            raise InputError(f"{test} runs", ", ".join(missing),
                             "a run file for every run of the design")
    factors = factor_names(design)
    runs = [_read_checked(run_paths[row["run_id"]], row, factors, BASE_TEST)
            for _, row in design.iterrows()]

    finals = [r["curves"]["axial_strain"][-1] for r in runs
              if r["status"] == STATUS_DONE and len(r["curves"].get("axial_strain", ())) > 0]
    grid = np.linspace(0.0, max(finals) if finals else 0.0, strain_points)

    coords = {
        "run": ("run", np.array(list(design["run_id"]), dtype=str),
                {"units": "1", "long_name": "design run id"}),
        "point_type": ("run", np.array(list(design["point_type"]), dtype=str),
                       {"units": "1", "long_name": "CCD point type (factorial, axial, centre)"}),
        "seed": ("run", design["seed"].to_numpy(dtype=np.int64),
                 {"units": "1", "long_name": "packing seed of the specimen"}),
        "strain": ("strain", grid,
                   {"units": "1", "long_name": "axial strain, compression positive "
                                               "(common grid of the curves)"}),
    }
    for name in factors:
        spec = SPECS.get(name)
        coords[name] = ("run", design[name].to_numpy(dtype=float),
                        {"units": spec.unit if spec else "1",
                         "long_name": spec.help if spec else name})
    for name in factors:
        coords[CODED_PREFIX + name] = ("run", design[CODED_PREFIX + name].to_numpy(dtype=float),
                                       {"units": "1", "long_name": f"coded level of {name}"})

    data = _status_variables(runs, BASE_TEST)
    data.update(_run_variables(runs, BASE_TEST))
    for test, paths in test_runs.items():
        others = [_read_checked(paths[row["run_id"]], row, factors, test)
                  for _, row in design.iterrows()]
        data.update(_status_variables(others, test))
        data.update(_run_variables(others, test))
    for name in GRID_CURVES:
        unit, long_name = CURVE_META[name]
        data[f"curve_{name}"] = (("run", "strain"),
                                 np.stack([_on_grid(r["curves"], name, grid) for r in runs]),
                                 {"units": unit, "long_name": f"{long_name} on the strain grid"})

    levels = unit_levels_of(design)
    attrs = {
        "title": f"bpmpipe calibration campaign {campaign}: design runs",
        "Conventions": "CF-1.10",
        "campaign": campaign,
        "factors_json": json.dumps(factors),
        "factor_levels_json": json.dumps({k: list(v) for k, v in levels.items()}),
        "tests_json": json.dumps([BASE_TEST, *test_runs]),
        "alpha": axial_distance_of(design),
        "bpmpipe_version": bpmpipe.__version__,
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _status_variables(runs, test):
    """``status``, ``exit_code`` and ``failure_message`` of one test's runs."""
    run_dim = ("run",)
    return {
        dataset_variable(test, "status"): (
            run_dim, np.array([r["status"] for r in runs]),
            {"units": "1", "long_name": f"outcome of the {test} run (done or failed)"}),
        dataset_variable(test, "exit_code"): (
            run_dim, np.array([r["exit_code"] for r in runs], dtype=np.int64),
            {"units": "1", "long_name": f"exit code of bpmpipe {test} (0 = done)"}),
        dataset_variable(test, "failure_message"): (
            run_dim, np.array([r["failure_message"] for r in runs]),
            {"units": "1", "long_name": f"why the {test} run failed (empty if done)"}),
    }


def _run_variables(runs, test):
    """Responses and provenance of one test's runs: every response some run has, and
    always the ones a campaign fits from the test."""
    run_dim = ("run",)
    data = {}
    measured = set(TEST_RESPONSES[test].values()).union(*(r["responses"] for r in runs))
    for name, (unit, long_name) in RESPONSE_META.items():
        if name not in measured:
            continue
        data[dataset_variable(test, name)] = (
            run_dim, np.array([r["responses"].get(name, math.nan) for r in runs], dtype=float),
            {"units": unit, "long_name": long_name})
    for name, (dtype, long_name) in PROVENANCE.items():
        values = [r["provenance"].get(name, "" if dtype is str else -1) for r in runs]
        data[dataset_variable(test, name)] = (run_dim, np.array(values, dtype=dtype),
                                              {"units": "1", "long_name": long_name})
    return data


def _read_checked(path, row, factors, test):
    """Status, responses, provenance and curves of one run file, checked against its row
    and its test."""
    ds = read_run(path)
    label = "run" if test == BASE_TEST else f"{test} run"
    made_by = str(ds.attrs.get("test", BASE_TEST))
    if made_by != test:
        raise InputError(f"{test} run {row['run_id']}", path,
                         f"a run file of the {test} test; it is of the {made_by} test")
    params = run_parameters(ds)
    for name in factors:
        made, wanted = params.get(name), float(row[name])
        if made is None or not math.isclose(float(made), wanted, rel_tol=PARAMETER_RTOL):
            raise InputError(
                f"{label} {row['run_id']}", path,
                f"a run file made with the design values; it has {name} = {made!r}, the "
                f"design {wanted!r} (a stale file: delete it and rerun the campaign)")
    seed = ds.attrs.get("seed")
    if seed is not None and int(seed) != int(row["seed"]):
        raise InputError(f"{label} {row['run_id']}", path,
                         f"a run file on seed {int(row['seed'])} as the design says; it has "
                         f"seed {int(seed)} (a stale file: delete it and rerun the campaign)")
    status = str(ds.attrs.get("status", STATUS_DONE))
    if status not in (STATUS_DONE, STATUS_FAILED):
        raise FileInputError("run", path, f"unknown status {status!r}")
    return {
        "status": status,
        "exit_code": int(ds.attrs.get("exit_code", 0)),
        "failure_message": str(ds.attrs.get("failure_message", "")),
        "responses": {name: float(ds[name]) for name in RESPONSE_META if name in ds},
        "provenance": {name: ds.attrs[name] for name in PROVENANCE if name in ds.attrs},
        "curves": {name: ds[f"curve_{name}"].to_numpy().astype(float)
                   for name in ("axial_strain", *GRID_CURVES) if f"curve_{name}" in ds},
    }


def _on_grid(curves, name, grid):
    """A run's curve ``name`` against axial strain, on ``grid``; NaN beyond its ends."""
    strain, values = curves.get("axial_strain"), curves.get(name)
    if strain is None or values is None or len(strain) < 2:
        return np.full(len(grid), np.nan)
    # keep the samples where the strain increases (the loading path)
    keep = np.concatenate([[True], strain[1:] > np.maximum.accumulate(strain)[:-1]])
    return np.interp(grid, strain[keep], values[keep], left=np.nan, right=np.nan)


def write_dataset(dataset, path):
    """Write the campaign dataset as netCDF, atomically."""
    with atomic_path(path) as tmp:
        dataset.to_netcdf(tmp, engine="netcdf4")
    return path


def read_dataset(path):
    """Load a campaign dataset written by :func:`write_dataset` into memory.

    Raises
    ------
    FileInputError
        If the file is missing, unreadable or not a campaign dataset.
    """
    ds = load_netcdf(path, "dataset", "no such file (has the collect step run?)")
    if "factors_json" not in ds.attrs or "run" not in ds.dims:
        raise FileInputError("dataset", path, "not a bpmpipe campaign dataset")
    return ds


def dataset_factors(dataset):
    """Factor names of a campaign dataset, in design order."""
    return json.loads(dataset.attrs["factors_json"])


def dataset_tests(dataset):
    """The tests of every design run of a campaign dataset (``ucs`` only for a dataset
    collected before a campaign could run others)."""
    return tuple(json.loads(dataset.attrs.get("tests_json", json.dumps([BASE_TEST]))))


def dataset_levels(dataset):
    """Natural values at coded -1/+1 of each factor of a campaign dataset."""
    return {name: tuple(levels) for name, levels in
            json.loads(dataset.attrs["factor_levels_json"]).items()}
