"""The benchmark command's library side (bpmpipe.bench): input errors and a short run."""

import pytest

import bpmpipe.bench_packing as bench_packing
from bpmpipe.bench import read_packing, run_bench
from bpmpipe.bench_packing import BOX, generate_packing, write_packing
from bpmpipe.errors import FileInputError


@pytest.fixture(scope="module")
def small_packing(tmp_path_factory):
    """300 spheres of the benchmark's radius distribution in a smaller box."""
    scale = (300 / 10_000) ** (1.0 / 3.0)
    pos, radius, _ = generate_packing(count=300, box=tuple(scale * b for b in BOX), seed=1)
    path = tmp_path_factory.mktemp("bench") / "packing_300.txt"
    write_packing(path, pos, radius, "x y z r (m)")
    return path


@pytest.mark.parametrize("text, reason", [
    (None, "not found"),
    ("1 2 3\n4 5 6\n", "need at least two rows"),
    ("1 2 3 x\n", "not 'x y z r' columns"),
    ("1 2 3 4\n", "need at least two rows"),
])
def test_read_packing_errors_name_the_parameter_and_file(tmp_path, text, reason):
    path = tmp_path / "p.txt"
    if text is not None:
        path.write_text(text)
    with pytest.raises(FileInputError) as err:
        read_packing(path)
    assert err.value.parameter == "packing"
    assert str(path) in str(err.value)
    assert reason in str(err.value)
    assert "--" not in str(err.value)


def test_short_bench_run(small_packing):
    figures = run_bench(small_packing, 20)
    assert figures["particles"] == 300
    assert figures["bonds"] > 300
    assert figures["bonds_broken"] == 0
    assert figures["particle_steps_per_s"] > 0.0
    assert figures["packing"] == str(small_packing)


def test_without_a_file_the_generated_packing_is_used(small_packing, monkeypatch):
    monkeypatch.setattr(bench_packing, "cached_packing", lambda: small_packing)
    figures = run_bench(None, 5)
    assert figures["packing"] == str(small_packing)
    assert figures["particles"] == 300
