"""plain(): numpy to Python, NaN and inf to None (JSON) or kept (YAML), nested."""

import json
import math

import numpy as np
import pytest
import yaml

from bpmpipe.data.jsonable import plain


def test_numpy_scalars_and_arrays_become_python_numbers_and_lists():
    value = plain({"n": np.int64(3), "x": np.float32(0.5), "ok": np.bool_(True),
                   "a": np.arange(4).reshape(2, 2), "zero_d": np.array(2.5)})
    assert value == {"n": 3, "x": 0.5, "ok": True, "a": [[0, 1], [2, 3]], "zero_d": 2.5}
    assert type(value["n"]) is int and type(value["x"]) is float
    assert type(value["ok"]) is bool and type(value["a"][1][0]) is int


def test_nan_and_inf_become_none_at_any_depth_so_the_json_is_valid():
    value = plain({"sd": math.nan, "rows": [(1.0, np.float64(np.inf)), np.array([-np.inf])]})
    assert value == {"sd": None, "rows": [[1.0, None], [None]]}
    assert json.loads(json.dumps(value, allow_nan=False)) == value


def test_nonfinite_values_are_kept_for_yaml_when_asked():
    value = plain([np.float64(np.nan), np.inf, 1], nonfinite_as_none=False)
    assert math.isnan(value[0]) and value[1:] == [math.inf, 1]
    assert yaml.safe_load(yaml.safe_dump(value))[1] == math.inf


@pytest.mark.parametrize("unchanged", ["text", None, True, 7, -0.0, {"k": "v"}])
def test_plain_python_values_are_returned_as_they_are(unchanged):
    assert plain(unchanged) == unchanged
    assert type(plain(unchanged)) is type(unchanged)
