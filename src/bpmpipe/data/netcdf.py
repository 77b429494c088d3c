"""Reading bpmpipe's netCDF files with one clear error for every way that can fail, and
the attributes that say what a file is and which version of its format it holds."""

from __future__ import annotations

import os

import xarray as xr

from bpmpipe.errors import FileInputError

#: the CF conventions bpmpipe's netCDF files follow (units, long_name, flag_meanings)
CONVENTIONS = "CF-1.10"


def netcdf_attrs(kind: str, version: int) -> dict[str, object]:
    """The global attributes that identify a bpmpipe netCDF file.

    Parameters
    ----------
    kind : str
        What the file is, e.g. ``"bpmpipe run"``, ``"bpmpipe specimen"``,
        ``"bpmpipe ucs restart"``.
    version : int
        The version of that kind's layout.  Raise it whenever a reader of the previous
        version would misread the new files; readers refuse newer versions
        (:func:`check_format`).

    Returns
    -------
    dict
        ``Conventions``, ``kind`` and ``format_version``, to merge into ``Dataset.attrs``.
    """
    return {"Conventions": CONVENTIONS, "kind": kind, "format_version": int(version)}


def check_format(ds: xr.Dataset, path: str | os.PathLike, role: str, kind: str,
                 version: int) -> int:
    """Refuse a file of another kind or a newer format version than this bpmpipe reads.

    A file without ``format_version`` (written before versions were recorded) is
    version 1; a file without ``kind`` is taken to be of the expected kind (older files
    of some kinds did not record it).

    Returns
    -------
    int
        The file's format version.

    Raises
    ------
    FileInputError
        Naming ``role`` and ``path``: another kind of file, a version that is not a
        whole number, or a version newer than ``version``.
    """
    found = ds.attrs.get("kind", kind)
    if found != kind:
        raise FileInputError(role, path, f"is a {found!r} file, not a {kind!r} file")
    raw = ds.attrs.get("format_version", 1)
    try:
        number = int(raw)
    except (TypeError, ValueError):
        number = None
    if number is None or number != raw or number < 1:
        raise FileInputError(role, path, f"format_version {raw!r} is not a positive whole "
                             "number")
    if number > version:
        import bpmpipe

        raise FileInputError(role, path, f"format version {number} is newer than the "
                             f"{kind} format version {version} that bpmpipe "
                             f"{bpmpipe.__version__} reads; upgrade bpmpipe")
    return number


def load_netcdf(path: str | os.PathLike, parameter: str,
                missing: str = "no such file") -> xr.Dataset:
    """The whole file as an in-memory xarray Dataset.

    Raises
    ------
    FileInputError
        Naming ``parameter`` and ``path``: the file is missing (``missing`` says what to
        do), unreadable, truncated or not netCDF.
    """
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            ds.load()
    except FileNotFoundError:
        raise FileInputError(parameter, path, missing) from None
    except (OSError, ValueError, RuntimeError) as exc:
        raise FileInputError(parameter, path,
                             f"not a readable netCDF file, truncated or corrupt ({exc})"
                             ) from None
    return ds
