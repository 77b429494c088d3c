"""One netCDF file per virtual test: curves, break records, responses, every parameter
and provenance (docs/design.md §10).  Written atomically."""

from __future__ import annotations

import json
import os

import numpy as np
import xarray as xr

from bpmpipe.data.atomic import atomic_path
from bpmpipe.data.netcdf import check_format, load_netcdf, netcdf_attrs
from bpmpipe.errors import FileInputError
from bpmpipe.lab.comparable import FEATURES as COMPARABLE_FEATURES

#: what errors about a run file call it
RUN_FILE = "run file"
#: the ``kind`` attribute of a run file
RUN_KIND = "bpmpipe run"
#: version of the run file layout this code writes and the newest it reads
RUN_FORMAT_VERSION = 1

#: units and long names of what a run file holds (CF-style attributes)
CURVE_META = {
    "step": ("1", "time step index"),
    "time": ("s", "simulated time"),
    "axial_strain": ("1", "axial strain, compression positive"),
    "lateral_strain": ("1", "lateral (radial) strain, compression positive"),
    "axial_stress": ("Pa", "axial stress, compression positive"),
    "breaks_tension": ("1", "cumulative tensile bond breaks"),
    "breaks_shear": ("1", "cumulative shear bond breaks"),
    # Brazilian and triaxial tests (bpmpipe.lab.bts, bpmpipe.lab.triaxial)
    "displacement": ("m", "platen approach since first contact"),
    "diametral_strain": ("1", "platen approach / disc diameter"),
    "load": ("N", "platen load, compression positive"),
    "tensile_stress": ("Pa", "Brazilian tensile stress 2F/(pi D t)"),
    "volumetric_strain": ("1", "axial + 2 lateral strain, compaction positive"),
    "confining_stress": ("Pa", "radial stress measured on the servo-controlled lateral wall"),
    "deviator_stress": ("Pa", "sigma_1 - sigma_3 (target confining stress)"),
}
RESPONSE_META = {
    "ucs_pa": ("Pa", "uniaxial compressive strength (peak axial stress)"),
    "young_pa": ("Pa", "tangent Young's modulus, fit over 40-60% of peak (ISRM)"),
    "young_secant_pa": ("Pa", "secant Young's modulus at 50% of peak"),
    "poisson": ("1", "Poisson's ratio over 40-60% of peak"),
    "strain_at_peak": ("1", "axial strain at peak stress"),
    "breaks_tension": ("1", "tensile bond breaks at the end of the test"),
    "breaks_shear": ("1", "shear bond breaks at the end of the test"),
    "particles": ("1", "particles in the specimen"),
    "bonds": ("1", "bonds installed"),
    "steps": ("1", "time steps of the test (relaxation and loading)"),
    "wall_s": ("s", "wall-clock time of the test"),
    "timestep_s": ("s", "time step"),
    # Brazilian test
    "bts_pa": ("Pa", "Brazilian tensile strength 2F/(pi D t) at the peak load"),
    "peak_load_n": ("N", "peak platen load"),
    "diametral_strain_at_peak": ("1", "diametral strain at the peak load"),
    "tension_near_diameter": ("1", "fraction of tensile breaks within R/4 of the loaded "
                              "diameter (0.315 if spread uniformly)"),
    "split_coverage": ("1", "fraction of ten equal lengths of the loaded diameter that hold "
                       "tensile breaks near it (about 1 for a diametral split)"),
    "jaw_balls": ("1", "balls held by the two jaws"),
    # triaxial test
    "confining_pa": ("Pa", "target confining stress sigma_3"),
    "sigma1_peak_pa": ("Pa", "peak axial stress sigma_1"),
    "deviator_peak_pa": ("Pa", "peak deviator stress sigma_1 - sigma_3"),
    "confining_max_error": ("1", "largest relative departure of the measured sigma_3 from "
                            "its target during axial loading"),
    "consolidation_steps": ("1", "time steps of the isotropic consolidation"),
    # curve features (bpmpipe.lab.features; triaxial stresses as sigma_1)
    "young_initial_pa": ("Pa", "initial tangent modulus"),
    "sigma_cc_pa": ("Pa", "crack closure stress (end of the concave toe)"),
    "strain_cc": ("1", "axial strain at crack closure"),
    "sigma_ci_pa": ("Pa", "crack initiation stress, lateral strain response method"),
    "sigma_cd_pa": ("Pa", "crack damage stress, volumetric strain reversal"),
    "post_peak_modulus_pa": ("Pa", "slope of the descending post-peak branch"),
    "residual_pa": ("Pa", "residual strength (post-peak plateau); NaN without a plateau"),
    "sigma_ci_breaks_pa": ("Pa", "stress at which bond breaks reach 1% of those at peak"),
    # the specimen check of a cylinder (bpmpipe.specimen.check.verdict)
    "specimen_coordination_worst": ("1", "bonds per ball of the worst 5% height slice, "
                                    "relative to the interior's, minus 1"),
    "specimen_overlap_worst": ("1", "mean contact overlap of the worst 5% height slice, "
                               "relative to the interior's, minus 1"),
    "specimen_seated_coverage": ("1", "smaller end's fraction of area seated on its plane"),
    "specimen_uniform": ("1", "1 if every profile of the specimen check is within its "
                         "tolerance, else 0"),
}
# the comparable curve features (the one list the lab and the model are compared on), so
# that a campaign's dataset carries every one the runs report
RESPONSE_META.update({feature.name: (feature.unit, feature.definition)
                      for feature in COMPARABLE_FEATURES if feature.name not in RESPONSE_META})


def parameter_attributes(params):
    """Every parameter as a netCDF attribute: ``"null"`` for None and 0/1 for a boolean
    (netCDF has neither); ``parameters_json`` keeps the values as they are."""
    return {key: "null" if value is None else int(value) if isinstance(value, bool)
            else value for key, value in params.items()}


def write_run(path: str | os.PathLike, *, curves: dict, responses: dict, params: dict,
              provenance: dict, breaks: dict, test: str = "ucs") -> None:
    """Write a run file atomically.

    Parameters
    ----------
    path : str or Path
    curves : dict of 1-D arrays of equal length (dimension ``sample``)
    responses : dict of scalars
    params : dict, every parameter (dotted keys)
    provenance : dict, from :func:`bpmpipe.data.provenance.provenance`
    breaks : dict of arrays from :meth:`bpmpipe.dem.model.BreakLog.arrays`
    test : str, the virtual test that made the file
    """
    data = {}
    for name, values in curves.items():
        unit, long_name = CURVE_META.get(name, ("1", name))
        data[f"curve_{name}"] = ("sample", np.asarray(values),
                                 {"units": unit, "long_name": long_name})
    for name, value in responses.items():
        unit, long_name = RESPONSE_META.get(name, ("1", name))
        data[name] = ((), value, {"units": unit, "long_name": long_name})
    data["break_step"] = ("break", breaks["step"], {"units": "1", "long_name": "step of break"})
    data["break_mode"] = ("break", breaks["mode"],
                          {"units": "1", "long_name": "break mode", "flag_values": "1 2",
                           "flag_meanings": "tension shear"})
    data["break_gid_a"] = ("break", breaks["gid_a"], {"long_name": "global id of ball A"})
    data["break_gid_b"] = ("break", breaks["gid_b"], {"long_name": "global id of ball B"})
    data["break_position"] = (("break", "xyz"), breaks["position"],
                              {"units": "m", "long_name": "bond centre at break"})
    attrs = {"test": test, "parameters_json": json.dumps(params, sort_keys=True)}
    attrs.update(parameter_attributes(params))
    attrs.update(provenance)
    attrs.update({"title": f"bpmpipe virtual {test} test", **netcdf_attrs(RUN_KIND,
                                                                         RUN_FORMAT_VERSION)})
    ds = xr.Dataset(data, attrs=attrs)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")


def read_run(path: str | os.PathLike) -> xr.Dataset:
    """Load a run file into memory.

    Curves are the variables ``curve_<name>`` (dimension ``sample``), responses are
    scalar variables (``ucs_pa``, ``young_pa``, ...), breaks are ``break_*``; every
    parameter and the provenance are global attributes.

    Raises
    ------
    FileInputError
        If the file is missing, unreadable, not a bpmpipe run file, or of a newer format
        version than this bpmpipe reads.
    """
    ds = load_netcdf(path, RUN_FILE)
    check_format(ds, path, RUN_FILE, RUN_KIND, RUN_FORMAT_VERSION)
    if "parameters_json" not in ds.attrs:
        raise FileInputError(RUN_FILE, path, "not a bpmpipe run file (no parameters_json)")
    return ds


def run_parameters(ds: xr.Dataset) -> dict:
    """The parameter dict a run was made with."""
    return json.loads(ds.attrs["parameters_json"])
