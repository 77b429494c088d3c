"""Progress of a campaign: every run with its status and responses, and what remains.

Status of a run (design or validation):

``done``
    Its run file holds a test.
``failed``
    Its run file records a failed simulation (a result: not retried; see
    :mod:`bpmpipe.campaign.simulate`), or its last attempt did not finish and left a
    ``.failed.json`` record (retried when the campaign is run again; ``retry`` is true).
``remaining``
    Not run yet (or running now).

Everything is read from the files of the campaign folder, so these commands work while
the campaign runs, after an interruption, and on a finished campaign.
"""

import math
from pathlib import Path

import pandas as pd

from bpmpipe.campaign.collect import STATUS_DONE
from bpmpipe.campaign.config import campaign_tests, pool_size
from bpmpipe.campaign.design import factor_names, read_design, validation_seeds
from bpmpipe.campaign.layout import (
    BASE_TEST,
    TEST_RESPONSES,
    CampaignLayout,
    dataset_variable,
    failure_record,
)
from bpmpipe.campaign.optimize import (
    extreme_settings,
    planned_extreme_runs,
    planned_seeds,
    validation_settings,
)
from bpmpipe.campaign.simulate import read_error
from bpmpipe.data.runfile import read_run
from bpmpipe.data.yamlio import load_yaml
from bpmpipe.errors import FileInputError

#: the stages of a campaign and the file that shows each is finished
STAGE_FILES = {
    "design": "design",
    "collect": "dataset",
    "fit": "fit_summary",
    "sensitivity": "sensitivity_summary",
    "optimize": "optimum",
    "validate": "validation",
    "report": "report",
}

#: columns of the run table after the factors
RESPONSE_COLUMNS = {"ucs_mpa": ("ucs_pa", 1e-6), "young_gpa": ("young_pa", 1e-9),
                    "poisson": ("poisson", 1.0), "wall_s": ("wall_s", 1.0)}



def run_table(root):
    """One row per run of a campaign (design runs, validation runs, then the runs at the
    solution family's extremes).

    Parameters
    ----------
    root : str or Path
        The campaign folder, ``results/<campaign>``.

    Returns
    -------
    pandas.DataFrame
        Columns ``run``, ``kind`` (design / validation / extreme), ``point_type``
        (for an extreme run ``extreme-low`` or ``extreme-high``), ``seed``, one
        per factor (natural units), ``status``, ``retry``, ``ucs_mpa``, ``young_gpa``,
        ``poisson``, ``wall_s``, ``reason``.  A campaign with other tests
        (``design.tests``) has a row per design run or validation seed and test, a
        ``test`` column after ``run``, and the column of each test's response
        (``bts_mpa``, ``sigma1_mpa``).

    Raises
    ------
    FileInputError
        If the folder has no design table yet.
    """
    layout = CampaignLayout(root)
    if not Path(layout.root).is_dir():
        raise FileInputError("campaign", root, "no such folder")
    design = read_design(layout.design)
    seeds, pick = validation_plan(layout, design)
    extremes = [(end, seed, extreme_settings(layout.optimum, end),
                 _outcome(layout.extreme_run(end, seed),
                          failure_record(layout.extreme_run(end, seed))))
                for end, seed in _planned_extremes(layout)]

    def design_outcome(run_id, test, columns):
        return _outcome(layout.run(run_id, test), layout.failure(run_id, test), columns)

    def validation_outcome(seed, test, columns):
        return _outcome(layout.validation_run(seed, test),
                        layout.validation_failure(seed, test), columns)

    return tests_frame(design, seeds, pick, recorded_tests(layout), design_outcome,
                       validation_outcome, extremes)


def tests_frame(design, seeds, pick, tests, design_outcome, validation_outcome, extremes=()):
    """:func:`runs_frame` of every test of a campaign: the UCS test's rows, then, with
    other tests, each one's, a ``test`` column after ``run``.

    Parameters
    ----------
    design, seeds, pick, extremes
        As for :func:`runs_frame` (the extremes run the UCS test only).
    tests : Sequence[str]
        The campaign's tests (:func:`recorded_tests`).
    design_outcome, validation_outcome : callable
        ``(run id or seed, test, columns)`` -> the outcome of that run (``columns``: the
        test's response columns besides :data:`RESPONSE_COLUMNS`, None for UCS).
    """
    def frame(test, columns, with_extremes):
        return runs_frame(design, {run_id: design_outcome(run_id, test, columns)
                                   for run_id in design["run_id"]}, seeds, pick,
                          {seed: validation_outcome(seed, test, columns) for seed in seeds},
                          extremes if with_extremes else (), other_columns=columns)

    table = frame(BASE_TEST, None, True)
    other_tests = [test for test in tests if test != BASE_TEST]
    if not other_tests:
        return table
    parts = [table.assign(test=BASE_TEST)]
    parts += [frame(test, other_test_columns(test), False).assign(test=test)
              for test in other_tests]
    table = pd.concat(parts, ignore_index=True)
    order = ["run", "test", *[c for c in table.columns if c not in ("run", "test", "reason")],
             "reason"]
    return table[order]


def other_test_columns(test):
    """The run table's columns of a test's own responses: ``<response>_mpa``."""
    return {f"{response}_mpa": (variable, 1e-6)
            for response, variable in TEST_RESPONSES[test].items()}


def recorded_tests(layout):
    """The tests of the campaign record's ``design.tests`` (the UCS test without a record
    or without the key)."""
    try:
        record = load_yaml(Path(layout.record)) or {}
    except FileNotFoundError:
        record = {}
    return campaign_tests(record.get("design") or {})


def _planned_extremes(layout):
    """(end, seed) of the extreme runs of the optimum's plan (none before it exists)."""
    if not Path(layout.optimum).exists():
        return []
    return planned_extreme_runs(layout.optimum)


def runs_frame(design, design_outcomes, seeds, pick, validation_outcomes, extremes=(),
               other_columns=None):
    """The table of :func:`run_table` from the outcome of each run.

    Parameters
    ----------
    design : pandas.DataFrame
        The design table.
    design_outcomes : Mapping[str, dict]
        Run id -> outcome (:func:`file_outcome` or :func:`dataset_outcome`).
    seeds : Sequence[int]
        Validation seeds.
    pick : Mapping[str, float]
        Factor settings of the validation runs ({} before the optimum exists).
    validation_outcomes : Mapping[int, dict]
        Seed -> outcome.
    extremes : Sequence[tuple]
        (end, seed, factor settings, outcome) of each run at an extreme of the solution
        family.
    other_columns : Mapping[str, tuple], optional
        Response columns of another test (:func:`other_test_columns`).
    """
    factors = factor_names(design)
    rows = []
    for _, row in design.iterrows():
        entry = {"run": row["run_id"], "kind": "design", "point_type": row["point_type"],
                 "seed": int(row["seed"])}
        entry |= {name: float(row[name]) for name in factors}
        entry |= design_outcomes[row["run_id"]]
        rows.append(entry)
    for seed in seeds:
        entry = {"run": f"s{seed}", "kind": "validation", "point_type": "optimum",
                 "seed": seed}
        entry |= pick
        entry |= validation_outcomes[seed]
        rows.append(entry)
    for end, seed, settings, outcome in extremes:
        entry = {"run": f"extreme_{end}_s{seed}", "kind": "extreme",
                 "point_type": f"extreme-{end}", "seed": seed}
        rows.append(entry | settings | outcome)
    columns = ["run", "kind", "point_type", "seed", *factors, "status", "retry",
               *RESPONSE_COLUMNS, *(other_columns or {}), "reason"]
    return pd.DataFrame(rows, columns=columns)


def validation_plan(layout, design):
    """Seeds and factor settings of the validation runs.

    Before the optimum exists: the seeds the campaign record reserves (``[]`` without
    one) and no settings yet.  After it: the seeds of its validation plan at the pick (the
    first n reserved, n by the equivalence test's power), or none if the targets were
    not reachable (then the campaign makes no validation run).
    """
    try:
        record = load_yaml(Path(layout.record))
    except FileNotFoundError:
        return [], {}
    validation = record["validation"]
    seeds = validation_seeds(design, pool_size(validation), validation["first_seed"])
    if not Path(layout.optimum).exists():
        return seeds, {}
    settings = validation_settings(layout.optimum)
    return (planned_seeds(layout.optimum) if settings else []), settings


def _outcome(run_path, failure_path, columns=None):
    """Status, responses and reason of one run from its files (``columns``: response
    columns besides :data:`RESPONSE_COLUMNS`)."""
    if Path(run_path).exists():
        return file_outcome(run_path, columns)
    outcome = _no_outcome(columns)
    error = read_error(failure_path)
    if error is not None:
        outcome["status"] = "failed"
        outcome["retry"] = True
        outcome["reason"] = (f"did not finish (exit {error.get('exit_code')}, attempt "
                             f"{error.get('attempts', 1)}; retried on rerun): "
                             f"{error.get('message', '')}")
    return outcome


def _no_outcome(columns=None):
    outcome = {"status": "remaining", "retry": False, "reason": ""}
    return outcome | {column: math.nan for column in {**RESPONSE_COLUMNS, **(columns or {})}}


def file_outcome(run_path, columns=None):
    """Status, responses and reason of a run from its run file (which must exist);
    ``columns``: response columns besides :data:`RESPONSE_COLUMNS`."""
    outcome = _no_outcome(columns)
    ds = read_run(run_path)
    if ds.attrs.get("status", STATUS_DONE) == STATUS_DONE:
        outcome["status"] = "done"
        for column, (variable, scale) in {**RESPONSE_COLUMNS, **(columns or {})}.items():
            if variable in ds:
                outcome[column] = float(ds[variable]) * scale
    else:
        outcome["status"] = "failed"
        outcome["reason"] = _failure_reason(ds.attrs.get("exit_code"),
                                            ds.attrs.get("failure_message", ""))
    return outcome


def dataset_outcome(run, test=BASE_TEST, columns=None):
    """Status, responses and reason of a design run's ``test`` from its entry in the
    dataset (``columns``: response columns besides :data:`RESPONSE_COLUMNS`)."""
    outcome = _no_outcome(columns)
    if str(run[dataset_variable(test, "status")].item()) == STATUS_DONE:
        outcome["status"] = "done"
        for column, (variable, scale) in {**RESPONSE_COLUMNS, **(columns or {})}.items():
            if dataset_variable(test, variable) in run:
                outcome[column] = float(run[dataset_variable(test, variable)]) * scale
    else:
        outcome["status"] = "failed"
        outcome["reason"] = _failure_reason(
            int(run[dataset_variable(test, "exit_code")].item()),
            str(run[dataset_variable(test, "failure_message")].item()))
    return outcome


def _failure_reason(exit_code, message):
    return f"simulation failed (exit {exit_code}): {message}"


def campaign_status(root):
    """How much of a campaign is done.

    Returns
    -------
    dict
        ``campaign`` (folder), ``runs`` (per kind: ``total``, ``done``, ``failed``,
        ``remaining``, ``retry``), ``failed`` (run id -> reason), ``stages`` (stage ->
        finished or not), ``complete`` (the report exists and every run is done or
        failed as a result).
    """
    layout = CampaignLayout(root)
    table = run_table(root)
    runs = {}
    for kind in ("design", "validation", "extreme"):
        part = table[table["kind"] == kind]
        runs[kind] = {
            "total": len(part),
            "done": int((part["status"] == "done").sum()),
            "failed": int((part["status"] == "failed").sum()),
            "remaining": int((part["status"] == "remaining").sum()),
            "retry": int(part["retry"].sum()),
        }
    failed = {_run_label(row): row["reason"] for _, row in table.iterrows()
              if row["status"] == "failed"}
    stages = {stage: Path(getattr(layout, attribute)).exists()
              for stage, attribute in STAGE_FILES.items()}
    complete = stages["report"] and not any(v["remaining"] or v["retry"] for v in runs.values())
    return {"campaign": str(layout.root), "runs": runs, "failed": failed, "stages": stages,
            "complete": complete}


def _run_label(row):
    """A run of the run table by name: its id, with its test unless the UCS test."""
    test = row.get("test", BASE_TEST)
    return row["run"] if test == BASE_TEST else f"{row['run']}-{test}"


def format_status(status):
    """Plain-text rendering of :func:`campaign_status`."""
    lines = [f"campaign {status['campaign']}: "
             + ("complete" if status["complete"] else "not complete")]
    for kind, counts in status["runs"].items():
        lines.append(f"  {kind} runs: {counts['total']} total, {counts['done']} done, "
                     f"{counts['failed']} failed ({counts['retry']} to retry), "
                     f"{counts['remaining']} remaining")
    for run, reason in status["failed"].items():
        lines.append(f"    {run}: {reason}")
    lines.append("  stages: " + ", ".join(
        f"{stage} {'done' if finished else 'to do'}" for stage, finished in
        status["stages"].items()))
    return "\n".join(lines)


def format_run_table(table):
    """Plain-text rendering of :func:`run_table` (factors shown by their last name part)."""
    shown = table.rename(columns={c: c.split(".")[-1] for c in table.columns if "." in c})
    return shown.to_string(index=False, na_rep="-", float_format=lambda v: f"{v:.4g}")
