"""Which MPI rank this process is, with mpi4py imported only under an MPI launcher.

A plain ``bpmpipe ucs`` runs serially and must work without mpi4py (an optional
dependency), so the launcher is recognised by the environment it gives its ranks
before mpi4py is imported.
"""

import os

from bpmpipe.errors import InputError

#: job-size variables of MPI launchers: MPICH's Hydra and Intel MPI (also srun with
#: PMI-2), Open MPI, MVAPICH
SIZE_VARIABLES = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "MV2_COMM_WORLD_SIZE")
#: variables of launchers that do not state the job size (PMIx, e.g. srun --mpi=pmix);
#: under those, MPI itself is asked
RANK_VARIABLES = ("PMIX_RANK", "PMI_RANK")


def launched_by_mpi():
    """Whether an MPI launcher may have started this process among other ranks.

    True if a launcher's job-size variable is above 1, or if only a rank variable is
    set; a plain start and ``mpiexec -n 1`` give False.
    """
    for name in SIZE_VARIABLES:
        if name in os.environ:
            return os.environ[name].strip() != "1"
    return any(name in os.environ for name in RANK_VARIABLES)


def rank_and_size():
    """(rank, size) of MPI's world if mpi4py is in use, else (0, 1)."""
    if not launched_by_mpi():
        return 0, 1
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    return comm.Get_rank(), comm.Get_size()


def check_decomposition(dims, ranks):
    """Refuse a ``--decomposition`` (tuple or None) that does not fit ``ranks``."""
    if dims is not None and (min(dims) < 1 or dims[0] * dims[1] * dims[2] != ranks):
        raise InputError("--decomposition", "x".join(map(str, dims)),
                         f"px*py*pz must equal the number of ranks ({ranks})")


def world(decomposition=None):
    """The MPI domain (None when serial) and this process's rank.

    Under ``mpiexec -n N`` with N > 1 the run is domain-decomposed; a plain start (or
    N = 1) runs serially.

    Parameters
    ----------
    decomposition : tuple of int, optional
        ``--decomposition`` (px, py, pz); checked against the number of ranks.

    Returns
    -------
    tuple
        (:class:`bpmpipe.parallel.domain.MpiDomain` or None, rank).
    """
    rank, size = rank_and_size()
    check_decomposition(decomposition, size)
    if size == 1:
        return None, 0
    from mpi4py import MPI

    from bpmpipe.parallel.domain import MpiDomain
    from bpmpipe.warmup import warm_kernels

    comm = MPI.COMM_WORLD
    # one rank fills the numba cache while the others wait, then they load it
    if rank == 0:
        warm_kernels()
    comm.Barrier()
    return MpiDomain(comm, decomposition), rank


def one_rank_only(command):
    """Refuse to run ``command`` on more than one rank: only ``ucs`` and ``bts`` are
    domain-decomposed, and N ranks each running the whole test would repeat it N times."""
    size = rank_and_size()[1]
    if size > 1:
        raise InputError("mpiexec -n", size, f"`bpmpipe {command}` runs on 1 rank (only "
                         "`bpmpipe ucs` and `bpmpipe bts` are domain-decomposed)")
