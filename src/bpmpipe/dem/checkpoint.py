"""The whole state of a model as global arrays by gid, and a model rebuilt from it.

Used for restart files: the state is gathered from every rank and ordered by global id,
so a run can resume on any number of ranks.  The model is rebuilt with rank 0 holding
everything and distributed by its first rebuild; because a restart is only written
right after a rebuild, the resumed run is in exactly the state the original run had.
"""

import math

import numpy as np

from bpmpipe.dem.bonds import FIELDS, BondedPairs
from bpmpipe.dem.model import BreakLog, Model
from bpmpipe.dem.neighbour import ContactList, pair_keys
from bpmpipe.dem.state import Particles
from bpmpipe.dem.walls import PlanarWalls

PARTICLE_FIELDS = ("pos", "vel", "angvel", "radius", "mass", "inertia", "gid", "driven")
WALL_FIELDS = ("point", "normal", "velocity", "friction")


def gather_state(model):
    """Every array of the model's state, global and sorted by gid (same on all ranks)."""
    d, p, k = model.domain, model.particles, model.n_owned
    state = {f"particle_{f}": d.gather(getattr(p, f)[:k]) for f in PARTICLE_FIELDS}
    order = np.argsort(state["particle_gid"], kind="stable")
    state = {key: value[order] for key, value in state.items()}
    w = model.walls
    state["wall_shear"] = np.stack([d.gather(w.shear[i, :k]) for i in range(w.count)]
                                   )[:, order] if w.count else np.zeros((0, len(order), 3))
    state["wall_normal_force"] = np.stack([d.gather(w.normal_force[i, :k])
                                           for i in range(w.count)])[:, order] \
        if w.count else np.zeros((0, len(order)))
    for f in WALL_FIELDS:
        state[f"wall_{f}"] = getattr(w, f)
    b = model.bonds
    mine = b.i < k  # each bond once: from the rank owning end A
    bonds = {f"bond_{f}": d.gather(getattr(b, f)[mine]) for f in FIELDS[2:]}
    bonds["bond_gid_a"] = d.gather(p.gid[b.i[mine]])
    bonds["bond_gid_b"] = d.gather(p.gid[b.j[mine]])
    order = np.lexsort((bonds["bond_gid_b"], bonds["bond_gid_a"]))
    state.update({key: value[order] for key, value in bonds.items()})
    c = model.contacts
    touching = (c.i < k) & (np.abs(c.fs).sum(axis=1) > 0.0)
    contacts = {"contact_gid_a": d.gather(p.gid[c.i[touching]]),
                "contact_gid_b": d.gather(p.gid[c.j[touching]]),
                "contact_fs": d.gather(c.fs[touching])}
    order = np.lexsort((contacts["contact_gid_b"], contacts["contact_gid_a"]))
    state.update({key: value[order] for key, value in contacts.items()})
    breaks = model.gathered_breaks()
    state.update({f"break_{key}": value for key, value in breaks.items()})
    state["counters"] = np.array([model.step_count, model.rebuilds, model.orientation_step,
                                  *model.limit_pairs], dtype=np.int64)
    # the last stability limit (NaN: never computed), so a resumed run re-checks it alike
    state["clock"] = np.array([model.time, model.dt,
                               math.nan if model.limit is None else model.limit])
    return state


def model_from_state(state, laws, domain=None):
    """Rebuild a model from :func:`gather_state` output (rank 0 holds it all at first)."""
    whole = domain is None or domain.rank == 0
    keep = slice(None) if whole else slice(0, 0)
    n = len(state["particle_gid"][keep])
    p = Particles(**{f: np.ascontiguousarray(state[f"particle_{f}"][keep])
                     for f in PARTICLE_FIELDS},
                  force=np.zeros((n, 3)), torque=np.zeros((n, 3)))
    index = {int(g): i for i, g in enumerate(p.gid)}
    ga, gb = state["bond_gid_a"][keep], state["bond_gid_b"][keep]
    i = np.array([index[int(g)] for g in ga], dtype=np.int32)
    j = np.array([index[int(g)] for g in gb], dtype=np.int32)
    bonds = BondedPairs(i, j, *(np.ascontiguousarray(state[f"bond_{f}"][keep])
                                for f in FIELDS[2:]))
    w = PlanarWalls.create(state["wall_point"], state["wall_normal"], state["wall_velocity"],
                           state["wall_friction"], n) if len(state["wall_friction"]) \
        else PlanarWalls.none(n)
    if w.count:
        w.shear[:] = state["wall_shear"][:, keep]
        w.normal_force[:] = state["wall_normal_force"][:, keep]
    ca = np.array([index[int(g)] for g in state["contact_gid_a"][keep]], dtype=np.int32)
    cb = np.array([index[int(g)] for g in state["contact_gid_b"][keep]], dtype=np.int32)
    history = ContactList(ca, cb, pair_keys(ca, cb, p.gid),
                          np.ascontiguousarray(state["contact_fs"][keep]).reshape(-1, 3))
    model = Model(p, bonds, laws, walls=w, dt=float(state["clock"][1]), domain=domain,
                  history=history)
    model.step_count = int(state["counters"][0])
    model.orientation_step = int(state["counters"][2])
    model.limit_pairs = (int(state["counters"][3]), int(state["counters"][4]))
    limit = float(state["clock"][2])
    model.limit = None if math.isnan(limit) else limit
    model.time = float(state["clock"][0])
    if whole:
        log = BreakLog.empty()
        log.step = list(state["break_step"])
        log.gid_a = list(state["break_gid_a"])
        log.gid_b = list(state["break_gid_b"])
        log.mode = list(state["break_mode"])
        log.position = list(state["break_position"].reshape(-1, 3))
        model.breaks = log
    return model
