"""Numeric flags and thresholds of the DEM, in one place."""

#: bond state: an intact parallel bond, or a pair whose bond broke (or never existed);
#: the linear contact of the pair stays active in both states
BOND_INTACT = 1
BOND_BROKEN = 0

#: break modes recorded for each bond failure
BREAK_TENSION = 1
BREAK_SHEAR = 2

#: neighbour list: skin as a fraction of the smallest radius; the list is rebuilt when
#: a particle (or a wall) has moved more than half the skin since the last build
SKIN_FRACTION = 0.5

#: blow-up guard: a particle travelling more than this fraction of the smallest radius in
#: one step means the explicit integration has lost stability
MAX_STEP_TRAVEL_FRACTION = 0.5

#: a shear or bending history vector whose part in the new contact plane is at most this
#: fraction of its length has lost its direction (the plane turned by more than
#: acos(0.1) = 84 degrees in one step, or round-off along the normal): it is dropped
HISTORY_LOST_FRACTION = 0.1
#: break records kept per step before the pair loop stops recording (a run that breaks
#: more bonds than this in one step is shattering, and the guard reports it)
MAX_BREAKS_PER_STEP = 4096

#: LLVM fast-math flags of the pair kernels (False = strict IEEE).  Kept strict: the
#: blow-up guard relies on NaN comparisons, and the same bits on every rank need the
#: same evaluation order; FMA contraction measured no clear gain here.
#: numba caches a kernel by its own file, so after changing a value in this module
#: clear NUMBA_CACHE_DIR (``make clean``) or the old value stays compiled in.
PAIR_FASTMATH = False
