"""MPI domain decomposition of a :class:`bpmpipe.dem.model.Model` (docs/design.md §6).

Ownership changes only at neighbour-list rebuilds (as in LAMMPS): between rebuilds a
particle moves less than half the skin, so ghosts chosen within the cutoff plus skin of
each sub-box at a rebuild still cover every listed pair.  At a rebuild every rank
  1. refreshes its ghosts, so all ranks see the same current positions,
  2. cuts the global bounding box into the Cart grid of sub-boxes,
  3. sends each owned particle (with its wall history) to the owner of its position,
  4. sends each bond and each touching contact's shear history, from the rank owning
     end A, to the new owners of both ends,
  5. sends copies of the particles near each sub-box to that box's rank as ghosts,
and keeps the index lists for the per-step ghost refresh (positions, velocities, spins).
"""

import math
import time

import numpy as np
from mpi4py import MPI

from bpmpipe.dem.bonds import FIELDS, BondedPairs
from bpmpipe.dem.exact_sum import partials
from bpmpipe.dem.neighbour import ContactList, pair_keys
from bpmpipe.dem.state import Particles
from bpmpipe.parallel.decomposition import (
    cart_rank,
    cell_coords,
    choose_dims,
    halo_ranks,
    validate_dims,
)

_GHOST_TAG = 11
#: floats each rank sends per exact sum in the one-exchange path of MpiDomain.exact_sum
EXACT_SLOTS = 16
_STATE = ("pos", "vel", "angvel")
_PARTICLE_FLOATS = ("pos", "vel", "angvel", "radius", "mass", "inertia")


class MpiDomain:
    """Who owns which particle, and every exchange between ranks.

    Parameters
    ----------
    comm : mpi4py.MPI.Comm
        The communicator (passed in, never taken from a global).
    dims : tuple of 3 int, optional
        px x py x pz; chosen from the specimen's shape when not given.
    """

    def __init__(self, comm, dims=None):
        self.comm = comm
        self.size = comm.Get_size()
        self.rank = comm.Get_rank()
        self.requested_dims = dims
        self.dims = None
        self.cart = None
        self.cutoff = 0.0
        self.send_lists = {}
        self.recv_slices = {}
        self.halo_doubles_per_step = 0
        #: wall time spent in the per-step ghost refresh (including waiting for peers)
        self.halo_seconds = 0.0
        #: owned particles this rank has handed to another rank since the first
        #: distribution of the model
        self.migrations = 0

    # --- reductions ----------------------------------------------------------------------
    def max(self, value):
        return self.comm.allreduce(value, op=MPI.MAX)

    def min(self, value):
        return self.comm.allreduce(value, op=MPI.MIN)

    def sum(self, value):
        return self.comm.allreduce(value, op=MPI.SUM)

    def gather(self, values):
        """Concatenate an array over ranks in rank order, on every rank."""
        return np.concatenate(self.comm.allgather(np.asarray(values)))

    def exact_sum(self, values):
        """Exactly rounded sum of ``values`` (an array, this rank's part) over every
        rank, the same on every rank; or a list of such sums for a list of arrays, in
        one exchange.

        Each rank sends its values, or when there are more than :data:`EXACT_SLOTS` of
        them their expansion (:mod:`bpmpipe.dem.exact_sum`: a few floats whose exact sum
        is that of the values), and ``math.fsum`` of what all ranks sent is exactly
        rounded, so the result does not depend on which rank holds which value: it
        equals ``SerialDomain.exact_sum`` of all of them.  One ``Allgather`` of
        :data:`EXACT_SLOTS` + 1 floats per sum; an expansion longer than its slot (not
        met in practice: it takes values spread over many orders of magnitude) is sent
        whole in a second exchange, on every rank alike (each sees every count).
        """
        many = isinstance(values, list)
        rows = list(values) if many else [values]
        m, slots = len(rows), EXACT_SLOTS
        out = np.zeros(m * (slots + 1))
        for i, row in enumerate(rows):
            if len(row) > slots:
                row = rows[i] = partials(row)
            out[i] = len(row)
            if len(row) <= slots:
                out[m + i * slots:m + i * slots + len(row)] = row
        every = np.empty((self.size, len(out)))
        self.comm.Allgather(out, every)
        if (every[:, :m] > slots).any():
            whole = self.comm.allgather([np.asarray(row, dtype=np.float64) for row in rows])
            sums = [math.fsum(np.concatenate([rank[i] for rank in whole])) for i in range(m)]
        else:
            # the unused slots hold +0.0, which changes no sum (fsum never returns -0.0)
            table = every[:, m:].tolist()
            sums = [math.fsum(v for rank in table for v in rank[i * slots:(i + 1) * slots])
                    for i in range(m)]
        return sums if many else sums[0]

    def fresh(self):
        """A new domain on the same communicator and requested decomposition, for
        another model (a domain keeps the ghost lists of the model it distributed)."""
        return MpiDomain(self.comm, self.requested_dims)

    # --- per-step ghost refresh --------------------------------------------------------
    def update_ghosts(self, model):
        """Copy positions, velocities and spins of owned particles into their ghosts."""
        clock = time.perf_counter()
        p = model.particles
        requests, inbox = [], []
        for source, (start, stop) in self.recv_slices.items():
            buf = np.empty((stop - start, 9))
            requests.append(self.comm.Irecv(buf, source=source, tag=_GHOST_TAG))
            inbox.append((buf, start, stop))
        outbox = []
        for dest, idx in self.send_lists.items():
            buf = np.concatenate([p.pos[idx], p.vel[idx], p.angvel[idx]], axis=1)
            outbox.append(buf)
            requests.append(self.comm.Isend(buf, dest=dest, tag=_GHOST_TAG))
        MPI.Request.Waitall(requests)
        for buf, start, stop in inbox:
            p.pos[start:stop] = buf[:, 0:3]
            p.vel[start:stop] = buf[:, 3:6]
            p.angvel[start:stop] = buf[:, 6:9]
        self.halo_seconds += time.perf_counter() - clock

    # --- redistribution at a rebuild ---------------------------------------------------
    def _grid(self, model):
        p, k = model.particles, model.n_owned
        lo = np.array([self.min(float(p.pos[:k, a].min()) if k else math.inf)
                       for a in range(3)])
        hi = np.array([self.max(float(p.pos[:k, a].max()) if k else -math.inf)
                       for a in range(3)])
        r_max = self.max(float(p.radius[:k].max()) if k else 0.0)
        b = model.bonds
        if b.count:
            span = np.linalg.norm(p.pos[b.j] - p.pos[b.i], axis=1).max()
        else:
            span = 0.0
        self.cutoff = max(2.0 * r_max, self.max(float(span))) + model.skin
        length = np.maximum(hi - lo, 1e-300)
        if self.dims is None:
            dims = self.requested_dims or choose_dims(self.size, length)
            self.dims = validate_dims(dims, self.size, hi - lo, self.cutoff)
            self.cart = self.comm.Create_cart(self.dims, periods=[False] * 3, reorder=False)
            mine = self.cart.Get_coords(self.rank)
            assert cart_rank(mine, self.dims) == self.rank
        # a hair wider so that the extreme particle maps inside the grid
        return lo, length * (1.0 + 1e-12)

    def redistribute(self, model):
        """Move particles, bonds and contact history to their new owners; make ghosts."""
        if self.send_lists or self.recv_slices:
            self.update_ghosts(model)
        lo, length = self._grid(model)
        p, b, w, k = model.particles, model.bonds, model.walls, model.n_owned
        owner = cart_rank(cell_coords(p.pos, lo, length, self.dims), self.dims)

        # particles with their wall history
        if self.send_lists or self.recv_slices:
            self.migrations += int(np.count_nonzero(owner[:k] != self.rank))
        outgoing = [[] for _ in range(self.size)]
        for dest in range(self.size):
            sel = np.flatnonzero(owner[:k] == dest)
            if len(sel):
                outgoing[dest] = [{name: getattr(p, name)[sel] for name in
                                   _PARTICLE_FLOATS + ("gid", "driven")}
                                  | {"wall_shear": w.shear[:, sel], "wall_fn":
                                     w.normal_force[:, sel]}]
        arrived = [part for parts in self.comm.alltoall(outgoing) for part in parts]
        owned = _concat(arrived, ("gid", "driven", "wall_shear", "wall_fn"),
                        n_walls=w.count)
        order = np.argsort(owned["gid"], kind="stable")
        owned = {key: value[order] if key not in ("wall_shear", "wall_fn")
                 else value[:, order] for key, value in owned.items()}

        # bonds and contact history, from the rank owning end A to both new owners
        canonical = np.flatnonzero(b.i < k)
        gid = p.gid
        outgoing = [[] for _ in range(self.size)]
        for dest in range(self.size):
            sel = canonical[(owner[b.i[canonical]] == dest) | (owner[b.j[canonical]] == dest)]
            if len(sel):
                rec = {f: getattr(b, f)[sel] for f in FIELDS[2:]}
                rec["gid_a"], rec["gid_b"] = gid[b.i[sel]], gid[b.j[sel]]
                outgoing[dest].append(("bond", rec))
        c = model.contacts
        touching = np.flatnonzero((c.i < k) & (np.abs(c.fs).sum(axis=1) > 0.0))
        for dest in range(self.size):
            sel = touching[(owner[c.i[touching]] == dest) | (owner[c.j[touching]] == dest)]
            if len(sel):
                outgoing[dest].append(("contact", {"gid_a": gid[c.i[sel]],
                                                   "gid_b": gid[c.j[sel]], "fs": c.fs[sel]}))
        arrived = [item for parts in self.comm.alltoall(outgoing) for item in parts]

        # ghosts: owned particles near other sub-boxes
        pos_owned = owned["pos"]
        points, ranks = halo_ranks(pos_owned, lo, length, self.dims, self.cutoff)
        outgoing = [[] for _ in range(self.size)]
        send_lists = {}
        for dest in range(self.size):
            if dest == self.rank:
                continue
            sel = points[ranks == dest]
            if len(sel):
                send_lists[dest] = sel
                outgoing[dest] = [{name: owned[name][sel] for name in
                                   _PARTICLE_FLOATS + ("gid", "driven")}]
        ghosts_in = self.comm.alltoall(outgoing)
        recv_slices, ghost_parts = {}, []
        start = len(owned["gid"])
        for source in range(self.size):
            for part in ghosts_in[source]:
                n = len(part["gid"])
                recv_slices[source] = (start, start + n)
                ghost_parts.append(part)
                start += n
        ghosts = _concat(ghost_parts, ("gid", "driven"))
        self.send_lists, self.recv_slices = send_lists, recv_slices

        # the new local arrays: owned (by gid), then ghosts (by source rank, then gid)
        n_owned = len(owned["gid"])
        new = Particles(**{name: np.ascontiguousarray(
            np.concatenate([owned[name], ghosts[name]])) for name in
            _PARTICLE_FLOATS + ("gid", "driven")},
            force=np.zeros((n_owned + len(ghosts["gid"]), 3)),
            torque=np.zeros((n_owned + len(ghosts["gid"]), 3)))
        model.particles = new
        model.n_owned = n_owned
        n_local = new.count
        w.shear = np.zeros((w.count, n_local, 3))
        w.shear[:, :n_owned] = owned["wall_shear"]
        w.normal_force = np.zeros((w.count, n_local))
        w.normal_force[:, :n_owned] = owned["wall_fn"]
        w.candidates = np.zeros((w.count, n_local), dtype=np.uint8)
        self.halo_doubles_per_step = 9 * sum(len(v) for v in send_lists.values())

        lookup = np.argsort(new.gid, kind="stable")
        sorted_gid = new.gid[lookup]

        def local(g):
            at = np.searchsorted(sorted_gid, g)
            if len(g) and (at.max(initial=0) >= len(sorted_gid)
                           or (sorted_gid[np.minimum(at, len(sorted_gid) - 1)] != g).any()):
                raise RuntimeError("a pair end is neither owned nor a ghost: the ghost "
                                   "cutoff is too small")
            return lookup[at]

        bonds = [rec for kind, rec in arrived if kind == "bond"]
        if bonds:
            merged = {key: np.concatenate([r[key] for r in bonds]) for key in bonds[0]}
            i, j = local(merged.pop("gid_a")), local(merged.pop("gid_b"))
            keys = pair_keys(i, j, new.gid)
            order = np.argsort(keys, kind="stable")
            model.bonds = BondedPairs(i[order].astype(np.int32), j[order].astype(np.int32),
                                      *(merged[f][order] for f in FIELDS[2:]))
        else:
            model.bonds = b.subset(np.zeros(0, dtype=np.int64))
        contacts = [rec for kind, rec in arrived if kind == "contact"]
        if contacts:
            i = local(np.concatenate([r["gid_a"] for r in contacts]))
            j = local(np.concatenate([r["gid_b"] for r in contacts]))
            fs = np.concatenate([r["fs"] for r in contacts])
            keys = pair_keys(i, j, new.gid)
            order = np.argsort(keys, kind="stable")
            model.contacts = ContactList(i[order].astype(np.int32), j[order].astype(np.int32),
                                         keys[order], fs[order])
        else:
            model.contacts = ContactList.empty()


def _concat(parts, int_fields, n_walls=None):
    names = list(_PARTICLE_FLOATS) + list(int_fields)
    if not parts:
        empty = {"pos": np.zeros((0, 3)), "vel": np.zeros((0, 3)), "angvel": np.zeros((0, 3)),
                 "radius": np.zeros(0), "mass": np.zeros(0), "inertia": np.zeros(0),
                 "gid": np.zeros(0, np.int64), "driven": np.zeros(0, np.uint8)}
        if n_walls is not None:
            empty["wall_shear"] = np.zeros((n_walls, 0, 3))
            empty["wall_fn"] = np.zeros((n_walls, 0))
        return {name: empty[name] for name in names}
    out = {}
    for name in names:
        axis = 1 if name in ("wall_shear", "wall_fn") else 0
        out[name] = np.concatenate([part[name] for part in parts], axis=axis)
    return out
