"""The loading stage of every virtual test, and its restart files.

Each virtual test (UCS, Brazilian, triaxial) describes its loading stage as a
*loading* object and :func:`run_loading` drives it: step the model by
``test.sample_every``, take one row of the curves, let the observer see the model, ask
the test's stop rule (:mod:`bpmpipe.lab.stopping`), print a status line every
``test.progress_every`` steps and write a restart file every ``test.restart_every``
loading steps.  A loading object has:

``test``
    the test's name (``"ucs"``, ``"bts"``, ``"triaxial"``), written into restart files;
``columns``
    the names of a row's values;
``stop_rule``
    the stop rule's class (``from_params(params, broken_before)``,
    ``update(load, strain, broken)``);
``sample(model)``
    one row (a tuple) at the model's current state;
``watched(row)``
    the (load, strain, broken bonds) of a row that the stop rule follows;
``status(row, watch)``
    the progress line of a row;
``state()``
    its own variables for a restart file: a dict of floats and arrays; the test
    rebuilds the object from it (and re-adds its boundaries to the model) on resume.

Restart files are netCDF, written atomically by rank 0 right after a forced rebuild, so
a run resumed from one on any number of ranks continues exactly as the uninterrupted run
does.  They hold the model's state by global id (:mod:`bpmpipe.dem.checkpoint`), the
loading's rows, stop rule and own state, the specimen and every parameter.
"""

import json
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from bpmpipe.data.atomic import atomic_path
from bpmpipe.data.jsonable import plain
from bpmpipe.data.netcdf import check_format, load_netcdf, netcdf_attrs
from bpmpipe.dem.checkpoint import gather_state, model_from_state
from bpmpipe.dem.model import Laws, Model
from bpmpipe.errors import FileInputError
from bpmpipe.lab.stopping import STOP_RULES
from bpmpipe.specimen.genesis import Specimen

#: what a restart file says it is, and the layout version this code writes and reads
#: (2: the bonded pairs' flat-joint element states and slips)
RESTART_KIND = "bpmpipe restart"
RESTART_VERSION = 2
#: parameters that may differ between the interrupted and the resumed run (reporting
#: and when to stop: a run stopped early by test.max_strain can be resumed further)
MAY_CHANGE = ("test.progress_every", "test.restart_every", "test.max_strain",
              "test.stop_fraction", "test.post_peak_strain")


@dataclass
class Checkpoint:
    """Where and how often a run writes its restart file."""

    path: object
    every: int
    specimen: Specimen
    params: dict

    def due(self, load_steps, sample_every):
        """True on the sample at which another ``every`` loading steps are complete."""
        return bool(self.every) and load_steps % self.every < sample_every


@dataclass
class Progress:
    """Where a loading stage stands: its rows so far, its stop rule (a
    :mod:`~bpmpipe.lab.stopping` rule) and its steps."""

    watch: object
    rows: list = field(default_factory=list)
    load_steps: int = 0


def first_progress(model, loading, params, rows=()):
    """Where a loading stage stands before its first step: no steps, the given rows (a
    row taken at the start, or none), and its stop rule, which takes the bonds broken
    so far as broken before the loading (:mod:`bpmpipe.lab.stopping`).  Collective: every
    rank calls it."""
    broken = sum(model.break_counts())
    return Progress(loading.stop_rule.from_params(params, broken), list(rows))


@dataclass
class Restart:
    """A restart file, read: what a test needs to resume its loading stage."""

    test: str
    model: Model
    progress: Progress
    loading_state: dict
    specimen: Specimen
    params: dict


def run_loading(model, loading, params, progress=None, observer=None, checkpoint=None,
                state=None):
    """Drive a loading stage until its stop rule says so.

    Parameters
    ----------
    model : Model
    loading : object
        The test's loading (see the module docstring).
    params : dict
        Resolved parameters (``test.sample_every``, ``test.progress_every`` and the stop
        rule's ``test.stop_fraction``, ``test.max_strain``, ``test.post_peak_strain``).
    progress : callable, optional
        Receives a status line every ``test.progress_every`` steps.
    observer : callable, optional
        Called as ``observer(model)`` on every rank after every sample.
    checkpoint : Checkpoint, optional
        Write a restart file every ``checkpoint.every`` loading steps.
    state : Progress, optional
        Where the loading stands: a restart's rows, stop rule and steps, or a row taken
        before the first step.  Default: nothing yet.

    Returns
    -------
    list of tuple
        The rows of the whole loading stage.
    """
    if state is None:
        state = first_progress(model, loading, params)
    every = params["test.sample_every"]
    report_every = params["test.progress_every"]
    while True:
        model.step(every)
        state.load_steps += every
        row = loading.sample(model)
        state.rows.append(row)
        if observer is not None:
            observer(model)
        stop = state.watch.update(*loading.watched(row))
        if progress and report_every and state.load_steps % report_every < every:
            progress(loading.status(row, state.watch))
        if stop:
            return state.rows
        if checkpoint is not None and checkpoint.due(state.load_steps, every):
            # a rebuild first, so the resumed run starts from exactly this state
            model.rebuild()
            save_restart(checkpoint, model, loading, state)


def _variables(prefix, arrays):
    out = {}
    for name, value in arrays.items():
        value = np.asarray(value)
        dims = tuple(f"{prefix}{name}_{axis}" for axis in range(value.ndim))
        out[f"{prefix}{name}"] = (dims, value)
    return out


def save_restart(checkpoint, model, loading, state):
    """Write a restart file (collective: every rank calls it, rank 0 writes)."""
    arrays = gather_state(model)
    if model.domain.rank != 0:
        return
    own = loading.state()
    own_arrays = {k: v for k, v in own.items() if isinstance(v, np.ndarray)}
    own_scalars = {k: float(v) for k, v in own.items() if k not in own_arrays}
    specimen = checkpoint.specimen
    rows = np.asarray(state.rows, float).reshape(-1, len(loading.columns))
    spec = {"position": specimen.position, "radius": specimen.radius,
            "bond_a": specimen.bond_a, "bond_b": specimen.bond_b}
    ds = xr.Dataset(
        {**_variables("model_", arrays), **_variables("test_", own_arrays),
         **_variables("specimen_", spec), **_variables("loading_", {"rows": rows})},
        attrs={**netcdf_attrs(RESTART_KIND, RESTART_VERSION),
               "test": loading.test,
               "columns": " ".join(loading.columns),
               "progress_json": json.dumps({"load_steps": state.load_steps,
                                            "stop_rule": type(state.watch).__name__,
                                            "peak": state.watch.peak,
                                            "strain_at_peak": state.watch.strain_at_peak,
                                            "broken_before": state.watch.broken_before}),
               "test_scalars_json": json.dumps(own_scalars),
               "parameters_json": json.dumps(checkpoint.params, sort_keys=True),
               "specimen_attrs_json": json.dumps(
                   plain(specimen.attrs, nonfinite_as_none=False))})
    with atomic_path(checkpoint.path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")


def load_restart(path, params, test, domain=None):
    """Read a restart file of the virtual test ``test``.

    ``params`` (the resumed command's own) must agree with the file's except for
    :data:`MAY_CHANGE`.

    Returns
    -------
    Restart

    Raises
    ------
    FileInputError
        Missing, truncated or corrupt file, a restart of another test or of a newer
        layout, or parameters that differ from the file's.
    """
    ds = load_netcdf(path, "restart file")
    if "kind" not in ds.attrs:
        raise FileInputError("restart file", path, "not a bpmpipe restart file")
    check_format(ds, path, "restart file", RESTART_KIND, RESTART_VERSION)
    if ds.attrs["test"] != test:
        raise FileInputError("restart file", path,
                             f"a restart of the {ds.attrs['test']} test, not of {test}")
    stored = json.loads(ds.attrs["parameters_json"])
    differ = sorted(k for k in stored if k not in MAY_CHANGE and stored[k] != params.get(k))
    if differ:
        key = differ[0]
        raise FileInputError("restart file", path,
                             f"{key} is {stored[key]!r} in the restart file but "
                             f"{params.get(key)!r} here; resume with the same parameters")
    run_params = {**stored, **{k: params[k] for k in MAY_CHANGE}}

    def take(prefix):
        return {name[len(prefix):]: ds[name].values for name in ds.data_vars
                if name.startswith(prefix)}

    model = model_from_state(take("model_"), Laws.from_params(run_params), domain)
    saved = json.loads(ds.attrs["progress_json"])
    watch = STOP_RULES[saved["stop_rule"]].from_params(run_params)
    watch.peak, watch.strain_at_peak = saved["peak"], saved["strain_at_peak"]
    # a file written before the rules counted the breaks of the loading only resumes
    # under the rule it started with: every break counts
    watch.broken_before = int(saved.get("broken_before", 0))
    rows = [tuple(row) for row in take("loading_")["rows"]]
    progress = Progress(watch, rows, int(saved["load_steps"]))
    loading_state = {**json.loads(ds.attrs["test_scalars_json"]), **take("test_")}
    spec = take("specimen_")
    specimen = Specimen(spec["position"], spec["radius"], spec["bond_a"], spec["bond_b"],
                        json.loads(ds.attrs["specimen_attrs_json"]))
    return Restart(test, model, progress, loading_state, specimen, run_params)
