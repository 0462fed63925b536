"""The one JSON, NetCDF and atomic writer (mdrflash.io) and the provenance record."""

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from mdrflash import Status, io
from mdrflash.provenance import provenance, stack_versions


def test_json_nan_is_null_and_numpy_types_convert():
    obj = {"a": math.nan, "b": np.float64(1.5), "c": np.int8(3), "d": np.array([1.0, np.inf]),
           "e": (np.bool_(True), None), "f": Path("x/y"), "g": Status.FORCE_JUMP, 4: "k"}
    back = json.loads(io.dumps(obj))
    assert back == {"a": None, "b": 1.5, "c": 3, "d": [1.0, None], "e": [True, None],
                    "f": "x/y", "g": 1, "4": "k"}


def test_atomic_write_leaves_the_old_file_and_no_temporary_on_failure(tmp_path):
    path = tmp_path / "f.json"
    io.write_json(path, {"v": 1})

    def fail(fh):
        fh.write("partial")
        raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError):
        io.atomic_write(path, fail, binary=False)
    assert json.loads(path.read_text()) == {"v": 1}
    assert os.listdir(tmp_path) == ["f.json"]


def test_netcdf_single_and_grouped_round_trip(tmp_path):
    a = xr.Dataset({"x": ("i", np.arange(3.0), {"units": "m"}),
                    "ok": ("i", np.array([True, False, True]))},
                   attrs={"d": {"k": 1}, "flag": True, "none": None})
    io.write_netcdf(tmp_path / "a.nc", a, attrs={"extra": "yes"})
    back = xr.load_dataset(tmp_path / "a.nc", engine="h5netcdf")
    xr.testing.assert_equal(back[["x", "ok"]], a[["x", "ok"]])
    assert back["ok"].dtype == bool
    assert json.loads(back.attrs["d"]) == {"k": 1} and back.attrs["flag"] == 1
    assert back.attrs["none"] == "" and back.attrs["extra"] == "yes"
    io.write_netcdf(tmp_path / "g.nc", {"one": a, "two": a * 2}, attrs={"title": "t"})
    two = xr.load_dataset(tmp_path / "g.nc", engine="h5netcdf", group="two")
    np.testing.assert_array_equal(two["x"].values, 2 * np.arange(3.0))
    assert xr.load_dataset(tmp_path / "g.nc", engine="h5netcdf").attrs["title"] == "t"
    assert sorted(os.listdir(tmp_path)) == ["a.nc", "g.nc"]


def test_provenance_records_the_numeric_stack():
    p = provenance({"x": 1}, {"s": 0.5})
    for key in ("version", "git_commit", "command", "host", "platform", "created",
                "parameters", "timings", "versions"):
        assert key in p
    assert set(p["versions"]) >= {"python", "numpy", "scipy", "numba", "scikit-fem", "xarray"}
    assert p["versions"]["numpy"] == np.__version__
    assert stack_versions() is stack_versions()  # looked up once per process
