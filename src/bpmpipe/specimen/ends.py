"""End layers bonded to the interior's coordination (docs/specimens.md).

A ball that grew against a genesis cap has no neighbours where the cap stood, so the
layer of balls against each end has fewer bonds per ball than the interior; loaded
through that layer by a platen, the specimen fails there first.  A cut through a bulk
packing leaves the same deficit (the neighbours beyond the plane), so no way of making
a flat face avoids it.  Here it is compensated: in each end layer the nearest unbonded
pairs that touch the layer are bonded, nearest first, until the layer's mean number of
bonds per ball reaches the interior's.
"""

from __future__ import annotations

import numpy as np

from bpmpipe.dem.neighbour import pairs_within_gap

#: an end layer: the balls whose centre lies within this many mean diameters of an end
END_LAYER_DIAMETERS = 1.0
#: the interior whose coordination the end layers are matched to: the middle half
INTERIOR_FRACTION = 0.5
#: pairs farther apart than this many mean radii are never bonded
MAX_END_GAP_RATIO = 0.5


def match_end_coordination(pos, radius, bond_a, bond_b, height, max_gap_ratio=MAX_END_GAP_RATIO):
    """Extra bonds that bring each end layer's coordination up to the interior's.

    Parameters
    ----------
    pos, radius : ndarray
        Ball centres (z from 0 to ``height``) and radii.
    bond_a, bond_b : ndarray of int
        The bonds installed so far (``bond_a < bond_b`` or not: order is ignored).
    height : float
        Specimen height (m).
    max_gap_ratio : float
        Pairs farther apart than this many mean radii are never bonded.

    Returns
    -------
    (ndarray, ndarray, dict)
        The new pairs (a, b) and a summary: per end the coordination before and after,
        the number of new bonds and the gap of the last one (mean radii), and the
        interior's coordination.
    """
    n = len(radius)
    mean_r = float(radius.mean())
    z = pos[:, 2]
    degree = np.bincount(bond_a, minlength=n) + np.bincount(bond_b, minlength=n)
    margin = 0.5 * (1.0 - INTERIOR_FRACTION) * height
    interior = float(degree[(z >= margin) & (z < height - margin)].mean())
    cand_a, cand_b = pairs_within_gap(pos, radius, max_gap_ratio * mean_r)
    lo, hi = np.minimum(bond_a, bond_b), np.maximum(bond_a, bond_b)
    bonded = np.isin(cand_a * n + cand_b, lo.astype(np.int64) * n + hi)
    cand_a, cand_b = cand_a[~bonded], cand_b[~bonded]
    gap = (np.linalg.norm(pos[cand_b] - pos[cand_a], axis=1) - radius[cand_a]
           - radius[cand_b])
    order = np.argsort(gap, kind="stable")
    cand_a, cand_b, gap = cand_a[order], cand_b[order], gap[order]
    depth = END_LAYER_DIAMETERS * 2.0 * mean_r
    taken = np.zeros(len(gap), bool)
    summary = {"interior_coordination": interior}
    for end, layer in (("bottom", z < depth), ("top", z > height - depth)):
        count = int(layer.sum())
        have = int(degree[layer].sum())
        before = have / count
        need = int(np.ceil(interior * count)) - have
        touching = (layer[cand_a].astype(int) + layer[cand_b]) * ~taken
        gain = np.cumsum(touching)
        # the first candidate at which the layer has enough bonds, or all of them
        last = min(int(np.searchsorted(gain, need)), len(gain) - 1) if need > 0 else -1
        chosen = np.zeros(len(gap), bool)
        chosen[: last + 1] = touching[: last + 1] > 0
        taken |= chosen
        added = int(gain[last]) if last >= 0 else 0
        summary[end] = {"coordination_before": before,
                        "coordination_after": (have + added) / count,
                        "new_bonds": int(chosen.sum()),
                        "last_gap_ratio": float(gap[last] / mean_r) if last >= 0
                        else float("nan")}
    return cand_a[taken], cand_b[taken], summary
