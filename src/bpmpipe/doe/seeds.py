"""Packing seeds of the design runs.

Rule (docs/design.md §7, common random numbers): every factorial and axial run uses
the same packing, seed ``base_seed``, so that differences between design points are
differences in the micro-parameters, not in the packing.  Centre replicate number j
(j = 1, 2, ..., in table order) uses seed ``base_seed + j``: the centre replicates
differ only by their packing, so the pure error of the lack-of-fit test is the
packing-to-packing variability of the responses.

Because the non-centre runs share one packing, their residuals do not contain the
packing variability that the pure error measures; the lack-of-fit F-test is then
conservative (it under-reports lack of fit).  Seeds used elsewhere in a campaign
(validation runs) should avoid ``base_seed .. base_seed + n_c``.
"""

import numpy as np

from bpmpipe.errors import InputError

#: largest seed: numpy's legacy seeding and most DEM codes take unsigned 32-bit seeds
MAX_SEED = 2**32 - 1


def assign_seeds(design, base_seed, centre_replicate_seeds=True):
    """Return a copy of ``design`` with an integer column ``seed``.

    Parameters
    ----------
    design : pandas.DataFrame
        A table from :func:`bpmpipe.doe.central_composite` (needs ``point_type``).
    base_seed : int
        Seed of the packing shared by all factorial and axial runs.
    centre_replicate_seeds : bool
        If true (the default), centre replicate j gets ``base_seed + j``.  If false,
        the centre runs share ``base_seed`` too; a deterministic simulation then gives
        identical centre responses and zero pure error, which is only useful to check
        that the runs are reproducible.

    Returns
    -------
    pandas.DataFrame
        The design with a ``seed`` column (int64) appended.
    """
    if "point_type" not in design.columns:
        raise InputError("design", list(design.columns), "a design table with a point_type column")
    whole = isinstance(base_seed, int | np.integer) and not isinstance(base_seed, bool)
    is_centre = (design["point_type"] == "centre").to_numpy()
    n_centre = int(is_centre.sum())
    highest = MAX_SEED - (n_centre if centre_replicate_seeds else 0)
    if not whole or not 0 <= base_seed <= highest:
        raise InputError("base_seed", base_seed, f"a whole number in [0, {highest}]")
    seeds = np.full(len(design), int(base_seed), dtype=np.int64)
    if centre_replicate_seeds:
        seeds[is_centre] += np.arange(1, n_centre + 1, dtype=np.int64)
    seeded = design.copy()
    seeded["seed"] = seeds
    return seeded
