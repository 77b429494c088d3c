"""Cases run under ``mpiexec`` by the MPI tests (and serially for the reference).

usage: python mpi_case.py CASE SPECIMEN OUT.npz [PXxPYxPZ]
CASE ucs  : the virtual UCS test of the specimen with fast loading
CASE ucs_flat_joint : the UCS case with flat joints on half the bonded pairs (a fifth of
            them slit) and parallel bonds on the rest
CASE ucs_ramped : the UCS case with its platens ramped up from rest over 20 transits
CASE spin : the bonded specimen spun about x fast enough to fling bonds apart, so that
            particles cross the z-slab boundaries many times and bonds spanning a
            boundary break
Rank 0 writes the curves / final state by global id and the break records.
"""

import sys

import numpy as np
from mpi4py import MPI

from bpmpipe import params
from bpmpipe.lab.harness import build_model
from bpmpipe.lab.ucs import run_ucs
from bpmpipe.parallel.domain import MpiDomain
from bpmpipe.specimen.io import load_specimen

FAST = [("test.progress_every", 0), ("test.strain_per_step", 4e-7), ("test.sample_every", 10),
        ("test.relax_steps", 500)]
FLAT_JOINT = [("bond.model", "flat_joint"), ("bond.fj_fraction", 0.5),
              ("bond.fj_slit_fraction", 0.2), ("bond.fj_tensile_strength", 3e7),
              ("bond.fj_radial_elements", 2)]
RAMPED = [("test.ramp_transits", 20.0)]


def main():
    case, specimen_path, out = sys.argv[1:4]
    dims = tuple(int(v) for v in sys.argv[4].split("x")) if len(sys.argv) > 4 else None
    comm = MPI.COMM_WORLD
    domain = MpiDomain(comm, dims) if comm.Get_size() > 1 or dims else None
    specimen = load_specimen(specimen_path)
    # the spin case is undamped: local damping would stop the rotation
    p = params.resolve(FAST + ([("material.damping", 0.0)] if case == "spin" else [])
                       + (FLAT_JOINT if case == "ucs_flat_joint" else [])
                       + (RAMPED if case == "ucs_ramped" else []))
    if case in ("ucs", "ucs_flat_joint", "ucs_ramped"):
        result = run_ucs(specimen, p, domain=domain)
        model = result.model
        data = {f"curve_{k}": v for k, v in result.curves.items()}
        data["ucs"] = result.responses["ucs_pa"]
        data["young"] = result.responses["young_pa"]
    else:
        model = build_model(specimen, p, domain=domain)
        part = model.particles
        centre = specimen.position.mean(axis=0)
        spin = 4000.0  # rad/s about x
        k = model.n_owned
        r = part.pos[:k] - centre
        part.vel[:k, 1] = -spin * r[:, 2]
        part.vel[:k, 2] = spin * r[:, 1]
        part.angvel[:k, 0] = spin
        model.step(6000)
        k = model.n_owned
        gid = model.particles.gid[:k]
        gid = model.domain.gather(gid) if domain else gid
        data = {"gid": gid}
        for name in ("pos", "vel", "angvel"):
            values = getattr(model.particles, name)[:k]
            data[name] = model.domain.gather(values) if domain else values
        order = np.argsort(data["gid"])
        data = {key: value[order] for key, value in data.items()}
        data["rebuilds"] = model.rebuilds
        data["migrations"] = model.domain.sum(model.domain.migrations) if domain else 0
    breaks = model.gathered_breaks()
    data.update({f"break_{k}": v for k, v in breaks.items()})
    if comm.Get_rank() == 0:
        np.savez(out, **data)


if __name__ == "__main__":
    main()
