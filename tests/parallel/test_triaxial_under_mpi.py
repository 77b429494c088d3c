"""The triaxial test under MPI: a small cylinder at sigma_3 = 5 MPa on 2 and 3 ranks
equals the serial run bit for bit (every curve, break record and response of the run
file), and so does one stopped serially and resumed on 2 ranks from its restart file;
the exact sum the servos use (``MpiDomain.exact_sum``) is ``math.fsum`` of all ranks'
values."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bpmpipe.data.runfile import read_run

pytestmark = pytest.mark.mpi

BPMPIPE = Path(sys.executable).with_name("bpmpipe")
MPIEXEC = Path(sys.executable).with_name("mpiexec")
#: fast loading and a short relaxation: a few thousand steps, the cylinder still breaks
FAST = ["--set", "test.strain_per_step=1e-6", "--set", "test.sample_every=10",
        "--set", "test.relax_steps=500", "--quiet"]
SIGMA3 = "5e6"


def triaxial(out, *options, ranks=None):
    cmd = [str(BPMPIPE), "triaxial", "--confining", SIGMA3, "--out", str(out), *options,
           *FAST]
    if ranks:
        cmd = [str(MPIEXEC), "-n", str(ranks), *cmd]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return read_run(out)


@pytest.fixture(scope="module")
def serial(specimen_file, tmp_path_factory):
    return triaxial(tmp_path_factory.mktemp("triaxial") / "serial.nc", "--specimen",
                    str(specimen_file))


def assert_same_run(a, b):
    """Every curve, break record and response but the wall time and rank count."""
    names = [v for v in a.data_vars if v not in ("wall_s", "ranks")]
    assert {"curve_confining_stress", "break_gid_a", "sigma1_peak_pa"} <= set(names)
    for name in names:
        np.testing.assert_array_equal(b[name].values, a[name].values, err_msg=name)


@pytest.mark.parametrize("ranks", [2, 3])
def test_triaxial_test_on_n_ranks_equals_serial(specimen_file, serial, tmp_path, ranks):
    parallel = triaxial(tmp_path / "parallel.nc", "--specimen", str(specimen_file),
                        ranks=ranks)
    assert len(serial["break_step"]) > 10, "the cylinder broke"
    assert int(serial["consolidation_steps"]) > 0
    assert_same_run(serial, parallel)
    assert parallel.attrs["ranks"] == ranks and serial.attrs["ranks"] == 1


def test_triaxial_test_resumed_on_two_ranks_equals_the_uninterrupted_run(serial, tmp_path,
                                                                          specimen_file):
    restart = tmp_path / "restart.nc"
    stop = 0.6 * float(serial["curve_axial_strain"].values[-1])
    part = triaxial(tmp_path / "part.nc", "--specimen", str(specimen_file), "--restart",
                    str(restart), "--set", "test.restart_every=1000", "--set",
                    f"test.max_strain={stop}")
    assert len(part["curve_step"]) < len(serial["curve_step"])
    resumed = triaxial(tmp_path / "resumed.nc", "--resume", str(restart), ranks=2)
    assert_same_run(serial, resumed)
    assert resumed.attrs["ranks"] == 2


EXACT_SUM = """
import json, math, sys
import numpy as np
from mpi4py import MPI
from bpmpipe.dem.exact_sum import partials
from bpmpipe.parallel.domain import MpiDomain

comm = MPI.COMM_WORLD
domain = MpiDomain(comm)
rng = np.random.default_rng(7)
values = rng.standard_normal(10_000) * 10.0 ** rng.integers(-20, 20, 10_000)
values = np.concatenate([values, -values[:3000], [1e30, 1.0, -1e30]])
rng.shuffle(values)
# powers of two too far apart to share a float: an expansion as long as the values,
# longer than an exchange slot (the second exchange)
spread = 2.0 ** np.arange(-1000.0, 1000.0, 60.0)
assert len(partials(spread)) == len(spread) > 16
part = comm.Get_rank(), comm.Get_size()
mine = np.array_split(values, part[1])[part[0]]
sums = domain.exact_sum([mine, mine[::-1] * 3.0, mine[:0], mine[:5]])
single = domain.exact_sum(mine)
wide = domain.exact_sum(spread)
expected = [math.fsum(values), math.fsum(values * 3.0), 0.0,
            math.fsum(np.concatenate([p[:5] for p in np.array_split(values, part[1])]))]
ok = sums == expected and single == expected[0] and wide == math.fsum(np.tile(spread, part[1]))
if comm.Get_rank() == 0:
    print(json.dumps({"ok": ok}))
"""


def test_exact_sum_over_ranks_is_fsum_of_all_values():
    done = subprocess.run([str(MPIEXEC), "-n", "3", sys.executable, "-c", EXACT_SUM],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == {"ok": True}
