"""The design table of a campaign and the seeds of its validation runs.

The table is a CCD from :func:`bpmpipe.doe.central_composite` with packing seeds from
:func:`bpmpipe.doe.assign_seeds` (the factorial and axial runs on ``blocks`` packings,
each with a centre run; the other centre runs on fresh seeds).  The Snakefile builds
it in memory to know the runs of the DAG, and the ``design`` rule writes the same table
to ``design.csv``: both call :func:`design_table`, which is deterministic.
"""

import numpy as np
import pandas as pd

from bpmpipe.data.atomic import atomic_path
from bpmpipe.doe import assign_seeds, central_composite
from bpmpipe.doe.coding import CODED_PREFIX
from bpmpipe.errors import FileInputError, InputError


def design_table(factors, *, fraction, alpha, levels, center_points, base_seed,
                 centre_replicate_seeds=True, blocks=1):
    """Design table of a campaign.

    Parameters
    ----------
    factors : Mapping[str, tuple[float, float]]
        Factor name -> (low, high) in natural units, in design order.
    fraction : {"full", "half"}
    alpha : {"rotatable", "orthogonal", "face-centred", "face-centered"}
    levels : {"factorial", "axial"}
        Whether (low, high) are the coded -1/+1 levels or the -alpha/+alpha extremes.
    center_points : int
    base_seed : int
        Packing seed of the factorial and axial runs.
    centre_replicate_seeds : bool
        Centre runs beyond the block seeds on fresh seeds (true) or all on ``base_seed``.
    blocks : int
        Packings carrying the factorial and axial runs (:func:`bpmpipe.doe.assign_seeds`).

    Returns
    -------
    pandas.DataFrame
        Columns ``run_id``, ``point_type``, ``coded.<factor>``..., ``<factor>``...,
        ``seed``; see :func:`bpmpipe.doe.central_composite`.
    """
    table = central_composite(factors, fraction=fraction, alpha=alpha,
                              center_points=center_points, levels=levels)
    return assign_seeds(table, base_seed, centre_replicate_seeds, blocks)


def factor_names(table):
    """Factor names of a design table, in design order."""
    return [c[len(CODED_PREFIX):] for c in table.columns if c.startswith(CODED_PREFIX)]


def axial_distance_of(table):
    """Alpha of a design table: the largest coded distance of its axial runs."""
    axial = table[table["point_type"] == "axial"]
    coded = axial[[CODED_PREFIX + name for name in factor_names(table)]].to_numpy()
    return float(np.max(np.abs(coded))) if len(coded) else 1.0


def unit_levels_of(table):
    """Natural values at coded -1 and +1 of each factor, recovered from a design table.

    Every factor takes at least two distinct coded values in a CCD, so the linear map
    natural = centre + coded * half_range is determined by two runs.
    """
    levels = {}
    for name in factor_names(table):
        coded = table[CODED_PREFIX + name].to_numpy(dtype=float)
        natural = table[name].to_numpy(dtype=float)
        low_run, high_run = int(np.argmin(coded)), int(np.argmax(coded))
        half_range = (natural[high_run] - natural[low_run]) / (coded[high_run] - coded[low_run])
        centre = natural[low_run] - coded[low_run] * half_range
        levels[name] = (float(centre - half_range), float(centre + half_range))
    return levels


def validation_seeds(table, replicates, first_seed=None):
    """Seeds of the validation runs: ``replicates`` consecutive seeds no design run uses.

    Parameters
    ----------
    table : pandas.DataFrame
        The design table (its ``seed`` column).
    replicates : int
        Number of validation runs (>= 1).
    first_seed : int or None
        First validation seed; default one above the largest design seed.

    Raises
    ------
    InputError
        If a validation seed is also a design seed.
    """
    used = set(int(s) for s in table["seed"])
    start = max(used) + 1 if first_seed is None else int(first_seed)
    seeds = list(range(start, start + int(replicates)))
    shared = sorted(used.intersection(seeds))
    if shared:
        raise InputError("first_seed", first_seed,
                         f"seeds not used by the design (seeds {sorted(used)}); "
                         f"{shared} would be shared, so validation would not be on fresh "
                         f"packings; use {max(used) + 1} or more, or null")
    return seeds


def write_design(table, path):
    """Write a design table as CSV, atomically (floats round-trip exactly)."""
    with atomic_path(path) as tmp:
        table.to_csv(tmp, index=False)
    return path


def read_design(path):
    """Read a design table written by :func:`write_design`.

    Raises
    ------
    FileInputError
        If the file is missing or has no ``run_id``, ``point_type`` and ``seed`` columns.
    """
    try:
        table = pd.read_csv(path, dtype={"run_id": str, "point_type": str})
    except FileNotFoundError:
        raise FileInputError("design", path, "no such file (has the design step run?)") from None
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as error:
        raise FileInputError("design", path, f"not a design table ({error})") from None
    missing = [c for c in ("run_id", "point_type", "seed") if c not in table.columns]
    if missing or not factor_names(table):
        raise FileInputError("design", path, "not a design table (needs run_id, point_type, "
                             "seed and coded.<factor> columns)")
    return table
