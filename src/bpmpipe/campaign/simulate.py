"""One virtual test of a campaign: ``bpmpipe ucs`` (or ``bts``, ``triaxial``) with its
outcome recorded.

A run ends in one of three ways, and the campaign treats them differently:

``done``
    ``bpmpipe ucs`` exits 0 and has written the run file.
``failed`` (a result)
    ``bpmpipe ucs`` exits with :attr:`SimulationError.exit_code` (3): the model became
    unphysical at this design point.  That is a property of the point, not an accident,
    and rerunning would fail the same way; so a *failure run file* is written at the run's
    output path (netCDF, attributes ``status = "failed"``, ``exit_code``,
    ``failure_message``, the run's parameters and provenance) and the job succeeds.  The
    campaign goes on: collect marks the run failed, the fit leaves it out, the report
    says which run failed and why.
``error`` (an accident)
    Any other exit (bad input, a crash, a signal such as the out-of-memory killer, an MPI
    launcher failure): no run file; ``<run>.failed.json`` next to where it would be
    records the exit code, the message and the tail of stderr, and the job fails.
    Snakemake (``--keep-going``) finishes the other runs; rerunning the same command
    retries this one, and a success removes the record.  ``bpmpipe status`` and
    ``bpmpipe runs`` show the record.

An interrupted run (SIGINT or SIGTERM, e.g. Ctrl-C of the campaign) records nothing: the
signal is passed on to ``bpmpipe ucs``, which writes its file atomically, so an
interrupted run leaves no file and is redone on the next invocation.
"""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
from collections import deque
from datetime import UTC, datetime
from pathlib import Path

import xarray as xr

from bpmpipe.campaign.layout import TEST_RESPONSES
from bpmpipe.data.atomic import atomic_path, write_text_atomic
from bpmpipe.data.netcdf import netcdf_attrs
from bpmpipe.data.provenance import provenance
from bpmpipe.data.runfile import RUN_FORMAT_VERSION, RUN_KIND, parameter_attributes
from bpmpipe.errors import FileInputError, InputError, SimulationError
from bpmpipe.params import load_config_sections, resolve

#: lines of stderr kept in a failure record
STDERR_TAIL_LINES = 20

#: the signals an interrupted run passes on to ``bpmpipe ucs``
FORWARDED_SIGNALS = (signal.SIGINT, signal.SIGTERM)

#: the console script of bpmpipe
EXECUTABLE_NAME = "bpmpipe"


def bpmpipe_executable():
    """Path of the ``bpmpipe`` console script of the running Python environment.

    Fixed for a given environment, so the Snakefile can put it into shell commands
    without making jobs look changed between invocations.
    """
    found = shutil.which(EXECUTABLE_NAME, path=str(Path(sys.executable).parent))
    if found is None:
        raise FileInputError("bpmpipe", Path(sys.executable).parent / EXECUTABLE_NAME,
                             "no bpmpipe console script next to the running Python; "
                             "install bpmpipe into this environment (make setup)")
    return found


def set_arguments(settings):
    """``--set key=value`` arguments of a mapping of parameters (values exact: repr)."""
    arguments = []
    for key, value in settings.items():
        text = "null" if value is None else repr(value) if isinstance(value, float) else value
        arguments += ["--set", f"{key}={text}"]
    return arguments


def virtual_test_command(*, config, specimen, settings, out, ranks=1, launcher="mpiexec",
                         test="ucs"):
    """The command line of one virtual test (``bpmpipe ucs``, ``bts`` or ``triaxial``).

    Parameters
    ----------
    config : str
        Physics configuration file (``config/physics.yaml``).
    specimen : str
        Specimen file.
    settings : Mapping[str, object]
        Per-run parameters (the factors and ``specimen.seed``), dotted names.
    out : str
        Run file to write.
    ranks : int
        MPI ranks; with more than one the command runs under ``launcher -n ranks``.
    launcher : str
        MPI launcher (``mpiexec``, or ``srun`` inside a SLURM allocation).
    test : {"ucs", "bts", "triaxial"}
        The virtual test (its specimen: a cylinder for UCS and triaxial, a disc for BTS;
        the triaxial test's sigma_3 is the config's ``test.confining_stress``).
    """
    if test not in TEST_RESPONSES:  # each the bpmpipe subcommand of the same name
        raise InputError("--test", test, "one of " + ", ".join(TEST_RESPONSES))
    command = [bpmpipe_executable(), test, "--config", str(config), "--specimen",
               str(specimen), *set_arguments(settings), "--out", str(out), "--json"]
    if ranks > 1:
        command = [launcher, "-n", str(ranks), *command]
    return command


def run_parameters_of(config, settings):
    """Every parameter of a run: defaults, the physics file, then the per-run settings."""
    return resolve(overrides=list(settings.items()), base=load_config_sections(config))


def run_test(command, *, out, failure_record, params, seed, ranks, label, test="ucs"):
    """Run one virtual test and record its outcome (see the module docstring).

    Parameters
    ----------
    command : list[str]
        From :func:`virtual_test_command`.
    out : str or Path
        The run file the command writes.
    failure_record : str or Path
        Where an accidental failure is recorded (``<run>.failed.json``).
    params : dict
        Every parameter of the run (for a failure run file).
    seed, ranks : int
        Packing seed and MPI ranks (provenance of a failure run file).
    label : str
        Run id for messages.
    test : str
        The test's name (recorded in a failure run file).

    Returns
    -------
    int
        0 if the run file exists (done, or failed as a result); otherwise the exit code
        of the command (128 + signal number if it was killed or interrupted).
    """
    out, failure_record = Path(out), Path(failure_record)
    tail = deque(maxlen=STDERR_TAIL_LINES)
    received = []
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, bufsize=1)

    def forward(signum, _frame):
        received.append(signum)
        if process.poll() is None:
            process.send_signal(signum)

    previous = {s: signal.signal(s, forward) for s in FORWARDED_SIGNALS}
    pumps = [threading.Thread(target=_pump, args=(process.stdout, sys.stdout, None)),
             threading.Thread(target=_pump, args=(process.stderr, sys.stderr, tail))]
    for pump in pumps:
        pump.start()
    try:
        code = process.wait()
        for pump in pumps:
            pump.join()
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)

    if received:
        print(f"bpmpipe simulate: {label} interrupted by signal {received[0]}; nothing recorded",
              file=sys.stderr)
        return 128 + received[0]
    message = next((line for line in reversed(tail) if line.strip()), "")
    if code == 0 and out.exists():
        failure_record.unlink(missing_ok=True)
        return 0
    if code == SimulationError.exit_code:
        out.unlink(missing_ok=True)
        write_failed_run(out, params=params, seed=seed, ranks=ranks, exit_code=code,
                         message=message or "simulation error (no message)", test=test)
        failure_record.unlink(missing_ok=True)
        print(f"bpmpipe simulate: {label} failed as a simulation (exit {code}): {message}; "
              f"recorded in {out}", file=sys.stderr)
        return 0
    if code == 0:
        message = f"bpmpipe {test} exited 0 but wrote no run file {out}"
    exit_code = code if code > 0 else 128 - code if code < 0 else 1
    record_error(failure_record, label=label, command=command, exit_code=exit_code,
                 message=message or f"exit code {exit_code}", stderr_tail=list(tail))
    print(f"bpmpipe simulate: {label} did not finish (exit {exit_code}): {message}; "
          f"recorded in {failure_record}; rerun the campaign to retry it", file=sys.stderr)
    return exit_code


def _pump(stream, sink, tail):
    """Copy a child's output line by line to ``sink``, keeping a tail if asked."""
    for line in stream:
        sink.write(line)
        sink.flush()
        if tail is not None:
            tail.append(line.rstrip("\n"))
    stream.close()


def write_failed_run(path, *, params, seed, ranks, exit_code, message, test="ucs"):
    """Write a failure run file: a run file with no data, saying why the run failed.

    It carries the attributes of a run file that identify the run (``parameters_json``,
    every parameter, provenance), so :func:`bpmpipe.data.runfile.read_run` reads it,
    plus ``status = "failed"``, ``exit_code`` and ``failure_message``.
    """
    attrs = {**netcdf_attrs(RUN_KIND, RUN_FORMAT_VERSION),
             "test": test, "status": "failed", "exit_code": int(exit_code),
             "failure_message": message, "parameters_json": json.dumps(params, sort_keys=True)}
    attrs.update(parameter_attributes(params))
    attrs.update(provenance(params, seed=seed, ranks=ranks))
    with atomic_path(path) as tmp:
        xr.Dataset(attrs=attrs).to_netcdf(tmp, engine="netcdf4")


def record_error(path, *, label, command, exit_code, message, stderr_tail):
    """Write (or update) the record of a run whose last attempt did not finish."""
    path = Path(path)
    attempts = 1
    if path.exists():
        try:
            attempts = int(json.loads(path.read_text()).get("attempts", 0)) + 1
        except (ValueError, OSError):
            attempts = 1
    record = {
        "run": label,
        "exit_code": int(exit_code),
        "message": message,
        "attempts": attempts,
        "command": command,
        "stderr_tail": stderr_tail,
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "time_utc": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    write_text_atomic(path, json.dumps(record, indent=2) + "\n")


def read_error(path):
    """The record written by :func:`record_error`, or None if there is none."""
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        return {"message": f"unreadable failure record {path}", "exit_code": None}
