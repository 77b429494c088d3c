"""Plain Python values for JSON and YAML writers, which know no numpy types."""

import math

import numpy as np


def plain(value, nonfinite_as_none=True):
    """``value`` with numpy scalars and arrays made Python numbers and lists.

    Parameters
    ----------
    value : object
        A number, numpy scalar or array, or a dict, list or tuple of them (nested to
        any depth); anything else (str, None, bool, ...) is returned unchanged.
    nonfinite_as_none : bool, optional
        Write NaN and +-inf as None (JSON has no such numbers, ``json.dumps`` would
        write invalid JSON).  False keeps them, for YAML (``.nan``, ``.inf``).

    Returns
    -------
    object
        The same structure of dicts (same keys), lists (for lists, tuples and arrays)
        and Python scalars.

    Examples
    --------
    >>> plain({"peak": np.float64(2.5), "sd": float("nan"), "n": np.int64(3)})
    {'peak': 2.5, 'sd': None, 'n': 3}
    >>> plain(np.array([1.0, np.inf]), nonfinite_as_none=False)
    [1.0, inf]
    """
    if isinstance(value, dict):
        return {key: plain(item, nonfinite_as_none) for key, item in value.items()}
    if isinstance(value, np.ndarray):
        # tolist() also unwraps a 0-d array into its scalar
        value = value.tolist()
    if isinstance(value, list | tuple):
        return [plain(item, nonfinite_as_none) for item in value]
    if isinstance(value, np.generic):
        value = value.item()
    if nonfinite_as_none and isinstance(value, float) and not math.isfinite(value):
        return None
    return value
