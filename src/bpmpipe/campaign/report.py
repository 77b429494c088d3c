"""The campaign report: one self-contained HTML page (images embedded as base64 PNG).

Contents, in order: summary (targets, pick, validation, fit quality, what governs each
response), design, run status (failed runs and why), stress-strain curves, per response
the fit (statistics, ANOVA, coefficients, predicted vs actual, residuals) and the
sensitivity (Pareto, main effects, interactions, contours), the calibration (pick,
predictions with intervals, family of solutions, or why the targets were not reachable),
the validation, and provenance (configuration, versions, commits, hosts).

The report reads exactly the files :func:`report_inputs` lists (the Snakefile declares
them as the report rule's inputs, and ``bpmpipe report`` refuses any other list): the
outputs of the stages, the validation runs and their specimens.  The run status comes
from the campaign dataset and the validation runs, not from the run files.  The figures
are the stages' own, except the stress-strain plot and the crack patterns drawn here.
"""

import base64
import html
import io
import json
import math
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

import bpmpipe
from bpmpipe.campaign.collect import read_dataset
from bpmpipe.campaign.design import factor_names, read_design
from bpmpipe.campaign.layout import (
    FIT_FIGURES,
    RESPONSES,
    SENSITIVITY_FIGURES,
    CampaignLayout,
)
from bpmpipe.campaign.optimize import RESPONSE_UNITS, read_optimum
from bpmpipe.campaign.tracking import dataset_outcome, file_outcome, runs_frame
from bpmpipe.data.atomic import write_text_atomic
from bpmpipe.data.runfile import read_run
from bpmpipe.errors import InputError
from bpmpipe.params import SPECS
from bpmpipe.specimen.io import load_specimen
from bpmpipe.viz.crack_png import crack_figure

#: colours of the point types in the curve plot
POINT_COLOURS = {"factorial": "tab:blue", "axial": "tab:orange", "centre": "tab:green"}

#: the fit tables shown per response
REPORT_TABLES = ("anova", "coefficients")

#: most members of the family of solutions listed
FAMILY_ROWS = 15

#: captions of the figures, by file-name suffix
FIGURE_TITLES = {
    "predicted_vs_actual": "Predicted vs actual",
    "residuals": "Residual diagnostics (studentized residuals; normal Q-Q)",
    "pareto": "Pareto chart of standardized effects",
    "main_effects": "Main effects (other factors at the centre)",
    "interactions": "Interactions",
    "contour": "Contours over the two strongest factors",
}

STYLE = """
body { font-family: sans-serif; max-width: 1200px; margin: 2em auto; color: #222; }
h1, h2, h3 { color: #234; } h2 { border-bottom: 1px solid #ccc; padding-top: 0.5em; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.85em; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { background: #eef; } td:first-child, th:first-child { text-align: left; }
tr.failed td { background: #fdd; } .bad { color: #a00; font-weight: bold; }
.good { color: #060; font-weight: bold; } img { max-width: 100%; border: 1px solid #eee; }
pre { background: #f6f6f6; padding: 0.5em; overflow-x: auto; font-size: 0.8em; }
.figures { display: flex; flex-wrap: wrap; gap: 1em; } .figures figure { margin: 0; width: 48%; }
figcaption { font-size: 0.85em; color: #555; }
"""


def report_inputs(layout, seeds):
    """Every file the report of ``layout`` reads, by name (the report rule's inputs).

    Parameters
    ----------
    layout : CampaignLayout
    seeds : Sequence[int]
        The validation seeds (none when the targets were not reachable).

    Returns
    -------
    dict
        Name -> path, or list of paths.
    """
    return {
        "record": layout.record,
        "design": layout.design,
        "dataset": layout.dataset,
        "fit": layout.fit_summary,
        "fit_tables": [layout.fit_table(response, table) for response in RESPONSES
                       for table in REPORT_TABLES],
        "fit_figures": [layout.fit_figure(response, figure) for response in RESPONSES
                        for figure in FIT_FIGURES],
        "sensitivity": layout.sensitivity_summary,
        "sensitivity_figures": [layout.sensitivity_figure(response, figure)
                                for response in RESPONSES for figure in SENSITIVITY_FIGURES],
        "optimum": layout.optimum,
        "family": layout.family,
        "validation": layout.validation,
        "validation_runs": [layout.validation_run(seed) for seed in seeds],
        "specimens": [layout.specimen(seed) for seed in seeds],
    }


def report_input_files(layout, seeds):
    """:func:`report_inputs` as one flat list of paths."""
    files = []
    for value in report_inputs(layout, seeds).values():
        files += value if isinstance(value, list) else [value]
    return files


def build_report(layout, seeds):
    """The report of the campaign of ``layout`` as an HTML string.

    Reads the files of :func:`report_inputs` (``seeds``: the validation seeds) only.
    """
    if not isinstance(layout, CampaignLayout):
        layout = CampaignLayout(layout)
    seeds = [int(seed) for seed in seeds]
    design = read_design(layout.design)
    dataset = read_dataset(layout.dataset)
    fit_summary = json.loads(Path(layout.fit_summary).read_text())
    sensitivity = json.loads(Path(layout.sensitivity_summary).read_text())
    optimum = read_optimum(layout.optimum)
    validation = json.loads(Path(layout.validation).read_text())
    if sorted(validation.get("seeds", [])) != sorted(seeds):
        raise InputError("seeds", seeds, f"the seeds of {layout.validation} "
                                         f"({validation.get('seeds', [])})")
    record = Path(layout.record).read_text()
    runs = _run_table(layout, design, dataset, seeds, optimum)
    name = dataset.attrs.get("campaign", layout.root.name)

    body = [f"<h1>Calibration campaign <code>{_e(name)}</code></h1>",
            f"<p>Report made {datetime.now(UTC).isoformat(timespec='seconds')} by bpmpipe "
            f"{_e(bpmpipe.__version__)}; campaign folder <code>{_e(layout.root)}</code>.</p>"]
    body += _summary(optimum, validation, fit_summary, sensitivity)
    body += _design_section(design, dataset)
    body += _runs_section(runs)
    body += ["<h2>Stress-strain curves</h2>",
             _image(_curve_png(dataset, layout, validation), "stress-strain curves"),
             "<p>Axial stress against axial strain of every design run (colour: point "
             "type) and of the validation runs (black). Curves end where each test "
             "stopped.</p>"]
    for response in RESPONSES:
        body += _response_section(response, layout, fit_summary[response],
                                  sensitivity[response])
    body += _calibration_section(optimum, layout)
    body += _validation_section(validation)
    body += _crack_section(validation, layout)
    body += _provenance_section(dataset, record)
    return ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            f"<title>bpmpipe campaign {_e(name)}</title><style>{STYLE}</style></head>"
            "<body>\n" + "\n".join(body) + "\n</body></html>\n")


def write_report(layout, seeds, out):
    """Build the report (:func:`build_report`) and write it to ``out`` atomically."""
    write_text_atomic(out, build_report(layout, seeds))
    return out


def _run_table(layout, design, dataset, seeds, optimum):
    """The run table of ``bpmpipe runs``, from the dataset and the validation runs."""
    design_outcomes = {run_id: dataset_outcome(dataset.sel(run=run_id))
                       for run_id in design["run_id"]}
    pick = (optimum["pick"].get("natural") or {}) if optimum["reachable"] else {}
    validation_outcomes = {seed: file_outcome(layout.validation_run(seed)) for seed in seeds}
    return runs_frame(design, design_outcomes, seeds, pick, validation_outcomes)


def _summary(optimum, validation, fit_summary, sensitivity):
    parts = ["<h2>Summary</h2>"]
    state = "good" if optimum["reachable"] else "bad"
    parts.append(f"<p class='{state}'>{_e(optimum['message'])}</p>")
    if validation.get("validated"):
        rows = []
        for response, entry in validation["responses"].items():
            if entry["target"] is None:
                continue
            ok = entry["within_tolerance"]
            rows.append({
                "response": response,
                "target": _fmt_response(response, entry["target"]),
                "predicted": _fmt_response(response, entry["predicted"]),
                "observed mean": _fmt_response(response, entry["mean"]),
                "error of mean to target": _pct(entry["relative_error"]),
                "tolerance": "-" if entry["tolerance"] is None
                             else f"±{100 * entry['tolerance']:g}%",
                "accepted": "yes" if ok else "NO" if ok is not None else "-",
            })
        parts += ["<h3>Validation at the pick</h3>", _table(pd.DataFrame(rows))]
    else:
        parts.append(f"<p class='bad'>Not validated: {_e(validation.get('reason', ''))}</p>")
    rows = []
    for response, summary in fit_summary.items():
        stats = summary["statistics"]
        rows.append({"response": response, "runs": stats["n_runs"], "terms": stats["n_terms"],
                     "R²": _num(stats["r_squared"]), "adj. R²": _num(stats["adj_r_squared"]),
                     "pred. R²": _num(stats["pred_r_squared"]),
                     "lack-of-fit p": _num(stats["lack_of_fit_p"]),
                     "left out": len(summary["excluded_runs"])})
    parts += ["<h3>Response surfaces</h3>", _table(pd.DataFrame(rows))]
    statements = [entry["seed_paper"]["statement"] for entry in sensitivity.values()
                  if "seed_paper" in entry]
    if statements:
        parts += ["<h3>What governs the responses</h3><ul>"]
        parts += [f"<li>{_e(text)}</li>" for text in statements]
        parts += ["</ul>"]
    return parts


def _design_section(design, dataset):
    factors = factor_names(design)
    levels = json.loads(dataset.attrs["factor_levels_json"])
    rows = [{"factor": name, "unit": SPECS[name].unit if name in SPECS else "",
             "coded -1": levels[name][0], "coded +1": levels[name][1],
             "min run": design[name].min(), "max run": design[name].max()}
            for name in factors]
    counts = design["point_type"].value_counts()
    text = (f"{len(design)} runs: " + ", ".join(f"{counts.get(kind, 0)} {kind}" for kind in
                                                POINT_COLOURS)
            + f"; axial distance alpha = {float(dataset.attrs['alpha']):.4g}; packing seeds "
            + ", ".join(map(str, sorted(set(design['seed'].astype(int))))) + ".")
    return ["<h2>Design</h2>", f"<p>{_e(text)}</p>", _table(pd.DataFrame(rows)),
            "<details><summary>Design table</summary>", _table(design), "</details>"]


def _runs_section(runs):
    counts = runs["status"].value_counts()
    text = ", ".join(f"{counts.get(s, 0)} {s}" for s in ("done", "failed", "remaining"))
    failed = runs[runs["status"] == "failed"]
    parts = ["<h2>Run status</h2>", f"<p>{len(runs)} runs: {_e(text)}.</p>"]
    if len(failed):
        parts += ["<p class='bad'>Failed runs:</p><ul>"]
        parts += [f"<li><b>{_e(row['run'])}</b> ({_e(row['point_type'])}, seed "
                  f"{row['seed']}): {_e(row['reason'])}</li>" for _, row in failed.iterrows()]
        parts += ["</ul>"]
    classes = ["failed" if s == "failed" else "" for s in runs["status"]]
    return parts + [_table(runs.drop(columns=["retry"]), row_classes=classes)]


def _response_section(response, layout, fit_summary, sensitivity):
    parts = [f"<h2>Response: {_e(response)} ({_e(fit_summary['variable'])})</h2>"]
    transform = fit_summary["transform"]
    parts.append(f"<p>Transform: {_e(transform['name'])}"
                 + (f" (lambda {transform['lambda']:.3g})" if transform["lambda"] else "")
                 + f". Terms kept: {_e(', '.join(fit_summary['terms']))}. Eliminated: "
                 + _e(", ".join(fit_summary["eliminated"]) or "none") + ".</p>")
    if fit_summary["excluded_runs"]:
        parts.append("<p class='bad'>Left out of the fit: " + _e("; ".join(
            f"{e['run']} ({e['reason']})" for e in fit_summary["excluded_runs"])) + "</p>")
    stats = pd.DataFrame({"statistic": list(fit_summary["statistics"]),
                          "value": [_num(v) for v in fit_summary["statistics"].values()]})
    anova = pd.read_csv(layout.fit_table(response, "anova"))
    coefficients = pd.read_csv(layout.fit_table(response, "coefficients"))
    parts += ["<h3>Fit statistics</h3>", _table(stats), "<h3>ANOVA (partial sums of squares)</h3>",
              _table(anova), "<h3>Coefficients (coded factors)</h3>", _table(coefficients)]
    ranked = pd.DataFrame(sensitivity["ranked_factors"])
    parts += ["<h3>Factor importance</h3>",
              f"<p>Largest |t| of any term containing the factor; significant at "
              f"{sensitivity['significance']:g} when above {sensitivity['critical_t']:.3g}.</p>",
              _table(ranked)]
    if "seed_paper" in sensitivity:
        state = "good" if sensitivity["seed_paper"]["holds"] else "bad"
        parts.append(f"<p class='{state}'>{_e(sensitivity['seed_paper']['statement'])}</p>")
    figures = [(layout.fit_figure(response, f), f) for f in FIT_FIGURES]
    figures += [(layout.sensitivity_figure(response, f), f) for f in SENSITIVITY_FIGURES]
    parts.append("<div class='figures'>")
    for path, figure in figures:
        parts.append(f"<figure>{_image(Path(path).read_bytes(), figure)}"
                     f"<figcaption>{_e(FIGURE_TITLES[figure])}: {_e(response)}</figcaption>"
                     "</figure>")
    parts.append("</div>")
    return parts


def _calibration_section(optimum, layout):
    parts = ["<h2>Calibration</h2>", f"<p>{_e(optimum['message'])}</p>",
             f"<p>Rule: {_e(optimum['rule'])}; search box: {_e(optimum['search'])} (coded "
             f"+/-{optimum['coded_bound']:g}); tolerance {optimum['tolerance']:g}; prediction "
             f"intervals at {100 * optimum['level']:g}%.</p>"]
    pick = optimum["pick"]
    rows = [{"factor": name, "unit": SPECS[name].unit if name in SPECS else "",
             "coded": pick["coded"][name],
             "natural": (pick["natural"] or {}).get(name, math.nan)} for name in pick["coded"]]
    title = "Pick" if optimum["reachable"] else "Nearest reachable point (not a solution)"
    parts += [f"<h3>{title}</h3>", _table(pd.DataFrame(rows))]
    rows = [{"response": response, "target": _fmt_response(response, p["target"]),
             "predicted": _fmt_response(response, p["mean"]),
             "interval": f"{_fmt_response(response, p['pi_lower'])} .. "
                         f"{_fmt_response(response, p['pi_upper'])}",
             "relative error": _pct(p["relative_error"])}
            for response, p in optimum["predictions"].items()]
    parts += ["<h3>Predictions at that point</h3>", _table(pd.DataFrame(rows))]
    if optimum["widen"]:
        parts += ["<h3>Factor ranges to widen</h3><ul>"]
        parts += [f"<li>{_e(w['advice'])} (config: {_e(w['config_key'])})</li>"
                  for w in optimum["widen"]]
        parts += ["</ul>"]
    if optimum["family"]:
        family = pd.read_csv(layout.family)
        parts += [f"<h3>Family of solutions ({len(family)} distinct, first {FAMILY_ROWS} by "
                  "distance from the centre)</h3>", _table(family.head(FAMILY_ROWS))]
    return parts


def _validation_section(validation):
    parts = ["<h2>Validation</h2>"]
    if not validation.get("validated"):
        return parts + [f"<p class='bad'>No validation runs: {_e(validation.get('reason'))}</p>"]
    parts.append(f"<p>Fresh packing seeds: {', '.join(map(str, validation['seeds']))}.</p>")
    rows = []
    for response, entry in validation["responses"].items():
        row = {"response": response, "target": _fmt_response(response, entry["target"]),
               "predicted": _fmt_response(response, entry["predicted"]),
               "interval": " .. ".join(_fmt_response(response, v) for v in entry["interval"])}
        for seed, value in entry["observed"].items():
            inside = "" if entry["inside_interval"][seed] else " (outside)"
            row[f"seed {seed}"] = _fmt_response(response, value) + inside
        row |= {"mean": _fmt_response(response, entry["mean"]),
                "error to target": _pct(entry["relative_error"]),
                "error to prediction": _pct(entry["relative_error_to_predicted"]),
                "within tolerance": _yes_no(entry["within_tolerance"])}
        if entry.get("mean_interval"):
            row["interval of a mean of fresh seeds"] = " .. ".join(
                _fmt_response(response, v) for v in entry["mean_interval"])
            row["mean in it"] = _yes_no(entry["mean_inside_mean_interval"])
        if entry.get("target_inside_observed_ci") is not None:
            row["target in the seeds' CI"] = _yes_no(entry["target_inside_observed_ci"])
        if entry.get("replicates_for_tolerance"):
            row["seeds the tolerance needs"] = entry["replicates_for_tolerance"]
        rows.append(row)
    parts.append(_table(pd.DataFrame(rows)))
    parts.append("<p>The prediction interval is for one fresh seed from the surface's "
                 "residuals; the interval of a mean of fresh seeds uses the scatter of the "
                 "centre runs (each on its own packing), since the factorial and axial runs "
                 "share one packing. <i>Seeds the tolerance needs</i>: how many fresh seeds "
                 "make that scatter's share of the mean's 95 % interval fit within the "
                 "tolerance; with fewer, a miss of the tolerance can be packing noise, and "
                 "<i>target in the seeds' CI</i> says whether these seeds can tell the "
                 "model's mean from the target at all.</p>")
    if validation["failed_runs"]:
        parts += ["<p class='bad'>Failed validation runs:</p><ul>"]
        parts += [f"<li>seed {f['seed']} (exit {f['exit_code']}): {_e(f['reason'])}</li>"
                  for f in validation["failed_runs"]]
        parts += ["</ul>"]
    return parts


def _crack_section(validation, layout):
    """Crack patterns of the validation runs: the failure the calibrated model gives."""
    parts = []
    for seed in validation.get("seeds", []):
        path = Path(layout.validation_run(seed))
        run = read_run(path)
        if "break_mode" not in run:
            continue
        if not Path(layout.specimen(seed)).exists():
            parts.append(f"<p>Seed {seed}: no crack pattern, its specimen file "
                         f"{_e(layout.specimen(seed))} is gone.</p>")
            continue
        specimen = load_specimen(layout.specimen(seed))
        breaks = {"position": run["break_position"].to_numpy(),
                  "mode": run["break_mode"].to_numpy()}
        figure = crack_figure(breaks, specimen.position, specimen.radius,
                              specimen.attrs["shape"],
                              f"seed {seed}: {len(breaks['mode'])} broken bonds")
        buffer = io.BytesIO()
        figure.savefig(buffer, format="png", dpi=80)
        parts.append(f"<figure>{_image(buffer.getvalue(), f'crack pattern, seed {seed}')}"
                     f"<figcaption>Validation run on seed {seed}</figcaption></figure>")
    if not parts:
        return []
    return ["<h2>Crack patterns at the calibrated parameters</h2>",
            "<p>Broken bonds of each validation run at the place and moment each broke "
            "(red tension, blue shear), over the specimen as packed, seen from two sides; "
            "the load is vertical.</p>", "<div class='figures'>", *parts, "</div>"]


def _provenance_section(dataset, record):
    rows = []
    for name in ("config_hash", "bpmpipe_version", "git_commit", "host", "ranks"):
        values = pd.Series(dataset[name].to_numpy()).astype(str)
        rows.append({"attribute": name, "distinct values": ", ".join(sorted(set(values)))})
    parts = ["<h2>Provenance</h2>", _table(pd.DataFrame(rows))]
    commits = set(dataset["git_commit"].to_numpy().astype(str))
    if len(commits) > 1:
        parts.append(f"<p class='bad'>The design runs were made by {len(commits)} different "
                     "versions of bpmpipe (git commits above): the campaign mixes results of "
                     "different code. Delete results/&lt;campaign&gt;/runs to redo them all "
                     "with one version.</p>")
    if record:
        parts += ["<details><summary>Configuration of the campaign</summary>",
                  f"<pre>{_e(record)}</pre></details>"]
    return parts


def _curve_png(dataset, layout, validation):
    """PNG bytes of every stress-strain curve (design runs on the common grid)."""
    figure = Figure(figsize=(8, 5), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    strain = dataset["strain"].to_numpy()
    labelled = set()
    kinds = dataset["point_type"].to_numpy().astype(str)
    for kind, stress in zip(kinds, dataset["curve_axial_stress"].to_numpy(), strict=True):
        if not np.any(np.isfinite(stress)):
            continue
        axes.plot(1e3 * strain, 1e-6 * stress, color=POINT_COLOURS.get(kind, "grey"),
                  linewidth=0.8, alpha=0.8, label=None if kind in labelled else kind)
        labelled.add(kind)
    for seed in validation.get("seeds", []):
        path = layout.validation_run(seed)
        ds = read_run(path)
        if "curve_axial_stress" not in ds:
            continue
        axes.plot(1e3 * ds["curve_axial_strain"].to_numpy(),
                  1e-6 * ds["curve_axial_stress"].to_numpy(), color="k", linewidth=1.2,
                  label=None if "validation" in labelled else "validation")
        labelled.add("validation")
    axes.set_xlabel("axial strain [10⁻³]")
    axes.set_ylabel("axial stress [MPa]")
    axes.set_title("Virtual UCS tests")
    if labelled:
        axes.legend()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    return buffer.getvalue()


def _image(png, alt):
    encoded = base64.b64encode(png).decode("ascii")
    return f"<img alt='{_e(alt)}' src='data:image/png;base64,{encoded}'>"


def _table(frame, row_classes=None):
    """An HTML table of a data frame, numbers with 4 significant digits, text escaped."""
    head = "".join(f"<th>{_e(c)}</th>" for c in frame.columns)
    rows = []
    for i, (_, row) in enumerate(frame.iterrows()):
        css = f" class='{row_classes[i]}'" if row_classes and row_classes[i] else ""
        cells = "".join(f"<td>{_e(_cell(v))}</td>" for v in row)
        rows.append(f"<tr{css}>{cells}</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>"


def _cell(value):
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, float | np.floating):
        return "-" if not math.isfinite(value) else f"{value:.4g}"
    return "" if value is None else str(value)


def _num(value):
    return "-" if value is None or (isinstance(value, float) and not math.isfinite(value)) \
        else f"{value:.4g}" if isinstance(value, float) else str(value)


def _pct(value):
    return "-" if value is None else f"{100 * value:+.2f}%"


def _yes_no(value):
    return "-" if value is None else "yes" if value else "no"


def _fmt_response(response, value):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    unit, scale = RESPONSE_UNITS.get(response, ("", 1.0))
    return f"{value * scale:.4g}" + (f" {unit}" if unit else "")


def _e(text):
    return html.escape(str(text), quote=True)
