"""Runs simulated by worker processes (``RunStore.workers``) are the runs one process
makes, file for file, and a batch whose runs are cached starts no process."""

import numpy as np

from bpmpipe.data.runfile import read_run
from bpmpipe.effects.measure import CalibratedModel
from bpmpipe.effects.runs import VirtualTest, measure_setting
from tiny_campaign import write_campaign

TESTS = [VirtualTest("ucs")]
SEEDS = [1, 2]


def test_worker_processes_make_the_runs_one_process_makes(tmp_path):
    model = CalibratedModel.from_campaign(write_campaign(tmp_path / "tiny"))
    serial = model.store(tmp_path / "serial")
    parallel = model.store(tmp_path / "parallel", workers=2)
    one = measure_setting(serial, model.params, (), SEEDS, TESTS)
    two = measure_setting(parallel, model.params, (), SEEDS, TESTS)
    np.testing.assert_array_equal(one.values, two.values)
    assert one.targets == two.targets
    made = sorted(p.relative_to(parallel.root) for p in parallel.simulated)
    assert made == sorted(p.relative_to(serial.root) for p in serial.simulated)
    assert len(made) == len(SEEDS) * len(TESTS)
    for path in made:
        a, b = read_run(serial.root / path), read_run(parallel.root / path)
        assert set(a.data_vars) == set(b.data_vars)
        # every response and curve to the bit; only the wall time is the process's own
        for name in sorted(set(a.data_vars) - {"wall_s"}):
            np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    # everything cached now: a second measurement simulates nothing, in no process
    again = model.store(tmp_path / "parallel", workers=2)
    np.testing.assert_array_equal(measure_setting(again, model.params, (), SEEDS,
                                                  TESTS).values, two.values)
    assert again.simulated == []
