"""Cartesian decomposition of a box into px x py x pz sub-boxes (MPI Cart order)."""

import itertools

import numpy as np

from bpmpipe.errors import InputError


def choose_dims(size, extent):
    """The px x py x pz with px*py*pz = size that cuts the least area (so the least halo
    traffic); on a tie, more cuts along z.  A tall specimen gets slabs along z."""
    best = None
    for px in range(1, size + 1):
        if size % px:
            continue
        for py in range(1, size // px + 1):
            if (size // px) % py:
                continue
            pz = size // (px * py)
            dims = (px, py, pz)
            # cut area: each cut plane across axis a has the area of the other two extents
            area = sum((d - 1) * np.prod(np.delete(extent, a)) for a, d in enumerate(dims))
            key = (area, -pz, dims)
            if best is None or key < best[0]:
                best = (key, dims)
    return best[1]


def validate_dims(dims, size, extent, cutoff):
    """Check a requested or chosen decomposition against the rank count and the size of
    the specimen: every sub-box must be at least one interaction cutoff wide."""
    dims = tuple(int(d) for d in dims)
    if len(dims) != 3 or min(dims) < 1 or int(np.prod(dims)) != size:
        raise InputError("decomposition", "x".join(map(str, dims)),
                         f"px*py*pz must equal the number of ranks ({size})")
    for axis, (d, length) in enumerate(zip(dims, extent, strict=True)):
        if d > 1 and length / d < cutoff:
            most = max(1, int(length / cutoff))
            raise InputError("ranks", size,
                             f"the specimen is {length:.4g} m along {'xyz'[axis]}, so at most "
                             f"{most} sub-domains fit across it (each >= the interaction "
                             f"cutoff {cutoff:.3g} m); use fewer ranks or another "
                             "decomposition")
    return dims


def cart_rank(coords, dims):
    """Rank of Cartesian coordinates in MPI's row-major Cart order."""
    coords = np.asarray(coords)
    return (coords[..., 0] * dims[1] + coords[..., 1]) * dims[2] + coords[..., 2]


def cell_coords(x, lo, length, dims):
    """Sub-box coordinates of points (n, 3), clipped into the grid."""
    scaled = np.floor((x - lo) / length * np.asarray(dims)).astype(np.int64)
    return np.clip(scaled, 0, np.asarray(dims) - 1)


def halo_ranks(x, lo, length, dims, cutoff):
    """For each point, the ranks whose sub-box, grown by ``cutoff``, contains it.

    Returns (point index, rank) pairs as two arrays, sorted by point.
    """
    low = cell_coords(x - cutoff, lo, length, dims)
    high = cell_coords(x + cutoff, lo, length, dims)
    near = np.flatnonzero((low != high).any(axis=1))
    points, ranks = [], []
    for i in near:
        ranges = [range(low[i, k], high[i, k] + 1) for k in range(3)]
        for c in itertools.product(*ranges):
            points.append(i)
            ranks.append(cart_rank(c, dims))
    return np.asarray(points, np.int64), np.asarray(ranks, np.int64)
