"""Run and specimen files say what they are (Conventions, kind, format_version); readers
refuse a newer format with an error naming the file role and the path."""

import json

import netCDF4
import numpy as np
import pytest

from bpmpipe.data import netcdf
from bpmpipe.data.runfile import RUN_FORMAT_VERSION, RUN_KIND, read_run, write_run
from bpmpipe.errors import FileInputError
from bpmpipe.specimen.genesis import Specimen
from bpmpipe.specimen.io import (
    SPECIMEN_FORMAT_VERSION,
    SPECIMEN_KIND,
    load_specimen,
    save_specimen,
)


def tiny_specimen():
    pos = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    return Specimen(pos, np.full(3, 0.5), np.array([0, 1]), np.array([1, 2]),
                    {"diameter": 2.0, "height": 1.0, "shape": "cylinder"})


def tiny_run(path):
    breaks = {"step": np.array([5], np.int64), "gid_a": np.array([0], np.int64),
              "gid_b": np.array([1], np.int64), "mode": np.array([1], np.int8),
              "position": np.zeros((1, 3))}
    write_run(path, curves={"step": np.arange(3), "axial_stress": np.array([0.0, 1.0, 0.5])},
              responses={"ucs_pa": 1.0, "steps": 3}, params={"bond.cohesion": 1.0},
              provenance={"seed": 1}, breaks=breaks)


def set_attr(path, name, value):
    with netCDF4.Dataset(path, "a") as ds:
        ds.setncattr(name, value)


def del_attr(path, name):
    with netCDF4.Dataset(path, "a") as ds:
        ds.delncattr(name)


def test_netcdf_attrs():
    assert netcdf.netcdf_attrs("bpmpipe thing", 3) == {
        "Conventions": "CF-1.10", "kind": "bpmpipe thing", "format_version": 3}


def test_specimen_file_identifies_itself_and_round_trips(tmp_path):
    path = tmp_path / "s.nc"
    save_specimen(tiny_specimen(), path, provenance={"seed": 4})
    with netCDF4.Dataset(path) as ds:
        assert ds.Conventions == "CF-1.10"
        assert ds.kind == SPECIMEN_KIND
        assert ds.format_version == SPECIMEN_FORMAT_VERSION == 1
    back = load_specimen(path)
    np.testing.assert_array_equal(back.position, tiny_specimen().position)
    assert back.attrs["seed"] == 4 and back.attrs["shape"] == "cylinder"
    # the file identity is not a property of the specimen
    assert not {"Conventions", "kind", "format_version"} & set(back.attrs)


def test_run_file_identifies_itself(tmp_path):
    path = tmp_path / "r.nc"
    tiny_run(path)
    ds = read_run(path)
    assert ds.attrs["Conventions"] == "CF-1.10"
    assert ds.attrs["kind"] == RUN_KIND
    assert ds.attrs["format_version"] == RUN_FORMAT_VERSION == 1
    assert float(ds["ucs_pa"]) == 1.0


@pytest.mark.parametrize(("make", "read", "role"), [
    (lambda p: save_specimen(tiny_specimen(), p), load_specimen, "specimen file"),
    (tiny_run, read_run, "run file"),
])
def test_newer_format_version_is_refused(tmp_path, make, read, role):
    path = tmp_path / "f.nc"
    make(path)
    set_attr(path, "format_version", np.int32(2))
    with pytest.raises(FileInputError) as info:
        read(path)
    message = str(info.value)
    assert message.startswith(f"{role} = {str(path)!r}: format version 2 is newer than")
    assert "upgrade bpmpipe" in message
    set_attr(path, "format_version", "two")
    with pytest.raises(FileInputError, match="not a positive whole number"):
        read(path)


@pytest.mark.parametrize(("make", "read"), [
    (lambda p: save_specimen(tiny_specimen(), p), load_specimen),
    (tiny_run, read_run),
])
def test_files_from_before_format_versions_are_read(tmp_path, make, read):
    path = tmp_path / "f.nc"
    make(path)
    for name in ("format_version", "kind", "Conventions"):
        del_attr(path, name)
    read(path)


def test_another_kind_of_file_is_refused(tmp_path):
    path = tmp_path / "r.nc"
    tiny_run(path)
    with pytest.raises(FileInputError, match=r"^specimen file = .*is a 'bpmpipe run' file"):
        load_specimen(path)


@pytest.mark.parametrize("content", [None, b"not a netCDF file"])
def test_specimen_errors_name_the_file_not_a_flag(tmp_path, content):
    path = tmp_path / "s.nc"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(FileInputError) as info:
        load_specimen(path)
    assert str(info.value).startswith(f"specimen file = {str(path)!r}: ")
    assert "--specimen" not in str(info.value)


def test_boolean_and_null_parameters_are_written_as_netcdf_can_hold_them(tmp_path):
    from bpmpipe import params as parameters
    from bpmpipe.data.runfile import parameter_attributes

    p = {"specimen.match_ends": True, "specimen.balanced_servo": False,
         "test.strain_per_step": None, "bond.cohesion": 1.0}
    assert parameter_attributes(p) == {"specimen.match_ends": 1, "specimen.balanced_servo": 0,
                                       "test.strain_per_step": "null", "bond.cohesion": 1.0}
    path = tmp_path / "run.nc"
    write_run(path, curves={"step": np.arange(3), "axial_stress": np.zeros(3)},
              responses={"ucs_pa": 1.0}, params=p, provenance={"seed": 1},
              breaks={"step": np.zeros(0, np.int64), "gid_a": np.zeros(0, np.int64),
                      "gid_b": np.zeros(0, np.int64), "mode": np.zeros(0, np.int8),
                      "position": np.zeros((0, 3))})
    with netCDF4.Dataset(path) as ds:
        stored = ds.getncattr("specimen.match_ends")
        assert json.loads(ds.getncattr("parameters_json"))["specimen.match_ends"] is True
    # what the attribute holds reads back as the parameter it was
    assert parameters.coerce("specimen.match_ends", int(stored)) is True
