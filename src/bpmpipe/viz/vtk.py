"""VTK XML output of a model for ParaView: particles and bonds with their break state.

One ``.vtu`` file (VTK XML UnstructuredGrid, binary: zlib-compressed, base64-encoded
arrays, written by meshio) per snapshot: every particle is a point and a VTK_VERTEX
cell, every bonded pair a VTK_LINE cell between its two centres.  Point data:
``radius``, ``velocity``, ``gid``.  Cell data: ``kind`` (0 particle, 1 bond),
``bond_state`` (1 intact, 0 broken, -1 for particle cells), ``break_mode`` (0 intact, 1
tension, 2 shear, -1 for particle cells) and ``bond_normal_force`` (N, tension
positive).  In ParaView: Glyph (sphere, scale by ``radius``) on the points, Threshold on
``kind`` = 1 and colour by ``break_mode`` for the crack pattern.  A ``.pvd`` collection
lists the snapshots of a run with their simulated times.

The points are the particles in global-id order and the bond lines in a fixed order, so
a snapshot is byte-identical whatever the number of MPI ranks that made it.
:func:`read_vtu` reads a snapshot back into arrays.

Reference: Kitware, "VTK file formats" (VTK User's Guide, 11th ed., ch. 19; the XML
UnstructuredGrid and Collection formats); N. Schlömer et al., meshio.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import meshio
import numpy as np

from bpmpipe.data.atomic import atomic_path, write_text_atomic
from bpmpipe.dem.checkpoint import gather_state

VTK_VERTEX = 1
VTK_LINE = 3
#: how the arrays of a .vtu are stored (meshio's vtu writer options)
VTU_OPTIONS = {"binary": True, "compression": "zlib"}
CELL_FIELDS = ("kind", "bond_state", "break_mode", "bond_normal_force")


def bond_lines(state):
    """Every bond of the specimen as (point index a, point index b, state, mode, force).

    ``state`` is :func:`~bpmpipe.dem.checkpoint.gather_state` output, so the points are
    the particles in global-id order whatever the number of ranks.  The model's bond
    list holds the intact bonds and the broken ones still in contact; broken bonds whose
    ends have moved apart are pruned from it, so their lines come from the break records
    (matched by global ids).  ``mode`` is 0 for intact bonds, else the recorded break
    mode; ``force`` is the bond normal force (0 for pruned bonds).
    """
    gid = state["particle_gid"]
    span = int(gid.max()) + 1 if len(gid) else 1
    key_list = state["bond_gid_a"] * span + state["bond_gid_b"]
    key_break = state["break_gid_a"] * span + state["break_gid_b"]
    bond_state = state["bond_state"].astype(np.int8)
    order = np.argsort(key_break)
    sorted_keys = key_break[order]
    at = np.minimum(np.searchsorted(sorted_keys, key_list), max(len(order) - 1, 0))
    recorded = (sorted_keys[at] == key_list) if len(order) else np.zeros(len(key_list), bool)
    recorded_mode = state["break_mode"][order][at] if len(order) else 0
    mode = np.where(recorded & (bond_state == 0), recorded_mode, 0).astype(np.int8)
    pruned = ~np.isin(key_break, key_list)
    gid_a = np.concatenate([state["bond_gid_a"], state["break_gid_a"][pruned]])
    gid_b = np.concatenate([state["bond_gid_b"], state["break_gid_b"][pruned]])
    bond_state = np.concatenate([bond_state, np.zeros(int(pruned.sum()), np.int8)])
    mode = np.concatenate([mode, state["break_mode"][pruned].astype(np.int8)])
    force = np.concatenate([state["bond_fn"], np.zeros(int(pruned.sum()))])
    return (np.searchsorted(gid, gid_a), np.searchsorted(gid, gid_b), bond_state, mode,
            force)


def vtu_mesh(state: dict) -> meshio.Mesh:
    """The particles and bonds of a gathered model state (see :func:`bond_lines`) as a
    :class:`meshio.Mesh`: a ``vertex`` cell block of the particles, then a ``line`` block
    of the bonds (left out when there are none)."""
    a, c, bond_state, mode, force = bond_lines(state)
    n, m = len(state["particle_gid"]), len(a)
    cells = [("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))]
    minus = np.full(n, -1, np.int8)
    cell_data = {"kind": [np.zeros(n, np.int8)], "bond_state": [minus],
                 "break_mode": [minus], "bond_normal_force": [np.zeros(n)]}
    if m:
        cells.append(("line", np.stack([a, c], axis=1).astype(np.int64)))
        for name, values in zip(CELL_FIELDS, (np.ones(m, np.int8), bond_state.astype(np.int8),
                                              mode.astype(np.int8),
                                              np.asarray(force, float)), strict=True):
            cell_data[name].append(values)
    point_data = {
        "radius": np.asarray(state["particle_radius"], float),
        "velocity": np.asarray(state["particle_vel"], float).reshape(n, 3),
        "gid": np.asarray(state["particle_gid"], np.int64),
    }
    return meshio.Mesh(np.asarray(state["particle_pos"], float).reshape(n, 3), cells,
                       point_data=point_data, cell_data=cell_data)


def write_vtu(path: str | os.PathLike, model) -> None:
    """Write one snapshot of ``model`` to ``path`` (.vtu), atomically.

    Collective under MPI: every rank calls it, rank 0 writes the whole specimen.
    """
    state = gather_state(model)
    if model.domain.rank == 0:
        mesh = vtu_mesh(state)
        with atomic_path(path) as tmp:
            meshio.write(tmp, mesh, file_format="vtu", **VTU_OPTIONS)


def read_vtu(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """A snapshot written by :func:`write_vtu` as arrays.

    Returns
    -------
    dict
        ``position`` (n, 3), ``radius``, ``velocity`` (n, 3), ``gid`` per particle;
        ``cell_type`` (VTK_VERTEX or VTK_LINE) and the cell data ``kind``,
        ``bond_state``, ``break_mode``, ``bond_normal_force`` per cell (the n particles
        first, then the bonds); ``lines`` (m, 2), the point indices of each bond.
    """
    mesh = meshio.read(path, file_format="vtu")
    codes = {"vertex": VTK_VERTEX, "line": VTK_LINE}
    out = {"position": mesh.points, **mesh.point_data}
    out["cell_type"] = np.concatenate([np.full(len(b.data), codes[b.type], np.uint8)
                                       for b in mesh.cells])
    for name in CELL_FIELDS:
        out[name] = np.concatenate(mesh.cell_data[name])
    lines = [b.data for b in mesh.cells if b.type == "line"]
    out["lines"] = lines[0] if lines else np.zeros((0, 2), np.int64)
    return out


def pvd_text(entries):
    """A ParaView collection of (time, file name) snapshots."""
    rows = [f'<DataSet timestep="{t:.9g}" group="" part="0" file="{name}"/>'
            for t, name in entries]
    return "\n".join(['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1">',
                      "<Collection>", *rows, "</Collection>", "</VTKFile>", ""])


class VtkSeries:
    """Snapshots of a running test at chosen steps and/or every ``every`` steps, and a
    ``.pvd`` that lists them.

    Use as the ``observer`` of a virtual test (it is called after every sample) and call
    :meth:`write` once more at the end for the final state.  The first sample is always
    written; a chosen step is written at the first sample at or after it (the test's
    ``test.sample_every`` is the resolution).  Steps count from the start of the model,
    as the ``step`` column of the run file's curves does.  Collective under MPI (rank 0
    writes).

    Parameters
    ----------
    folder : str or Path
        Created if needed; holds ``{prefix}_{step:08d}.vtu`` and ``{prefix}.pvd``.
    prefix : str
    every : int
        Steps between snapshots (>= 0; 0 = none besides the chosen ones).
    at_steps : sequence of int
        Chosen steps.
    """

    def __init__(self, folder: str | os.PathLike, prefix: str, every: int = 0,
                 at_steps: Iterable[int] = ()):
        self.folder = Path(folder)
        self.prefix = prefix
        self.every = int(every)
        self.pending = sorted(int(s) for s in at_steps)
        self.entries = []
        self.last_step = None

    def write(self, model):
        """Write the current state (once per step) and refresh the collection file."""
        if model.step_count == self.last_step:
            return
        name = f"{self.prefix}_{model.step_count:08d}.vtu"
        write_vtu(self.folder / name, model)
        self.entries.append((model.time, name))
        self.last_step = model.step_count
        if model.domain.rank == 0:
            write_text_atomic(self.folder / f"{self.prefix}.pvd", pvd_text(self.entries))

    def __call__(self, model):
        step = model.step_count
        chosen = bool(self.pending) and step >= self.pending[0]
        while self.pending and step >= self.pending[0]:
            self.pending.pop(0)
        if (self.last_step is None or chosen
                or (self.every and step - self.last_step >= self.every)):
            self.write(model)
