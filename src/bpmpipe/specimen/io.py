"""Specimen files (netCDF): positions, radii, bonded pairs and how they were made."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import xarray as xr

from bpmpipe.data.atomic import atomic_path
from bpmpipe.data.netcdf import check_format, load_netcdf, netcdf_attrs
from bpmpipe.errors import FileInputError
from bpmpipe.specimen.genesis import Specimen, make_specimen

REQUIRED = ("position", "radius", "bond_a", "bond_b")

#: what errors about a specimen file call it (a library error names the file, not a flag)
SPECIMEN_FILE = "specimen file"
#: the ``kind`` attribute of a specimen file
SPECIMEN_KIND = "bpmpipe specimen"
#: version of the specimen file layout this code writes and the newest it reads
SPECIMEN_FORMAT_VERSION = 1
#: file-identity attributes, not properties of the specimen
_FILE_ATTRS = ("Conventions", "kind", "format_version")


def save_specimen(specimen: Specimen, path: str | os.PathLike,
                  provenance: dict | None = None) -> None:
    """Write a specimen file atomically.

    Parameters
    ----------
    specimen : Specimen
        From :func:`bpmpipe.specimen.genesis.make_specimen` or :func:`load_specimen`.
    path : str or Path
    provenance : dict, optional
        Extra global attributes, e.g. :func:`bpmpipe.data.provenance.provenance`.
    """
    ds = xr.Dataset(
        {
            "position": (("particle", "xyz"), specimen.position,
                         {"units": "m", "long_name": "ball centre"}),
            "radius": ("particle", specimen.radius, {"units": "m", "long_name": "ball radius"}),
            "bond_a": ("bond", specimen.bond_a.astype(np.int64),
                       {"long_name": "particle index (= global id) of bond end A"}),
            "bond_b": ("bond", specimen.bond_b.astype(np.int64),
                       {"long_name": "particle index (= global id) of bond end B"}),
        },
        attrs={**specimen.attrs, **(provenance or {}),
               **netcdf_attrs(SPECIMEN_KIND, SPECIMEN_FORMAT_VERSION)},
    )
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")


def load_specimen(path: str | os.PathLike) -> Specimen:
    """Read and check a specimen file.

    Raises
    ------
    FileInputError
        Naming the specimen file: missing, not netCDF, another kind of file or a newer
        format version, or variables missing / inconsistent / not finite.
    """
    ds = load_netcdf(path, SPECIMEN_FILE)
    check_format(ds, path, SPECIMEN_FILE, SPECIMEN_KIND, SPECIMEN_FORMAT_VERSION)
    missing = [name for name in REQUIRED if name not in ds]
    if missing:
        raise FileInputError(SPECIMEN_FILE, path, "not a specimen file: missing "
                             + ", ".join(missing))
    pos = ds["position"].values
    radius = ds["radius"].values
    a = ds["bond_a"].values
    b = ds["bond_b"].values
    n = len(radius)
    if pos.shape != (n, 3) or a.shape != b.shape:
        raise FileInputError(SPECIMEN_FILE, path, "inconsistent array shapes")
    if not (np.isfinite(pos).all() and np.isfinite(radius).all() and (radius > 0).all()):
        raise FileInputError(SPECIMEN_FILE, path, "positions/radii not finite and positive")
    if len(a) and (a.min() < 0 or b.min() < 0 or max(a.max(), b.max()) >= n):
        raise FileInputError(SPECIMEN_FILE, path, "bond indices out of range")
    attrs = {k: v for k, v in ds.attrs.items() if k not in _FILE_ATTRS}
    for key in ("diameter", "height"):
        if key not in attrs:
            raise FileInputError(SPECIMEN_FILE, path, f"attribute {key!r} missing")
    return Specimen(pos, radius, a, b, attrs)


def kept_specimen(params: dict, folder: str | os.PathLike | None) -> Specimen:
    """The specimen of ``params``, read from ``folder/r<resolution>_s<seed>.nc`` when that
    file exists, else made (and written there when ``folder`` is given): the benchmarks
    that keep their specimens between runs, or read ones another genesis made."""
    path = (Path(folder) / f"r{params['specimen.resolution']:g}_s{params['specimen.seed']}.nc"
            if folder else None)
    if path is not None and path.exists():
        return load_specimen(path)
    specimen = make_specimen(params)
    if path is not None:
        save_specimen(specimen, path)
    return specimen
