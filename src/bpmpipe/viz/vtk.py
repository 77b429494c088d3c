"""VTK XML output of a model for ParaView: particles and bonds with their break state.

One ``.vtu`` file (VTK XML UnstructuredGrid, ASCII) per snapshot: every particle is a
point and a VTK_VERTEX cell, every bonded pair a VTK_LINE cell between its two centres.
Point data: ``radius``, ``velocity``, ``gid``.  Cell data: ``kind`` (0 particle, 1
bond), ``bond_state`` (1 intact, 0 broken, -1 for particle cells), ``break_mode`` (0
intact, 1 tension, 2 shear, -1 for particle cells) and ``bond_normal_force`` (N,
tension positive).  In ParaView: Glyph (sphere, scale by ``radius``) on the points,
Threshold on ``kind`` = 1 and colour by ``break_mode`` for the crack pattern.  A ``.pvd``
collection lists the snapshots of a run with their simulated times.

Reference: Kitware, "VTK file formats" (VTK User's Guide, 11th ed., ch. 19; the XML
UnstructuredGrid and Collection formats).
"""

from pathlib import Path

import numpy as np

from bpmpipe.data.atomic import write_text_atomic
from bpmpipe.dem.checkpoint import gather_state

VTK_VERTEX = 1
VTK_LINE = 3


def _array(name, values, vtk_type, components=1, fmt="%.9g"):
    flat = np.asarray(values).reshape(-1)
    text = " ".join(fmt % v for v in flat) if flat.size else ""
    return (f'<DataArray type="{vtk_type}" Name="{name}" NumberOfComponents="{components}" '
            f'format="ascii">{text}</DataArray>')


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


def vtu_text(state):
    """The VTK XML UnstructuredGrid document of a gathered model state's particles and
    bonds (see :func:`bond_lines`)."""
    a, c, bond_state, mode, force = bond_lines(state)
    n, m = len(state["particle_gid"]), len(a)
    connectivity = np.concatenate([np.arange(n, dtype=np.int64),
                                   np.stack([a, c], axis=1).reshape(-1)])
    offsets = np.concatenate([np.arange(1, n + 1, dtype=np.int64),
                              n + 2 * np.arange(1, m + 1, dtype=np.int64)])
    types = np.concatenate([np.full(n, VTK_VERTEX, np.uint8), np.full(m, VTK_LINE, np.uint8)])
    minus = np.full(n, -1, np.int8)
    kind = np.concatenate([np.zeros(n, np.int8), np.ones(m, np.int8)])
    force = np.concatenate([np.zeros(n), force])
    bond_state = np.concatenate([minus, bond_state])
    mode = np.concatenate([minus, mode])
    return "\n".join([
        '<?xml version="1.0"?>',
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt64">',
        "<UnstructuredGrid>",
        f'<Piece NumberOfPoints="{n}" NumberOfCells="{n + m}">',
        '<PointData Scalars="radius" Vectors="velocity">',
        _array("radius", state["particle_radius"], "Float64"),
        _array("velocity", state["particle_vel"], "Float64", 3),
        _array("gid", state["particle_gid"], "Int64", fmt="%d"),
        "</PointData>",
        '<CellData Scalars="break_mode">',
        _array("kind", kind, "Int8", fmt="%d"),
        _array("bond_state", bond_state, "Int8", fmt="%d"),
        _array("break_mode", mode, "Int8", fmt="%d"),
        _array("bond_normal_force", force, "Float64"),
        "</CellData>",
        "<Points>",
        _array("position", state["particle_pos"], "Float64", 3),
        "</Points>",
        "<Cells>",
        _array("connectivity", connectivity, "Int64", fmt="%d"),
        _array("offsets", offsets, "Int64", fmt="%d"),
        _array("types", types, "UInt8", fmt="%d"),
        "</Cells>",
        "</Piece>",
        "</UnstructuredGrid>",
        "</VTKFile>",
        "",
    ])


def write_vtu(path, model):
    """Write one snapshot of ``model`` to ``path`` (.vtu), atomically.

    Collective under MPI: every rank calls it, rank 0 writes the whole specimen.
    """
    state = gather_state(model)
    if model.domain.rank == 0:
        write_text_atomic(path, vtu_text(state))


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

    def __init__(self, folder, prefix, every=0, at_steps=()):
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
