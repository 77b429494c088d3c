"""Exact sums whose rounding does not depend on order: the non-overlapping expansion of
a set of floats (Shewchuk 1997, the partials of Python's ``math.fsum``).

A float sum in particle order depends on which rank holds which particle, so a total
summed that way differs between a serial and a domain-decomposed run.  An expansion is
a short list of floats whose exact (real) sum equals the exact sum of the values added
to it; ``math.fsum`` of the expansions of every rank's values, concatenated in any
order, is the exactly rounded total of all of them: the same bits on any number of
ranks and equal to ``math.fsum`` of all the values on one process.  The expansion of a
rank's values is what it sends to the others (a few floats, not every value), see
``exact_sum`` of :class:`bpmpipe.dem.model.SerialDomain` and
:class:`bpmpipe.parallel.domain.MpiDomain`.

Reference: Shewchuk, J.R. (1997). Adaptive precision floating-point arithmetic and fast
robust geometric predicates. Discrete Comput. Geom. 18, 305-363 (Grow-Expansion with
zero elimination, Two-Sum).
"""

import numpy as np
from numba import njit

#: room for the longest expansion of doubles: its components are non-zero and
#: non-overlapping (no two share a bit position), and doubles have 2098 bit positions
#: (2^-1074 to 2^1023), plus the top component, which may be zero
MAX_COMPONENTS = 2100


@njit(cache=True)
def grow_expansion(partials, n, x):
    """Add ``x`` exactly to the expansion ``partials[:n]`` (non-overlapping, increasing
    magnitude); returns its new length.  ``partials`` must have room for
    :data:`MAX_COMPONENTS`.

    Each component meets ``x`` in an exact Two-Sum (hi + lo = x + y exactly, the larger
    magnitude first, as in ``math.fsum``); non-zero remainders are kept, the carry goes
    on.  Finite values only (forces and stiffnesses: the blow-up guard stops a run
    before anything overflows).
    """
    i = 0
    for j in range(n):
        y = partials[j]
        if abs(x) < abs(y):
            x, y = y, x
        hi = x + y
        lo = y - (hi - x)
        if lo != 0.0:
            partials[i] = lo
            i += 1
        x = hi
    partials[i] = x
    return i + 1


@njit(cache=True)
def expansion(values, partials):
    """Fill ``partials`` with the expansion of ``values`` (1-D); returns its length."""
    n = 0
    for k in range(values.shape[0]):
        if values[k] != 0.0:
            n = grow_expansion(partials, n, values[k])
    return n


def partials(values):
    """The expansion of ``values`` (any shape) as a new 1-D array: ``math.fsum`` of it,
    alone or joined with other expansions, gives the exactly rounded sum."""
    values = np.ascontiguousarray(values, dtype=np.float64).reshape(-1)
    out = np.empty(MAX_COMPONENTS)
    return out[:expansion(values, out)].copy()
