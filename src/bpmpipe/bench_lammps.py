"""bpmpipe's benchmark against LAMMPS's BPM package, on the same packing, in one run.

``python -m bpmpipe.bench_lammps [--packing FILE] [--steps 2000] [--repeats 3] [--json]``

The benchmark of :mod:`bpmpipe.bench` (../shared/bench/README.md) is written as a LAMMPS
data file and input script (:func:`write_lammps_case`), and the two codes are timed
alternately, ``--repeats`` times each, each run in a fresh subprocess on one core:
``python -m bpmpipe bench --packing FILE --steps N --json`` and a worker of this module
that drives LAMMPS through its Python module (``lammps`` from PyPI, the optional extra
``bench``).  Without ``--packing`` the seeded packing of :mod:`bpmpipe.bench_packing` is
used, as ``bpmpipe bench`` does.

The LAMMPS set-up (units si; the input is this module's own, written from the LAMMPS
documentation of the commands it uses):

* ``atom_style bpm/sphere``; one atom per sphere with its diameter and density 2650
  kg/m^3 (``read_data``); atom type 1 free, 2 the bottom platen layer, 3 the top one
  (the same layers as :func:`bpmpipe.bench.bench_model`: z - r within R_max of the
  lowest value, z + r within R_max of the highest).
* Bonds: every pair with centre distance < R_A + R_B, found by bpmpipe's own
  :func:`~bpmpipe.dem.neighbour.pairs_within_gap` and listed in the data file's
  ``Bonds`` section (``create_bonds many`` takes one distance for all pairs, not
  R_A + R_B per pair).
* ``bond_style bpm/rotational overlay/pair yes``: bpmpipe's bonded pair is PFC's linear
  parallel bond, a linear contact plus the bond, so the bonded pairs also get the pair
  style's contact (``special_bonds lj/coul 1 1 1``, which overlay/pair requires).
  bpm/rotational's coefficients are per bond type, so each bond gets its own type
  (``--bond-types 0``, the default; ``--bond-types K`` pools them into K types by
  quantiles of R_bar and L, with the mean coefficients of each pool).  With
  R_bar = min(R_A, R_B) (radius multiplier 1), L = R_A + R_B, A = pi R_bar^2,
  I = pi R_bar^4 / 4, J = 2 I, E = 10 GPa, kappa = 2.5, sigma_c = tau_c = 100 MPa:

  - K_r = E A / L (normal, N/m), K_s = K_r / kappa (shear, N/m),
  - K_b = E I / L (bending, N m/rad), K_t = (E / kappa) J / L (twist, N m/rad),
  - F_rc = sigma_c A, F_sc = tau_c A, T_bc = sigma_c I / R_bar, T_tc = tau_c J / R_bar,
  - gamma_n = gamma_s = gamma_r = gamma_t = 0 (no bond damping; bpmpipe has none).

  The stiffnesses are exactly bpmpipe's (Potyondy & Cundall 2004, eq. 5, with k_s J for
  the twist).  The strength differs in form: LAMMPS breaks a bond when
  F_r/F_rc + |F_s|/F_sc + |T_b|/T_bc + |T_t|/T_tc >= 1 (one linear sum, tension only for
  F_r), PFC-style bpmpipe when sigma = F_n/A + |M_b| R_bar/I >= sigma_c or
  tau = |F_s|/A + |M_t| R_bar/J >= tau_c.  bpm/rotational also scales its forces by
  the smoothing factor 1 - B^4 unless ``smooth no``; this script sets ``smooth no``.
  No bond breaks in either code in 2000 steps, so neither difference changes the work.
  LAMMPS measures the shear and the rotations from the bond's reference state (total
  formulation, Wang 2009); bpmpipe takes the normal force from the rest gap too, and
  increments the shear force and the moments (PFC's incremental formulation).
* ``pair_style granular``, ``hooke k_n 0`` with ``tangential linear_history k_t 0 mu``,
  ``damping velocity`` (so zero normal damping): bpmpipe's linear contact, with one
  k_n for every pair (the granular pair's coefficients are per atom-type pair): the
  mean over the bonded pairs of bpmpipe's E* pi min(R_A, R_B)^2 / (R_A + R_B),
  k_t = k_n / kappa, mu = tan 30 deg.  bpmpipe's k_n is per pair.
* Motion: ``fix nve/bpm/sphere`` on the free atoms, ``fix damping/cundall 0.7 0.7``
  on them (bpmpipe's local damping 0.7 on forces and torques), ``fix move linear``
  at +-0.25 m/s on the two platen layers (no integration of their forces, as bpmpipe's
  driven particles).
* dt = 5e-8 s; neighbour skin 0.5 R_min with a rebuild check every step (bpmpipe's
  skin, and both rebuild when a particle has moved half the skin); a fixed box 2 R_max
  larger than the packing on every side (``boundary f f f``); LAMMPS's default atom
  sorting; ``thermo 0``.  10 warm-up steps (``run 10``), then the timed
  ``run N pre no post no`` measured with a wall clock around the call.

Also timed: ``lammps_bonds_only``, the same case with ``overlay/pair no`` (and
``special_bonds lj 0 1 1 coul 1 1 1``): LAMMPS's pair style then skips bonded pairs, so
it does less work than bpmpipe's bonded pair (bond plus contact).  Its speed is close
to the 1.79-1.81 M particle-steps/s of ../shared/bench/README.md.

The same physics: on the seeded packing after 10 + 2000 steps (2026-12-15, bpmpipe at
3c0c525) the axial force on the bottom and top platen layers was -9,688 / +9,689 N in
bpmpipe and -9,652 / +9,648 N in LAMMPS (``in.bench``), the kinetic energy of the free
balls 3.672e-4 and 3.645e-4 J; without the contact on bonded pairs
(``in.bench_bonds_only``) -3,104 / +3,112 N and 2.556e-4 J.

What else differs: LAMMPS integrates with velocity Verlet, bpmpipe with leapfrog
(central differences), one force evaluation per step in both; with ``newton_bond off``
(which bpm/rotational needs when bonds may break) a bond with both atoms on one rank is
computed once, one across two ranks on both.  LAMMPS stores 29,135 bond types' tables
by default; one type (``--bond-types 1``) changed its speed by under 2 % in trials.
"""

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bpmpipe.bench import BENCH, read_packing
from bpmpipe.dem.constants import SKIN_FRACTION
from bpmpipe.dem.neighbour import pairs_within_gap, spatial_order

#: atom types in the data file
FREE, BOTTOM, TOP = 1, 2, 3
#: columns of one bpm/rotational bond coefficient line
COEFF_NAMES = ("Kr", "Ks", "Kt", "Kb", "Fcr", "Fcs", "Tct", "Tcb",
               "gamma_n", "gamma_s", "gamma_r", "gamma_t")


class LammpsUnavailable(RuntimeError):
    """The lammps Python module (or a build with the BPM package) is not installed."""


def _mpi_library():
    """The libmpi.so.12 of the ``mpich`` wheel, which the PyPI ``lammps`` build links
    against, or None."""
    try:
        from importlib import metadata

        files = metadata.files("mpich") or []
    except Exception:
        return None
    for f in files:
        if f.name.startswith("libmpi.so"):
            path = Path(f.locate())
            if path.exists():
                return path
    return None


def import_lammps():
    """The ``lammps`` module, with the mpich wheel's libmpi loaded first (the PyPI build
    needs libmpi.so.12 and finds it through LD_LIBRARY_PATH only, which a running
    process cannot change).  Raises :class:`LammpsUnavailable`."""
    lib = _mpi_library()
    if lib is not None:
        import ctypes

        try:
            ctypes.CDLL(str(lib.parent / "libmpi.so.12"), mode=ctypes.RTLD_GLOBAL)
        except OSError:
            ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
    try:
        import lammps
    except ImportError as exc:
        raise LammpsUnavailable(f"the lammps Python module is not installed ({exc}); "
                                "pip install -e '.[bench]'") from None
    return lammps


def lammps_env():
    """The environment of a LAMMPS subprocess: LD_LIBRARY_PATH with mpich's lib."""
    env = dict(os.environ)
    lib = _mpi_library()
    if lib is not None:
        old = env.get("LD_LIBRARY_PATH", "")
        env["LD_LIBRARY_PATH"] = f"{lib.parent}:{old}" if old else str(lib.parent)
    return env


def bench_case(pos, radius):
    """The benchmark's geometry: the atoms in bpmpipe's spatial order, the bonded pairs
    (a < b indices into that order), the atom types (free, bottom, top)."""
    order = spatial_order(pos, 2.0 * radius.max())
    pos, radius = pos[order], radius[order]
    a, b = pairs_within_gap(pos, radius, 0.0)
    a, b = np.minimum(a, b), np.maximum(a, b)
    low, high = pos[:, 2] - radius, pos[:, 2] + radius
    r_max = float(radius.max())
    types = np.full(len(radius), FREE, dtype=np.int64)
    types[low - low.min() < r_max] = BOTTOM
    types[high.max() - high < r_max] = TOP
    return pos, radius, a, b, types


def bond_coefficients(radius, a, b, modulus=BENCH["modulus"],
                      ratio=BENCH["stiffness_ratio"], strength=BENCH["strength"]):
    """bpm/rotational coefficients of each bond, (m, 12) in :data:`COEFF_NAMES` order
    (the mapping of the module docstring)."""
    rbar = np.minimum(radius[a], radius[b])
    length = radius[a] + radius[b]
    area = math.pi * rbar**2
    inertia = 0.25 * math.pi * rbar**4
    polar = 2.0 * inertia
    kr = modulus * area / length
    coeffs = np.zeros((len(a), 12))
    coeffs[:, 0] = kr
    coeffs[:, 1] = kr / ratio
    coeffs[:, 2] = modulus / ratio * polar / length
    coeffs[:, 3] = modulus * inertia / length
    coeffs[:, 4] = strength * area
    coeffs[:, 5] = strength * area
    coeffs[:, 6] = strength * polar / rbar
    coeffs[:, 7] = strength * inertia / rbar
    return coeffs


def pool_bond_types(radius, a, b, coeffs, count):
    """Bond types: ``count`` 0 gives every bond its own type; else at most ``count``
    types from quantile bins of R_bar and L (sqrt(count) of each), each type with the
    mean coefficients of its bonds.  Returns (type of each bond 1..T, (T, 12))."""
    m = len(a)
    if count <= 0 or count >= m:
        return np.arange(1, m + 1), coeffs
    side = max(1, int(math.isqrt(count)))
    rbar = np.minimum(radius[a], radius[b])
    length = radius[a] + radius[b]

    def bins(x):
        edges = np.quantile(x, np.linspace(0.0, 1.0, side + 1)[1:-1])
        return np.searchsorted(edges, x, side="right")

    key = bins(rbar) * side + bins(length)
    used, bond_type = np.unique(key, return_inverse=True)
    table = np.zeros((len(used), 12))
    np.add.at(table, bond_type, coeffs)
    table /= np.bincount(bond_type, minlength=len(used))[:, None]
    return bond_type + 1, table


def contact_stiffness(radius, a, b, modulus=BENCH["modulus"]):
    """bpmpipe's linear-contact k_n = E* pi min(R)^2 / (R_A + R_B), averaged over the
    bonded pairs (LAMMPS's granular k_n is one value per type pair)."""
    r = np.minimum(radius[a], radius[b])
    return float(np.mean(modulus * math.pi * r**2 / (radius[a] + radius[b])))


def write_data_file(path, pos, radius, a, b, types, bond_type, bond_types,
                    density=BENCH["density"]):
    """A LAMMPS data file for ``atom_style bpm/sphere`` with the bonds (their
    coefficients: :func:`write_bond_coeffs`)."""
    n, m = len(radius), len(a)
    margin = 2.0 * float(radius.max())
    lo = (pos - radius[:, None]).min(axis=0) - margin
    hi = (pos + radius[:, None]).max(axis=0) + margin
    ids = np.arange(1, n + 1)
    with open(path, "w") as f:
        f.write("LAMMPS data file: bpmpipe benchmark packing (bpmpipe.bench_lammps)\n\n")
        f.write(f"{n} atoms\n3 atom types\n{m} bonds\n{bond_types} bond types\n\n")
        for k, axis in enumerate("xyz"):
            f.write(f"{float(lo[k])!r} {float(hi[k])!r} {axis}lo {axis}hi\n")
        f.write("\nAtoms # bpm/sphere\n\n")
        # bpm/sphere: atom-ID molecule-ID atom-type diameter density x y z
        rows = np.column_stack([ids, np.ones(n), types, 2.0 * radius, np.full(n, density),
                                pos])
        np.savetxt(f, rows, fmt=["%d", "%d", "%d", "%.17g", "%.17g", "%.17g", "%.17g",
                                 "%.17g"])
        f.write("\nBonds\n\n")
        np.savetxt(f, np.column_stack([np.arange(1, m + 1), bond_type, a + 1, b + 1]),
                   fmt="%d")



def write_bond_coeffs(path, table):
    """``bond_coeff`` commands for every bond type (an ``include`` file: bond_style must
    come after the box, which read_data makes, so the data file cannot hold them)."""
    with open(path, "w") as f:
        np.savetxt(f, np.column_stack([np.arange(1, len(table) + 1), table]),
                   fmt=["bond_coeff %d"] + ["%.10g"] * 12)


def input_script(data_file, coeff_file, radius, kn, overlay=True):
    """The LAMMPS commands of the benchmark up to (not including) the runs.  ``overlay``
    False: no pair contact on bonded pairs (the bonds alone)."""
    b = BENCH
    skin = SKIN_FRACTION * float(radius.min())
    kt = kn / b["stiffness_ratio"]
    mu = math.tan(math.radians(b["friction_angle_deg"]))
    v = b["platen_speed"]
    return "\n".join([
        "# bpmpipe benchmark in LAMMPS's BPM package (written by bpmpipe.bench_lammps)",
        "units si",
        "dimension 3",
        "boundary f f f",
        "atom_style bpm/sphere",
        "newton on off",
        "comm_modify vel yes cutoff " + repr(3.0 * float(radius.max()) + skin),
        f"read_data {data_file}",
        f"bond_style bpm/rotational overlay/pair {'yes' if overlay else 'no'} smooth no",
        f"include {coeff_file}",
        "special_bonds " + ("lj/coul 1 1 1" if overlay else "lj 0 1 1 coul 1 1 1"),
        "pair_style granular",
        f"pair_coeff * * hooke {kn!r} 0.0 tangential linear_history {kt!r} 0.0 {mu!r} "
        "damping velocity",
        f"neighbor {skin!r} bin",
        "neigh_modify every 1 delay 0 check yes",
        f"timestep {b['dt']!r}",
        f"group free type {FREE}",
        f"group bottom type {BOTTOM}",
        f"group top type {TOP}",
        f"velocity bottom set 0.0 0.0 {v!r}",
        f"velocity top set 0.0 0.0 {-v!r}",
        "fix integrate free nve/bpm/sphere",
        f"fix damp free damping/cundall {b['damping']!r} {b['damping']!r}",
        f"fix bottom bottom move linear 0.0 0.0 {v!r}",
        f"fix top top move linear 0.0 0.0 {-v!r}",
        "compute nbond all nbond/atom",
        "compute bonds all reduce sum c_nbond",
        "thermo 0",
        "",
    ])


def write_lammps_case(packing, folder, bond_types=0):
    """Write ``bench.data``, ``bond_coeffs.in``, ``in.bench`` (bonded pairs with their
    contact, as bpmpipe) and ``in.bench_bonds_only`` (``overlay/pair no``) for
    ``packing`` into ``folder``.  Returns a dict: paths, atoms, bonds, bond types,
    platen atoms, k_n."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    pos, radius = read_packing(packing)
    pos, radius, a, b, types = bench_case(pos, radius)
    coeffs = bond_coefficients(radius, a, b)
    bond_type, table = pool_bond_types(radius, a, b, coeffs, bond_types)
    kn = contact_stiffness(radius, a, b)
    data = folder / "bench.data"
    write_data_file(data, pos, radius, a, b, types, bond_type, len(table))
    coeff = folder / "bond_coeffs.in"
    write_bond_coeffs(coeff, table)
    script = folder / "in.bench"
    script.write_text(input_script(data.name, coeff.name, radius, kn))
    bonds_only = folder / "in.bench_bonds_only"
    bonds_only.write_text(input_script(data.name, coeff.name, radius, kn, overlay=False))
    return {"data": str(data), "input": str(script), "input_bonds_only": str(bonds_only),
            "atoms": len(radius), "bonds": len(a),
            "bond_types": len(table), "bottom": int(np.count_nonzero(types == BOTTOM)),
            "top": int(np.count_nonzero(types == TOP)), "contact_kn": kn}


def run_lammps(script, steps, warmup=BENCH["warmup_steps"]):
    """Run ``script`` in this process through the lammps module: ``warmup`` steps, then
    ``steps`` timed ones.  Returns the figures (rank 0's clock): ``bonds`` as read,
    ``bonds_broken`` by the end (after the warm-up: ``bonds_broken_warmup``)."""
    lammps = import_lammps()
    script = Path(script)
    cwd = os.getcwd()
    os.chdir(script.parent)
    try:
        lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        if "BPM" not in lmp.installed_packages:
            raise LammpsUnavailable("this LAMMPS build has no BPM package")
        lmp.file(script.name)
        n = int(lmp.get_natoms())
        bonds_read = int(lmp.extract_global("nbonds"))
        lmp.command(f"run {warmup}")
        bonds_start = float(lmp.extract_compute("bonds", 0, 0)) / 2.0
        start = time.perf_counter()
        lmp.command(f"run {steps} pre no post no")
        wall = time.perf_counter() - start
        lmp.command("run 0 post no")  # refresh the computes at the final state
        bonds_end = float(lmp.extract_compute("bonds", 0, 0)) / 2.0
        ranks = int(lmp.extract_setting("world_size"))
        rank = int(lmp.extract_setting("world_rank"))
        version = lmp.version()
        lmp.close()
    finally:
        os.chdir(cwd)
    return {"code": "lammps", "version": version, "rank": rank, "ranks": ranks,
            "particles": n, "bonds": bonds_read,
            "bonds_broken_warmup": int(round(bonds_read - bonds_start)),
            "bonds_broken": int(round(bonds_read - bonds_end)), "steps": steps,
            "wall_s": wall, "particle_steps_per_s": n * steps / wall}


def _mpiexec():
    exe = Path(sys.executable).parent / "mpiexec"
    return str(exe) if exe.exists() else "mpiexec"


def _last_json(text):
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            return json.loads(line)
    raise RuntimeError(f"no JSON line in the output:\n{text[-2000:]}")


def _run(cmd, env=None):
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n"
                           f"{proc.stderr[-3000:]}{proc.stdout[-2000:]}")
    return _last_json(proc.stdout)


def time_bpmpipe(packing, steps, ranks=1):
    cmd = [sys.executable, "-m", "bpmpipe", "bench", "--packing", str(packing),
           "--steps", str(steps), "--json"]
    if ranks > 1:
        cmd = [_mpiexec(), "-n", str(ranks)] + cmd
    return _run(cmd)


def time_lammps(script, steps, ranks=1):
    cmd = [sys.executable, "-m", "bpmpipe.bench_lammps", "--worker", str(script),
           "--steps", str(steps)]
    if ranks > 1:
        cmd = [_mpiexec(), "-n", str(ranks)] + cmd
    return _run(cmd, env=lammps_env())


def _spread(values):
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "runs": values}


#: the codes timed: bpmpipe, LAMMPS with the contact on bonded pairs (the same physics
#: as bpmpipe's linear parallel bond), LAMMPS with the bonds alone (overlay/pair no)
CODES = ("bpmpipe", "lammps", "lammps_bonds_only")


def compare(packing, steps, repeats, ranks=(1,), bond_types=0, folder=None,
            codes=CODES, progress=None):
    """Time the ``codes`` alternately (one run of each in turn), ``repeats`` times each
    for each rank count.  Returns the summary dict."""
    say = progress or (lambda text: None)
    with tempfile.TemporaryDirectory(prefix="bench_lammps_") as tmp:
        case = write_lammps_case(packing, folder or tmp, bond_types)
        say(f"LAMMPS case: {case['atoms']} atoms, {case['bonds']} bonds, "
            f"{case['bond_types']} bond types, platens {case['bottom']} + {case['top']}")
        inputs = {"lammps": case["input"], "lammps_bonds_only": case["input_bonds_only"]}
        results = {"packing": str(packing), "steps": steps, "repeats": repeats,
                   "lammps_case": {k: v for k, v in case.items()
                                   if not k.startswith(("data", "input"))},
                   "load_average_start": list(os.getloadavg()), "by_ranks": {}}
        for nr in ranks:
            runs = {code: [] for code in codes}
            for r in range(repeats):
                for code in codes:
                    fig = (time_bpmpipe(packing, steps, nr) if code == "bpmpipe"
                           else time_lammps(inputs[code], steps, nr))
                    runs[code].append(fig)
                    say(f"{nr} rank(s), run {r + 1}/{repeats}, {code}: "
                        f"{fig['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s, "
                        f"{fig['bonds']} bonds, {fig.get('bonds_broken', 0)} broken, "
                        f"load {os.getloadavg()[0]:.2f}")
            speed = {code: _spread([f["particle_steps_per_s"] for f in figs])
                     for code, figs in runs.items()}
            entry = {
                "particle_steps_per_s": speed,
                "bonds": {code: figs[0]["bonds"] for code, figs in runs.items()},
                "bonds_broken": {code: max(f.get("bonds_broken", 0) for f in figs)
                                 for code, figs in runs.items()},
            }
            if "bpmpipe" in speed:
                for code in codes:
                    if code != "bpmpipe":
                        entry[f"ratio_bpmpipe_to_{code}"] = (speed["bpmpipe"]["median"]
                                                             / speed[code]["median"])
            lammps_runs = [figs for code, figs in runs.items() if code != "bpmpipe"]
            if lammps_runs:
                entry["lammps_version"] = lammps_runs[0][0].get("version")
            results["by_ranks"][str(nr)] = entry
        results["load_average_end"] = list(os.getloadavg())
    return results


def _print_summary(res):
    print(f"packing {res['packing']}: {res['steps']} timed steps, {res['repeats']} "
          f"alternating runs each; load average {res['load_average_start'][0]:.2f} at "
          f"start, {res['load_average_end'][0]:.2f} at end")
    for nr, fig in res["by_ranks"].items():
        print(f"{nr} rank(s):")
        for code, s in fig["particle_steps_per_s"].items():
            print(f"  {code:>17}: median {s['median'] / 1e6:.3f} M particle-steps/s "
                  f"(min {s['min'] / 1e6:.3f}, max {s['max'] / 1e6:.3f}); "
                  f"{fig['bonds'][code]} bonds, {fig['bonds_broken'][code]} broken")
        for key, value in fig.items():
            if key.startswith("ratio_"):
                print(f"  {key.replace('_', ' ')}: {value:.2f}")


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m bpmpipe.bench_lammps",
        description="Time bpmpipe's benchmark and the same case in LAMMPS's BPM package "
                    "alternately in one run.")
    parser.add_argument("--packing", metavar="FILE", default=None,
                        help="'x y z r' file (default: the seeded packing "
                             "results/bench/packing_10k.txt, made once)")
    parser.add_argument("--steps", type=int, default=2000, help="timed steps (2000)")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each code (3)")
    parser.add_argument("--ranks", type=int, nargs="+", default=[1],
                        help="rank counts to time (default 1; e.g. --ranks 1 2)")
    parser.add_argument("--bond-types", type=int, default=0, metavar="K",
                        help="0: one bond type per bond (exact coefficients, default); "
                             "K: pooled into at most K types")
    parser.add_argument("--codes", nargs="+", choices=CODES, default=list(CODES),
                        help="what to time (default all three)")
    parser.add_argument("--keep", metavar="DIR", default=None,
                        help="write the LAMMPS data file and input here (kept)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--worker", metavar="INPUT", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        parser.error("--steps and --repeats must be >= 1")
    if args.worker:
        fig = run_lammps(args.worker, args.steps)
        if fig["rank"] == 0:
            print(json.dumps(fig), flush=True)
        return 0
    try:
        import_lammps()
    except LammpsUnavailable as exc:
        print(f"bench_lammps: {exc}", file=sys.stderr)
        return 2
    packing = args.packing
    if packing is None:
        from bpmpipe.bench_packing import cached_packing

        packing = cached_packing(progress=lambda t: print(t, file=sys.stderr, flush=True))
    res = compare(packing, args.steps, args.repeats, args.ranks, args.bond_types,
                  args.keep, args.codes, progress=lambda t: print(t, file=sys.stderr, flush=True))
    if args.json:
        print(json.dumps(res))
    else:
        _print_summary(res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
