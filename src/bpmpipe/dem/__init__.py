"""The 3D bonded-particle DEM: state, neighbour search, contact and bond laws, walls,
integrator and the pair loops that tie them together (numba kernels over plain arrays)."""

from bpmpipe.dem.numba_cache import use_source_cache

# before any kernel module is imported: numba binds a kernel's cache folder when it is
# decorated (see bpmpipe.dem.numba_cache for why the folder follows the source)
use_source_cache()
