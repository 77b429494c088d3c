"""Packing seeds of the design runs: the packings as blocks.

A packing (one seed) shifts every response measured on it by a seed offset, the
packing-to-packing scatter; runs on the same packing differ by their micro-parameters
and a smaller within-seed scatter.  The rule (docs/design.md §7):

* ``blocks = B`` packings carry the factorial and axial runs (common random numbers
  within each packing): the factorial core on seed ``base_seed``; for B >= 2 the axial
  pair (-alpha, +alpha) of factor i on seed ``base_seed + 1 + i mod (B - 1)``.  Both
  runs of a pair share a packing, so a seed offset never tilts a main effect, and the
  factorial core stays whole, so no main effect or two-factor interaction is confounded
  with a packing (any split of a resolution-V half fraction would confound one);
* the first B centre runs sit one on each block seed: every block has a run at the
  centre, so its offset is measured there and not aliased with the pure quadratic terms
  (with no centre on the common seed, a +1 offset of that seed adds about +0.2 to every
  square term);
* the other centre runs each get a fresh seed ``base_seed + B``, ``base_seed + B + 1``,
  ...: with the block seeds they measure the seed-to-seed variance.

The response surface is then fitted with the packing as a random effect
(:mod:`bpmpipe.rsm.packing`).  Seeds used elsewhere in a campaign (validation runs)
must avoid the design's seeds.
"""

import numpy as np

from bpmpipe.errors import InputError

#: largest seed: numpy's legacy seeding and most DEM codes take unsigned 32-bit seeds
MAX_SEED = 2**32 - 1

#: default number of packings carrying the factorial and axial runs: one, common random
#: numbers throughout (a campaign chooses its own, config design.blocks)
DEFAULT_BLOCKS = 1


def assign_seeds(design, base_seed, centre_replicate_seeds=True, blocks=DEFAULT_BLOCKS):
    """Return a copy of ``design`` with an integer column ``seed``.

    Parameters
    ----------
    design : pandas.DataFrame
        A table from :func:`bpmpipe.doe.central_composite` (needs ``point_type`` and
        the ``coded.<factor>`` columns).
    base_seed : int
        Seed of the packing of the factorial core.
    centre_replicate_seeds : bool
        If true (the default), centre runs after the first ``blocks`` get fresh seeds.
        If false, every run shares ``base_seed`` (``blocks`` must be 1); a deterministic
        simulation then gives identical centre responses, which is only useful to check
        that the runs are reproducible.
    blocks : int
        Packings carrying the factorial and axial runs, 1 to 1 + number of factors
        (see the module docstring).  Needs at least ``blocks`` centre runs.

    Returns
    -------
    pandas.DataFrame
        The design with ``seed`` (int64) appended.
    """
    if "point_type" not in design.columns:
        raise InputError("design", list(design.columns), "a design table with a point_type column")
    coded_columns = [c for c in design.columns if c.startswith("coded.")]
    point_type = design["point_type"].to_numpy()
    is_centre = point_type == "centre"
    n_centre = int(is_centre.sum())
    whole_blocks = isinstance(blocks, int | np.integer) and not isinstance(blocks, bool)
    max_blocks = 1 + len(coded_columns)
    if not whole_blocks or not 1 <= blocks <= max_blocks:
        raise InputError("blocks", blocks, f"a whole number in [1, {max_blocks}] (1 + factors)")
    if blocks > n_centre and centre_replicate_seeds:
        raise InputError("blocks", blocks, f"at most the number of centre runs ({n_centre}): "
                         "every block packing needs a centre run")
    if not centre_replicate_seeds and blocks != 1:
        raise InputError("blocks", blocks, "1 when the centre runs share the base seed")
    whole = isinstance(base_seed, int | np.integer) and not isinstance(base_seed, bool)
    highest = MAX_SEED - (max(n_centre, blocks) if centre_replicate_seeds else 0)
    if not whole or not 0 <= base_seed <= highest:
        raise InputError("base_seed", base_seed, f"a whole number in [0, {highest}]")

    block = np.ones(len(design), dtype=np.int64)
    if blocks > 1:
        axial = np.flatnonzero(point_type == "axial")
        coded = design[coded_columns].to_numpy(dtype=float)
        axis = np.argmax(np.abs(coded[axial]), axis=1)
        block[axial] = 2 + axis % (blocks - 1)
    centre = np.flatnonzero(is_centre)
    if centre_replicate_seeds:
        block[centre] = 0
        block[centre[:blocks]] = np.arange(1, blocks + 1)
    seeds = base_seed + block - 1
    if centre_replicate_seeds:
        seeds[centre[blocks:]] = base_seed + blocks + np.arange(n_centre - blocks)
    seeded = design.copy()
    seeded["seed"] = seeds.astype(np.int64)
    return seeded
