"""The campaign report: one self-contained HTML page (images embedded as base64 PNG).

Questions first: the top of the page answers what micro-parameters to use (the pick),
how well they reproduce the rock (validation: target against observed mean), how sure
that is (the intervals) and what the model still gets wrong (not yet diagnosed by
bpmpipe: the page says so).  Then the evidence, in order: fit quality and what governs
each response, design, run status (failed runs and why), stress-strain curves, per
response the fit (statistics, ANOVA, coefficients, predicted vs actual, residuals) and
the sensitivity (Pareto, main effects, interactions, contours), the calibration (pick,
predictions with intervals, family of solutions, or why the targets were not reachable),
the validation, the crack patterns and provenance (configuration, versions, commits,
hosts).  Long tables are collapsed (``<details>``), every table scrolls inside its own
box, figures are palette PNG sized for their display (:mod:`bpmpipe.viz.png`).

Every value a person reads is in engineering units (MPa, GPa, degrees, mm; 4
significant digits) through one helper, :func:`fmt` and its table
:data:`DISPLAY_UNITS`; the data files and JSON stay in SI.

The report reads exactly the files :func:`report_inputs` lists (the Snakefile declares
them as the report rule's inputs, and ``bpmpipe report`` refuses any other list): the
outputs of the stages, the validation runs and their specimens.  The run status comes
from the campaign dataset and the validation runs, not from the run files.  The figures
are the stages' own, except the stress-strain plot and the crack patterns drawn here.
"""

import base64
import html
import json
import math
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

import bpmpipe
from bpmpipe.campaign.collect import dataset_tests, read_dataset
from bpmpipe.campaign.design import factor_names, read_design
from bpmpipe.campaign.layout import (
    BASE_TEST,
    FIT_FIGURES,
    RESPONSES,
    SENSITIVITY_FIGURES,
    TEST_RESPONSES,
    CampaignLayout,
    campaign_responses,
)
from bpmpipe.campaign.optimize import read_optimum
from bpmpipe.campaign.tracking import (
    dataset_outcome,
    file_outcome,
    recorded_tests,
    tests_frame,
)
from bpmpipe.data.atomic import write_text_atomic
from bpmpipe.data.runfile import read_run
from bpmpipe.data.yamlio import load_yaml
from bpmpipe.errors import InputError
from bpmpipe.params import SPECS
from bpmpipe.specimen.io import load_specimen
from bpmpipe.viz.crack_png import crack_figure
from bpmpipe.viz.png import compact_png, figure_png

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
body { font-family: sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em;
       color: #222; }
h1, h2, h3 { color: #234; } h2 { border-bottom: 1px solid #ccc; padding-top: 0.5em; }
p, li { overflow-wrap: anywhere; }  /* a long file path must not run off the page */
.scroll { max-width: 100%; overflow-x: auto; margin: 0.5em 0 1em; }
table { border-collapse: collapse; font-size: 0.85em; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { background: #eef; } td:first-child, th:first-child { text-align: left; }
tr.failed td { background: #fdd; } .bad { color: #a00; font-weight: bold; }
.good { color: #060; font-weight: bold; }
img { max-width: 100%; height: auto; border: 1px solid #eee; }
pre { background: #f6f6f6; padding: 0.5em; overflow-x: auto; font-size: 0.8em; }
.figures { display: grid; grid-template-columns: repeat(auto-fill, minmax(420px, 1fr));
           gap: 1em; }
figure { margin: 0; } figcaption { font-size: 0.85em; color: #555; }
figure.wide img { max-width: 800px; width: 100%; }
.figures figure.row { grid-column: 1 / -1; }
#answers { background: #f4f7fb; border: 1px solid #cdd; padding: 0.2em 1em 0.5em; }
#answers h2 { border: none; } #answers h3 { margin: 0.8em 0 0.2em; }
#answers p { margin: 0.2em 0; }
details { margin: 0.5em 0; } summary { cursor: pointer; color: #234; }
.muted { color: #666; }
@media print {
  body { max-width: none; margin: 0; font-size: 10pt; }
  .figures { grid-template-columns: 1fr 1fr; }
  figure, table, #answers { break-inside: avoid; }
  .scroll { overflow: visible; }
  table { font-size: 7pt; max-width: 100%; }
  th, td { padding: 1px 3px; } th { overflow-wrap: anywhere; }
  figure.wide img { max-width: 100%; }
}
"""

#: how a person reads each kind of quantity: display unit and scale from SI (the data
#: files and JSON stay in SI); the one table behind every number of the report
DISPLAY_UNITS = {
    "stress": ("MPa", 1e-6),
    "modulus": ("GPa", 1e-9),
    "angle": ("°", 1.0),
    "length": ("mm", 1e3),
    "ratio": ("", 1.0),
}

#: significant digits of a value in the report
DIGITS = 4

#: the kind of quantity of each response (by response name and dataset variable)
RESPONSE_QUANTITIES = {"ucs": "stress", "young": "modulus", "poisson": "ratio",
                       "ucs_pa": "stress", "young_pa": "modulus", "bts": "stress",
                       "sigma1": "stress",
                       "friction_angle": "angle", "ci_ratio": "ratio"}

#: the kind of quantity of an SI unit of :data:`bpmpipe.params.SPECS`
SI_QUANTITIES = {"Pa": "stress", "deg": "angle", "m": "length", "1": "ratio"}


def quantity(name):
    """The kind of quantity (a key of :data:`DISPLAY_UNITS`) of a response, parameter
    or factor ``name`` (``predicted.<response>`` too), or None when it has none."""
    name = str(name).removeprefix("predicted.")
    if name in RESPONSE_QUANTITIES:
        return RESPONSE_QUANTITIES[name]
    spec = SPECS.get(name)
    if spec is None:
        return None
    kind = SI_QUANTITIES.get(spec.unit)
    return "modulus" if kind == "stress" and "modulus" in name else kind


def unit(name):
    """The display unit of ``name`` ("" for a ratio or an unknown name)."""
    return DISPLAY_UNITS.get(quantity(name), ("", 1.0))[0]


def fmt(name, value, with_unit=True):
    """``value`` (SI) of quantity ``name`` as a person reads it: "137.5 MPa", "30°"."""
    if value is None:
        return "-"
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.number):
        return str(value)
    if not math.isfinite(value):
        return "-"
    shown, scale = DISPLAY_UNITS.get(quantity(name), ("", 1.0))
    text = f"{float(value) * scale:.{DIGITS}g}"
    if not (with_unit and shown):
        return text
    return text + shown if shown == "°" else f"{text} {shown}"


def in_units(frame):
    """A copy of ``frame`` whose columns of known quantities are in display units, the
    unit in the column name ("bond.cohesion [MPa]")."""
    frame = frame.copy()
    for column in frame.columns:
        shown, scale = DISPLAY_UNITS.get(quantity(column), ("", 1.0))
        if shown and pd.api.types.is_numeric_dtype(frame[column]):
            frame[column] = frame[column] * scale
            frame = frame.rename(columns={column: f"{column} [{shown}]"})
    return frame


def report_inputs(layout, seeds, responses=None):
    """Every file the report of ``layout`` reads, by name (the report rule's inputs).

    Parameters
    ----------
    layout : CampaignLayout
    seeds : Sequence[int]
        The validation seeds (none when the targets were not reachable).
    responses : Iterable[str], optional
        The responses the campaign fits (``Campaign.responses``); default the UCS
        test's.

    Returns
    -------
    dict
        Name -> path, or list of paths.
    """
    responses = list(TEST_RESPONSES[BASE_TEST] if responses is None else responses)
    return {
        "record": layout.record,
        "design": layout.design,
        "dataset": layout.dataset,
        "fit": layout.fit_summary,
        "fit_tables": [layout.fit_table(response, table) for response in responses
                       for table in REPORT_TABLES],
        "fit_figures": [layout.fit_figure(response, figure) for response in responses
                        for figure in FIT_FIGURES],
        "sensitivity": layout.sensitivity_summary,
        "sensitivity_figures": [layout.sensitivity_figure(response, figure)
                                for response in responses for figure in SENSITIVITY_FIGURES],
        "optimum": layout.optimum,
        "family": layout.family,
        "validation": layout.validation,
        "validation_runs": [layout.validation_run(seed) for seed in seeds],
        "specimens": [layout.specimen(seed) for seed in seeds],
    }


def recorded_responses(layout):
    """The responses the campaign of ``layout`` fits, from its recorded configuration
    (``config/campaign.yaml``: ``design.tests`` and ``targets``)."""
    record = (load_yaml(Path(layout.record)) if Path(layout.record).exists() else {}) or {}
    return campaign_responses(recorded_tests(layout), record.get("targets") or {})


def report_input_files(layout, seeds, responses=None):
    """:func:`report_inputs` as one flat list of paths."""
    files = []
    for value in report_inputs(layout, seeds, responses).values():
        files += value if isinstance(value, list) else [value]
    return files


#: the sections of the report, in order: id -> what it holds (the ids the browser test
#: looks for; a section without content, e.g. no crack patterns, is left out)
SECTIONS = {
    "answers": "the four questions, answered",
    "fit-quality": "fit quality of each response surface and what governs it",
    "design": "the design",
    "runs": "run status",
    "curves": "stress-strain curves",
    **{f"response-{response}": f"fit and sensitivity of {response}" for response in RESPONSES},
    "calibration": "the pick and its predictions",
    "validation": "the validation runs",
    "cracks": "crack patterns at the calibrated parameters",
    "specimens": "specimen profiles and the resolution the calibration holds at",
    "provenance": "provenance",
}

#: what the last question gets until bpmpipe diagnoses it
GAP_PLACEHOLDER = ("Answered by a separate step, the gap diagnosis: 'make signatures' then "
                   "'make gap' (docs/gap.md) compares the calibrated model with the lab "
                   "data the config names (lab:) on everything but the targets (e.g. the "
                   "ratio of tensile to compressive strength, the curve's shape) and says "
                   "which unmodelled effect best explains a gap; it writes gap/gap.html "
                   "beside this report. Here only the properties with a target (above) "
                   "were checked.")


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
            f"<p class='muted'>Report made {datetime.now(UTC).isoformat(timespec='seconds')} "
            f"by bpmpipe {_e(bpmpipe.__version__)}; campaign folder "
            f"<code>{_e(layout.root)}</code>. Values in MPa, GPa, degrees and mm; the data "
            "files stay in SI.</p>"]
    body += _section("answers", _answers(optimum, validation))
    body.append("<h2>The evidence</h2>")
    body += _section("fit-quality", _fit_quality(fit_summary, sensitivity))
    body += _section("design", _design_section(design, dataset))
    body += _section("runs", _runs_section(runs))
    body += _section("curves", [
        "<h2>Stress-strain curves</h2>",
        "<figure class='wide'>" + _image(_curve_png(dataset, layout, validation),
                                         "stress-strain curves") + "</figure>",
        "<p>Axial stress against axial strain of every design run (colour: point "
        "type) and of the validation runs (black). Curves end where each test "
        "stopped.</p>"])
    for response in (r for r in RESPONSES if r in fit_summary):
        body += _section(f"response-{response}",
                         _response_section(response, layout, fit_summary[response],
                                           sensitivity[response]))
    body += _section("calibration", _calibration_section(optimum, layout))
    body += _section("validation", _validation_section(validation))
    body += _section("cracks", _crack_section(validation, layout))
    body += _section("specimens", _specimen_section(layout, seeds))
    body += _section("provenance", _provenance_section(dataset, record))
    return ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>bpmpipe campaign {_e(name)}</title><style>{STYLE}</style></head>"
            "<body>\n" + "\n".join(body) + "\n</body></html>\n")


def write_report(layout, seeds, out):
    """Build the report (:func:`build_report`) and write it to ``out`` atomically."""
    write_text_atomic(out, build_report(layout, seeds))
    return out


def _section(name, parts):
    if name not in SECTIONS:
        raise KeyError(name)
    return [f"<section id='{name}'>", *parts, "</section>"] if parts else []


def _run_table(layout, design, dataset, seeds, optimum):
    """The run table of ``bpmpipe runs``, from the dataset and the validation runs."""
    pick = (optimum["pick"].get("natural") or {}) if optimum["reachable"] else {}
    return tests_frame(
        design, seeds, pick, dataset_tests(dataset),
        lambda run_id, test, columns: dataset_outcome(dataset.sel(run=run_id), test, columns),
        lambda seed, test, columns: file_outcome(layout.validation_run(seed, test), columns))


def _answers(optimum, validation):
    """The top of the report: the four questions a rock engineer asks, in a few lines."""
    parts = ["<h2>Answers</h2>"]
    pick = optimum["pick"]
    natural = pick.get("natural") or {}
    if optimum["reachable"]:
        parts.append("<h3>What micro-parameters do I use?</h3>")
    else:
        parts += ["<h3>What micro-parameters do I use?</h3>",
                  "<p class='bad'>None yet: the targets are not reachable inside the design "
                  "ranges (see <a href='#calibration'>Calibration</a> for the ranges to "
                  "widen). The nearest reachable point, not a solution:</p>"]
    values = "; ".join(f"<b>{_e(name)}</b> = {_e(fmt(name, natural.get(name)))}"
                       for name in pick["coded"])
    parts.append(f"<p>{values}.</p>")
    if optimum["reachable"] and optimum["family"]:
        parts.append(f"<p class='muted'>One of {len(optimum['family'])} distinct solutions "
                     f"(rule: {_e(optimum['rule'])}); the others are listed under "
                     "<a href='#calibration'>Calibration</a>.</p>")

    parts.append("<h3>How well do they reproduce my rock?</h3>")
    if validation.get("validated"):
        rows = []
        for response, entry in validation["responses"].items():
            if entry["target"] is None:
                continue
            # the goal is shown by the equivalence test where it could be made
            ok = entry["within_tolerance"] if entry.get("equivalent") is None \
                else entry["equivalent"]
            rows.append({
                "property": response,
                "target": fmt(response, entry["target"]),
                f"observed mean ({len(entry['observed'])} fresh seeds)":
                    fmt(response, entry["mean"]),
                "error": _pct(entry["relative_error"]),
                "goal (tolerance)": "-" if entry["tolerance"] is None
                                    else f"±{100 * entry['tolerance']:g}%",
                "goal met": ("yes" if ok else "-" if ok is None else
                             "NOT SHOWN" if entry.get("equivalent") is not None else "NO"),
                "shown by": "equivalence test" if entry.get("equivalent") is not None
                            else "point estimate",
            })
        met = [row["goal met"] for row in rows]
        state = "good" if met and all(m in ("yes", "-") for m in met) else "bad"
        verdict = ("every goal met" if state == "good" else
                   f"{len(met) - met.count('yes') - met.count('-')} of {len(met)} goals "
                   "missed or not shown")
        parts += [f"<p class='{state}'>Validation on fresh packings: {verdict}.</p>",
                  _table(pd.DataFrame(rows))]
        others = [r for r, entry in validation["responses"].items() if entry["target"] is None]
        if others:
            parts.append("<p class='muted'>Without a target (observed mean): " + _e("; ".join(
                f"{r} {fmt(r, validation['responses'][r]['mean'])}" for r in others))
                + ".</p>")
    else:
        parts.append(f"<p class='bad'>Not validated: {_e(validation.get('reason', ''))}</p>")

    parts.append("<h3>How sure are we?</h3>")
    level = 100 * optimum["level"]
    rows = []
    for response, p in optimum["predictions"].items():
        row = {"property": response, "predicted": fmt(response, p["mean"]),
               f"{level:g}% interval, one fresh packing":
                   f"{fmt(response, p['pi_lower'])} .. {fmt(response, p['pi_upper'])}"}
        entry = validation.get("responses", {}).get(response) if validation.get("validated") \
            else None
        if entry is not None:
            row["validation seeds inside it"] = (
                f"{sum(map(bool, entry['inside_interval'].values()))} of "
                f"{len(entry['inside_interval'])}")
            if entry.get("mean_interval"):
                row["interval of their mean"] = " .. ".join(
                    fmt(response, v) for v in entry["mean_interval"])
            if entry.get("replicates_for_power"):
                row["seeds the test's power needs"] = entry["replicates_for_power"]
        rows.append(row)
    parts += ["<p>The prediction of the response surfaces at the pick, with the scatter "
              "of one fresh packing; details under <a href='#validation'>Validation</a>.</p>",
              _table(pd.DataFrame(rows))]

    parts += ["<h3>What does the model still get wrong?</h3>",
              f"<p class='muted'>{_e(GAP_PLACEHOLDER)}</p>"]
    return parts


def _fit_quality(fit_summary, sensitivity):
    rows = []
    for response, summary in fit_summary.items():
        stats = summary["statistics"]
        rows.append({"response": response, "runs": stats["n_runs"], "terms": stats["n_terms"],
                     "R²": _num(stats["r_squared"]), "adj. R²": _num(stats["adj_r_squared"]),
                     "pred. R²": _num(stats["pred_r_squared"]),
                     **_scatter_columns(response, stats),
                     "left out": len(summary["excluded_runs"])})
    parts = ["<h2>Summary: fit quality</h2>", _table(pd.DataFrame(rows))]
    if not all(s["statistics"].get("lack_of_fit_supported", True)
               for s in fit_summary.values()):
        parts.append(f"<p class='muted'>{_e(NO_LACK_OF_FIT)}</p>")
    statements = [entry["seed_paper"]["statement"] for entry in sensitivity.values()
                  if "seed_paper" in entry]
    if statements:
        parts += ["<h3>What governs the responses</h3><ul>"]
        parts += [f"<li>{_e(text)}</li>" for text in statements]
        parts += ["</ul>"]
    return parts


#: why the quality table shows no lack-of-fit p for a fit with packings
NO_LACK_OF_FIT = (
    "No lack-of-fit test: the design runs share packings, so its numerator would be "
    "within-seed scatter and its pure-error denominator (the centre runs, each on its own "
    "packing) seed-to-seed scatter; the test would compare two different variances and "
    "could not detect a misfit.  The fit is judged by predicted R² (PRESS) and by the "
    "validation runs on fresh packings.  The surfaces are fitted with the packing as a "
    "random effect: seed sd is the packing-to-packing scatter, within-seed sd the scatter "
    "of runs on one packing; every interval for a fresh seed uses both and the fit variance.")


def _scatter_columns(response, stats):
    """Lack-of-fit p (when the design supports it) or the seed variance components."""
    if stats.get("lack_of_fit_supported", True):
        return {"lack-of-fit p": _num(stats["lack_of_fit_p"])}
    return {"seed sd": fmt(response, stats["seed_sd"]),
            "within-seed sd": fmt(response, stats["within_seed_sd"])}


def _design_section(design, dataset):
    factors = factor_names(design)
    levels = json.loads(dataset.attrs["factor_levels_json"])
    rows = [{"factor": name, "unit": unit(name) or "-",
             "coded -1": fmt(name, levels[name][0], False),
             "coded +1": fmt(name, levels[name][1], False),
             "min run": fmt(name, design[name].min(), False),
             "max run": fmt(name, design[name].max(), False)}
            for name in factors]
    counts = design["point_type"].value_counts()
    text = (f"{len(design)} runs: " + ", ".join(f"{counts.get(kind, 0)} {kind}" for kind in
                                                POINT_COLOURS)
            + f"; axial distance alpha = {float(dataset.attrs['alpha']):.4g}; packing seeds "
            + ", ".join(map(str, sorted(set(design['seed'].astype(int))))) + ".")
    return ["<h2>Design</h2>", f"<p>{_e(text)}</p>", _table(pd.DataFrame(rows)),
            f"<details><summary>Design table ({len(design)} runs)</summary>",
            _table(in_units(design)), "</details>"]


def _runs_section(runs):
    counts = runs["status"].value_counts()
    text = ", ".join(f"{counts.get(s, 0)} {s}" for s in ("done", "failed", "remaining"))
    failed = runs[runs["status"] == "failed"]
    parts = ["<h2>Run status</h2>", f"<p>{len(runs)} runs: {_e(text)}.</p>"]
    if len(failed):
        parts += ["<p class='bad'>Failed runs:</p><ul>"]
        parts += [f"<li><b>{_e(row['run'])}</b> ({_e(row.get('test', 'ucs'))} test, "
                  f"{_e(row['point_type'])}, seed {row['seed']}): {_e(row['reason'])}</li>"
                  for _, row in failed.iterrows()]
        parts += ["</ul>"]
    classes = ["failed" if s == "failed" else "" for s in runs["status"]]
    return parts + [f"<details><summary>Run table ({len(runs)} runs)</summary>",
                    _table(in_units(runs.drop(columns=["retry"])), row_classes=classes),
                    "</details>"]


def _response_section(response, layout, fit_summary, sensitivity):
    parts = [f"<h2>Response: {_e(response)} ({_e(fit_summary['variable'])})</h2>"]
    transform = fit_summary["transform"]
    natural = transform["name"] == "none"
    eliminated = fit_summary["eliminated"]
    parts.append(f"<p>Transform: {_e(transform['name'])}"
                 + (f" (lambda {transform['lambda']:.3g})" if transform["lambda"] else "")
                 + f". Terms kept ({len(fit_summary['terms'])}): "
                 + _e(", ".join(fit_summary["terms"])) + ".</p>")
    if eliminated:
        parts.append(f"<details><summary>Terms eliminated ({len(eliminated)})</summary>"
                     f"<p>{_e(', '.join(eliminated))}</p></details>")
    else:
        parts.append("<p>No term eliminated.</p>")
    if fit_summary["excluded_runs"]:
        parts.append("<p class='bad'>Left out of the fit: " + _e("; ".join(
            f"{e['run']} ({e['reason']})" for e in fit_summary["excluded_runs"])) + "</p>")
    statistics = fit_summary["statistics"]
    shown, scale = DISPLAY_UNITS.get(quantity(response), ("", 1.0))
    scaled = natural and bool(shown)  # a transformed response has no unit
    in_units_of = {name: (f" [{shown}]", scale) for name in (
        "residual_sd", "pure_error_sd", "seed_sd", "within_seed_sd", "fresh_seed_sd")}
    in_units_of = in_units_of | {"press": (f" [{shown}²]", scale ** 2)} if scaled else {}
    stats = pd.DataFrame({
        "statistic": [name + in_units_of[name][0] if name in in_units_of else name
                      for name in statistics],
        "value": [_num(v * in_units_of[name][1]) if name in in_units_of and v is not None
                  else _num(v) for name, v in statistics.items()]})
    anova = pd.read_csv(layout.fit_table(response, "anova"))
    coefficients = pd.read_csv(layout.fit_table(response, "coefficients"))
    if scaled:
        for column in ("sum_sq", "mean_sq"):
            if column in anova:
                anova[column] = anova[column] * scale ** 2
                anova = anova.rename(columns={column: f"{column} [{shown}²]"})
        for column in ("estimate", "std_error"):
            coefficients[column] = [fmt(response, v, False) for v in coefficients[column]]
        coefficients = coefficients.rename(columns={
            "estimate": f"estimate [{unit(response)}]",
            "std_error": f"std_error [{unit(response)}]"})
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
        png = Path(path).read_bytes()
        # a figure of several panels side by side takes the whole row
        row = " class='row'" if _png_size(png)[0] > ROW_FIGURE_WIDTH else ""
        parts.append(f"<figure{row}>{_image(png, figure)}"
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
    rows = [{"factor": name, "meaning": SPECS[name].help if name in SPECS else "",
             "value": fmt(name, (pick["natural"] or {}).get(name, math.nan)),
             "coded": f"{pick['coded'][name]:+.3f}"} for name in pick["coded"]]
    title = "Pick" if optimum["reachable"] else "Nearest reachable point (not a solution)"
    parts += [f"<h3>{title}</h3>", _table(pd.DataFrame(rows))]
    rows = [{"response": response, "target": fmt(response, p["target"]),
             "predicted": fmt(response, p["mean"]),
             "interval": f"{fmt(response, p['pi_lower'])} .. "
                         f"{fmt(response, p['pi_upper'])}",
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
        parts += [f"<details><summary>Family of solutions ({len(family)} distinct, first "
                  f"{FAMILY_ROWS} by distance from the centre)</summary>",
                  _table(in_units(family.head(FAMILY_ROWS))), "</details>"]
    return parts + _identification_parts(optimum)


def _identification_parts(optimum):
    """The split of the lab data, any conflict, each factor's feasible range, the extremes
    and the validation plan (the keys issue #13 added to optimum.json)."""
    parts = []
    split = optimum.get("split")
    if split:
        fitted = "; ".join(
            f"{r} {fmt(r, v)}" + (f" ± {fmt(r, split['target_sd'][r])}"
                                  if r in split["target_sd"] else "")
            for r, v in split["targets"].items())
        diagnostic = "; ".join(f"{r} {fmt(r, v)}" for r, v in split["diagnostic"].items())
        parts += ["<h3>Lab data: fitted and diagnostic</h3>",
                  f"<p>Fitted (targets): {_e(fitted)}. Diagnostic, compared by the gap "
                  f"diagnosis only: {_e(diagnostic or 'none')}.</p>"]
    if optimum.get("conflict"):
        rows = [{"target": row["response"], "lab": fmt(row["response"], row["target"]),
                 "predicted": fmt(row["response"], row["predicted"]),
                 "residual": fmt(row["response"], row["residual"]),
                 "in lab sd": _num(row["in_sd"]),
                 "conflicting": _yes_no(row["conflicting"])} for row in optimum["conflict"]]
        parts += ["<h3 class='bad'>Conflict among the targets</h3>",
                  "<p class='bad'>The best pick misses a target by more than its lab sd; "
                  "every target's residual:</p>", _table(pd.DataFrame(rows))]
    if optimum.get("feasible"):
        pick = optimum["pick"]["natural"] or {}
        rows = [{"factor": row["factor"], "pick": fmt(row["factor"], pick.get(row["factor"])),
                 "feasible range": f"{fmt(row['factor'], row.get('low'))} .. "
                                   f"{fmt(row['factor'], row.get('high'))}",
                 "coded": f"{row['coded_low']:+.2f} .. {row['coded_high']:+.2f}",
                 "identified": "yes" if row["identified"] else
                               "NOT identified by these targets"}
                for row in optimum["feasible"]]
        parts += ["<h3>Which factors do the targets pin?</h3>",
                  f"<p>{_e(FEASIBLE_NOTE)}</p>", _table(pd.DataFrame(rows))]
    if optimum.get("extremes"):
        rows = [{"member": f"{m['end']} end of {m['varied']}",
                 **{name: fmt(name, value) for name, value in (m["natural"] or {}).items()}}
                for m in optimum["extremes"]]
        parts += ["<h3>The solution family's extremes</h3>", _table(pd.DataFrame(rows))]
    plan = optimum.get("validation_plan")
    if plan:
        needed = ", ".join(f"{r} {n if n is not None else 'more than reserved'}"
                           for r, n in plan["needed"].items())
        text = (f"Validation seeds: {plan['replicates']} ({', '.join(map(str, plan['seeds']))})"
                f"; the equivalence test's {100 * plan['power']:g} % power needs {needed}.")
        state = "bad" if plan["capped"] else "muted"
        if plan["capped"]:
            text += " Capped by validation.max_replicates: the test may not show equivalence."
        parts.append(f"<p class='{state}'>{_e(text)}</p>")
    return parts


#: how the feasible-range table is read
FEASIBLE_NOTE = (
    "Each factor's range over the solution set: the settings inside the search box whose "
    "predictions of the targets equal the pick's (within the optimiser's tolerance).  A "
    "factor whose range spans the design is not identified by these targets: its value "
    "in the pick is the choice rule's, not the lab data's; more targets (or a diagnostic "
    "feature made a target) would pin it.")


#: how the validation table's acceptance is read
EQUIVALENCE_NOTE = (
    "Both intervals are for fresh packings: the surfaces carry the packing as a random "
    "effect, so their scatter is seed-to-seed plus within-seed plus the fit's own. "
    "Acceptance is an equivalence test (TOST): the mean of the validation seeds is "
    "declared within the tolerance of the target when both one-sided t-tests reject at "
    "5 %, with the campaign's fresh-seed variance pooled with the seeds' own (the 90 % "
    "interval of the mean inside target ± tolerance).  'Not shown' means the seeds "
    "cannot tell, not that the goal is missed; the seeds the test's power needs say how "
    "many would.  The refit adds the validation runs to the design runs and refits each "
    "surface's terms: its prediction at the pick and fresh-seed interval.")


def _equivalence_columns(response, entry):
    """The TOST verdict of one response, the seeds its power needs, and the refit."""
    refit = entry.get("refit")
    columns = {} if not refit else {
        "refit with these seeds": f"{fmt(response, refit['predicted'])} ("
        + " .. ".join(fmt(response, v) for v in refit["interval"]) + ")"}
    test = entry.get("equivalence")
    if not test:
        return columns
    verdict = "shown" if test["equivalent"] else "not shown"
    return columns | {"equivalence (TOST)": f"{verdict} (p {test['p']:.2g}, {test['n']} seeds, "
                                  f"df {test['df']:.3g})",
            f"{100 * (1 - 2 * test['alpha']):g} % CI of the mean": " .. ".join(
                fmt(response, v) for v in test["interval"]),
            "seeds the test's power needs": entry.get("replicates_for_power") or "-"}


def _extremes_parts(validation):
    """The family's two extremes validated beside the pick, paired on the seeds."""
    extremes = validation.get("extremes") or {}
    if not extremes:
        return []
    rows = []
    for end, entry in extremes.items():
        row = {"member": f"{end} end of {entry['varied']}"}
        for response, mean in entry["mean"].items():
            difference = entry["difference_to_pick"][response]
            row[f"{response} mean"] = fmt(response, mean)
            row[f"{response} − pick"] = fmt(response, difference)
        rows.append(row)
    return ["<h3>The solution family's extremes, validated</h3>",
            "<p>Each extreme on the pick's first seeds (the same packings, so the "
            "difference to the pick is what the free factors change, not packing "
            "scatter).</p>", _table(pd.DataFrame(rows))]


def _validation_section(validation):
    parts = ["<h2>Validation</h2>"]
    if not validation.get("validated"):
        return parts + [f"<p class='bad'>No validation runs: {_e(validation.get('reason'))}</p>"]
    parts.append(f"<p>Fresh packing seeds: {', '.join(map(str, validation['seeds']))}.</p>")
    rows = []
    for response, entry in validation["responses"].items():
        row = {"response": response, "target": fmt(response, entry["target"]),
               "predicted": fmt(response, entry["predicted"]),
               "interval": " .. ".join(fmt(response, v) for v in entry["interval"])}
        for seed, value in entry["observed"].items():
            inside = "" if entry["inside_interval"][seed] else " (outside)"
            row[f"seed {seed}"] = fmt(response, value) + inside
        row |= {"mean": fmt(response, entry["mean"]),
                "error to target": _pct(entry["relative_error"]),
                "error to prediction": _pct(entry["relative_error_to_predicted"]),
                "within tolerance": _yes_no(entry["within_tolerance"])}
        if entry.get("mean_interval"):
            row["interval of a mean of fresh seeds"] = " .. ".join(
                fmt(response, v) for v in entry["mean_interval"])
            row["mean in it"] = _yes_no(entry["mean_inside_mean_interval"])
        if entry.get("target_inside_observed_ci") is not None:
            row["target in the seeds' CI"] = _yes_no(entry["target_inside_observed_ci"])
        row |= _equivalence_columns(response, entry)
        rows.append(row)
    parts.append(_table(pd.DataFrame(rows)))
    parts.append(f"<p>{_e(EQUIVALENCE_NOTE)}</p>")
    parts += _extremes_parts(validation)
    if validation["failed_runs"]:
        parts += ["<p class='bad'>Failed validation runs:</p><ul>"]
        parts += [f"<li>seed {f['seed']}, {_e(f.get('test', 'ucs'))} test (exit "
                  f"{f['exit_code']}): {_e(f['reason'])}</li>"
                  for f in validation["failed_runs"]]
        parts += ["</ul>"]
    return parts


#: resolution of the crack-pattern figures (7 x 6 inches: 490 x 420 px, the width of a
#: figure of the grid)
CRACK_DPI = 70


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
        image = _image(figure_png(figure, CRACK_DPI), f"crack pattern, seed {seed}")
        parts.append(f"<figure>{image}"
                     f"<figcaption>Validation run on seed {seed}</figcaption></figure>")
    if not parts:
        return []
    return ["<h2>Crack patterns at the calibrated parameters</h2>",
            "<p>Broken bonds of each validation run at the place and moment each broke "
            "(red tension, blue shear), over the specimen as packed, seen from two sides; "
            "the load is vertical.</p>", "<div class='figures'>", *parts, "</div>"]


def _specimen_section(layout, seeds):
    """Profiles of the validation specimens (:mod:`bpmpipe.specimen.check`) and the
    resolution the calibration holds at, with the measured trend when ``bpmpipe
    convergence`` has run (:mod:`bpmpipe.campaign.convergence`; an optional file, not an
    input of the report rule: rerun the report after it)."""
    from bpmpipe.campaign.convergence import convergence_figure, convergence_path
    from bpmpipe.specimen.check import profiles, verdict
    from bpmpipe.specimen.plots import profile_figure

    present = [seed for seed in seeds if Path(layout.specimen(seed)).exists()]
    specimens = [load_specimen(layout.specimen(seed)) for seed in present]
    parts = ["<h2>Specimens and resolution</h2>"]
    if present:
        profs = [profiles(specimen) for specimen in specimens]
        figure = profile_figure(profs, [f"seed {seed}" for seed in present])
        verdicts = [verdict(prof) for prof in profs]
        rows = "".join(
            f"<li>seed {seed}: worst height slice coordination "
            f"{v['coordination_worst']:+.1%}, contact overlap {v['overlap_worst']:+.1%} "
            f"off the interior; ends seated on {v['seated_coverage_min']:.0%}: "
            f"{'uniform' if v['uniform'] else 'not uniform'}</li>"
            for seed, v in zip(present, verdicts, strict=True))
        parts += ["<figure class='wide'>" + _image(figure_png(figure), "specimen profiles")
                  + "</figure>",
                  "<p>Coordination, contact overlap and porosity of the validation "
                  "specimens per 5 % height slice (relative to the middle half, shaded: "
                  "the verdict's tolerance), and the coordination per equal-area radial "
                  "shell "
                  "(<code>bpmpipe specimen check</code>).</p>", f"<ul>{rows}</ul>"]
    path = Path(convergence_path(layout))
    if path.exists():
        result = json.loads(path.read_text())
        parts += [f"<p>{_e(result['statement'])}</p>", "<figure class='wide'>"
                  + _image(figure_png(convergence_figure(result)), "resolution convergence")
                  + "</figure>"]
    else:
        where = f" {float(specimens[0].attrs['resolution']):g}" if specimens else ""
        parts.append(f"<p>The calibration holds at the resolution it was made at{where} "
                     "(<code>specimen.resolution</code>); its trend with resolution was not "
                     "measured: run <code>snakemake convergence</code> "
                     "(<code>bpmpipe convergence</code>) and rebuild the report.</p>")
    return parts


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


#: resolution of the stress-strain figure (8 x 5 inches: 720 x 450 px)
CURVE_DPI = 90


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
    return figure_png(figure, CURVE_DPI)


#: widest image embedded [px] (the page's width): wider figures are scaled down to it
MAX_IMAGE_WIDTH = 1200

#: a figure wider than this [px] takes a whole row of the figure grid, not half of it
ROW_FIGURE_WIDTH = 700


def _image(png, alt):
    """An ``<img>`` of ``png`` embedded as palette PNG (:func:`compact_png`), with its size."""
    png = compact_png(png, MAX_IMAGE_WIDTH)
    width, height = _png_size(png)
    encoded = base64.b64encode(png).decode("ascii")
    return (f"<img alt='{_e(alt)}' width='{width}' height='{height}' "
            f"src='data:image/png;base64,{encoded}'>")


def _png_size(png):
    """Width and height of a PNG from its IHDR chunk."""
    return int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")


def _table(frame, row_classes=None):
    """An HTML table of a data frame in its own scroll box, numbers with 4 significant
    digits, text escaped."""
    head = "".join(f"<th>{_e(c)}</th>" for c in frame.columns)
    rows = []
    for i, (_, row) in enumerate(frame.iterrows()):
        css = f" class='{row_classes[i]}'" if row_classes and row_classes[i] else ""
        cells = "".join(f"<td>{_e(_cell(v))}</td>" for v in row)
        rows.append(f"<tr{css}>{cells}</tr>")
    return (f"<div class='scroll'><table><thead><tr>{head}</tr></thead>"
            f"<tbody>{''.join(rows)}</tbody></table></div>")


def _cell(value):
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, float | np.floating):
        return "-" if not math.isfinite(value) else f"{value:.{DIGITS}g}"
    return "" if value is None else str(value)


def _num(value):
    return "-" if value is None or (isinstance(value, float) and not math.isfinite(value)) \
        else f"{value:.{DIGITS}g}" if isinstance(value, float) else str(value)


def _pct(value):
    return "-" if value is None else f"{100 * value:+.2f}%"


def _yes_no(value):
    return "-" if value is None else "yes" if value else "no"


def _e(text):
    return html.escape(str(text), quote=True)
