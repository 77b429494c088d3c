"""Outcome recording of one run: done, failed as a simulation, did not finish, interrupted."""

import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from bpmpipe.campaign.layout import failure_record
from bpmpipe.campaign.simulate import read_error, run_test, set_arguments, virtual_test_command
from bpmpipe.data.runfile import read_run, run_parameters
from bpmpipe.errors import InputError
from bpmpipe.params import resolve


@pytest.fixture
def params():
    return resolve([("bond.cohesion", 1.5e8), ("specimen.seed", 4)])


def fake(script):
    """A command that runs ``script`` in Python in place of ``bpmpipe ucs``."""
    return [sys.executable, "-c", textwrap.dedent(script)]


def run(command, out, params):
    return run_test(command, out=out, failure_record=failure_record(out), params=params,
                    seed=4, ranks=1, label="f01")


def test_done_removes_an_old_failure_record(tmp_path, params):
    out = tmp_path / "runs" / "f01.nc"
    out.parent.mkdir()
    record = tmp_path / "runs" / "f01.failed.json"
    record.write_text("{}")
    code = run(fake(f"open({str(out)!r}, 'w').write('x'); print('{{}}')"), out, params)
    assert code == 0
    assert not record.exists()


def test_simulation_failure_is_recorded_as_a_failed_run(tmp_path, params):
    out = tmp_path / "f01.nc"
    command = fake("""
        import sys
        print("ucs: step 100", file=sys.stderr)
        print("bpmpipe ucs: simulation failed: NaN in velocities at step 812", file=sys.stderr)
        sys.exit(3)
    """)
    assert run(command, out, params) == 0
    ds = read_run(out)
    assert ds.attrs["status"] == "failed"
    assert ds.attrs["exit_code"] == 3
    assert ds.attrs["failure_message"].endswith("NaN in velocities at step 812")
    assert run_parameters(ds) == params
    assert ds.attrs["seed"] == 4
    assert not (tmp_path / "f01.failed.json").exists()


def test_other_failure_leaves_a_record_and_no_run_file(tmp_path, params):
    out = tmp_path / "f01.nc"
    command = fake("import sys; print('Traceback ...', file=sys.stderr); "
                   "print('TypeError: bad', file=sys.stderr); sys.exit(1)")
    assert run(command, out, params) == 1
    assert run(command, out, params) == 1
    assert not out.exists()
    record = read_error(failure_record(out))
    assert record["exit_code"] == 1
    assert record["message"] == "TypeError: bad"
    assert record["attempts"] == 2
    assert record["stderr_tail"][-1] == "TypeError: bad"


def test_killed_test_is_recorded_with_128_plus_signal(tmp_path, params):
    out = tmp_path / "f01.nc"
    command = fake("import os, signal; os.kill(os.getpid(), signal.SIGKILL)")
    assert run(command, out, params) == 128 + signal.SIGKILL
    assert read_error(failure_record(out))["exit_code"] == 128 + signal.SIGKILL


def test_exit_zero_without_run_file_is_an_error(tmp_path, params):
    out = tmp_path / "f01.nc"
    assert run(fake("pass"), out, params) == 1
    assert "wrote no run file" in read_error(failure_record(out))["message"]


def test_interrupted_run_records_nothing(tmp_path):
    out = tmp_path / "f01.nc"
    child = "import time; time.sleep(60)"
    wrapper = textwrap.dedent(f"""
        import sys
        from bpmpipe.campaign.simulate import run_test
        from bpmpipe.params import resolve
        code = run_test([sys.executable, "-c", {child!r}], out={str(out)!r},
                        failure_record={str(out.with_suffix(".failed.json"))!r},
                        params=resolve(), seed=1, ranks=1, label="f01")
        sys.exit(code)
    """)
    process = subprocess.Popen([sys.executable, "-c", wrapper], stderr=subprocess.PIPE,
                               text=True)
    # signal once the wrapper has started its test (its handlers are installed right after
    # the child starts): a fixed sleep raced with a slow import on a loaded machine
    children = Path(f"/proc/{process.pid}/task/{process.pid}/children")
    deadline = time.monotonic() + 120
    while not children.read_text().strip():
        assert process.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(0.5)
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 128 + signal.SIGTERM
    assert "interrupted" in stderr
    assert not out.exists()
    assert not out.with_suffix(".failed.json").exists()


def test_virtual_test_command_uses_the_launcher_only_for_several_ranks(tmp_path):
    settings = {"bond.cohesion": 1.5e8, "specimen.seed": 3}
    serial = virtual_test_command(config="p.yaml", specimen="s.nc", settings=settings, out="r.nc")
    assert serial[1:3] == ["ucs", "--config"]
    assert "--set" in serial and "bond.cohesion=150000000.0" in serial
    parallel = virtual_test_command(config="p.yaml", specimen="s.nc", settings=settings,
                                    out="r.nc", ranks=4, launcher="srun")
    assert parallel[:3] == ["srun", "-n", "4"]
    assert parallel[3:] == serial


def test_virtual_test_command_runs_the_named_test_and_refuses_others():
    brazilian = virtual_test_command(config="p.yaml", specimen="d.nc", settings={},
                                     out="r.nc", test="bts")
    assert brazilian[1:3] == ["bts", "--config"]
    triaxial = virtual_test_command(config="p.yaml", specimen="s.nc", settings={},
                                    out="r.nc", test="triaxial")
    assert triaxial[1:3] == ["triaxial", "--config"]
    with pytest.raises(InputError,
                       match="--test = 'envelope' is not allowed: one of ucs, bts, triaxial"):
        virtual_test_command(config="p.yaml", specimen="s.nc", settings={}, out="r.nc",
                             test="envelope")


def test_set_arguments_are_exact():
    value = 0.1 + 0.2
    arguments = set_arguments({"bond.cohesion": value, "contact.effective_modulus": None})
    assert arguments == ["--set", f"bond.cohesion={value!r}", "--set",
                         "contact.effective_modulus=null"]
    assert float(arguments[1].split("=")[1]) == value


#: a tiny specimen and a quick loading (the CI campaign's settings at resolution 6)
TINY_PHYSICS = {"specimen": {"resolution": 6.0},
                "test": {"strain_per_transit": 1.32e-4, "relax_steps": 500,
                         "confining_stress": 5.0e6}}


@pytest.mark.parametrize(("test", "shape", "response"),
                         [("bts", "disc", "bts_pa"), ("triaxial", "cylinder", "sigma1_peak_pa")])
def test_a_campaign_runs_the_other_tests_on_their_specimens(tmp_path, test, shape, response):
    """`simulate --test` on a real specimen: the run file is of that test, records the
    specimen's shape (the physics file says cylinder: the UCS test's), and measures."""
    import yaml

    config = tmp_path / "physics.yaml"
    config.write_text(yaml.safe_dump(TINY_PHYSICS))
    specimen = tmp_path / f"{shape}.nc"
    bpmpipe = str(Path(sys.executable).parent / "bpmpipe")
    made = subprocess.run([bpmpipe, "genesis", "--config", str(config), "--seed", "2",
                           "--set", f"specimen.shape={shape}", "--out", str(specimen)],
                          capture_output=True, text=True, timeout=300)
    assert made.returncode == 0, made.stderr[-2000:]
    out = tmp_path / "runs" / test / "f01.nc"
    out.parent.mkdir(parents=True)
    done = subprocess.run([sys.executable, "-m", "bpmpipe.campaign", "simulate", "--test", test,
                           "--config", str(config), "--specimen", str(specimen), "--seed", "2",
                           "--set", "bond.cohesion=1.5e8", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    ds = read_run(out)
    assert ds.attrs["test"] == test
    params = run_parameters(ds)
    assert params["specimen.shape"] == shape and params["bond.cohesion"] == 1.5e8
    assert params["specimen.seed"] == 2
    assert float(ds[response]) > 0
    if test == "triaxial":
        assert float(ds["confining_pa"]) == 5.0e6
        assert float(ds[response]) > 5.0e6
