"""The gap diagnosis' report: ``gap.html``, one self-contained page (images embedded as
base64 PNG) for a rock mechanics engineer who has never met the method.

Questions first, as in the campaign's report (:mod:`bpmpipe.campaign.report`, whose
style sheet, units and helpers it reuses): what does the calibrated model still get
wrong on my data, which unmodelled mechanism best explains it, how sure is that, and
how much better does the model get once it is added.  Then the evidence: the gap map,
the table of features (lab mean and its uncertainty, model mean and its, z, whether
significant after Holm), the lab-vs-model overlays, the ranking of the effects with
their levels and 90 % intervals, the re-pick within the solution family, the shrink
with its noise floor, and every point that could not be concluded with its reason.

The page reads only the result of :func:`bpmpipe.gap.diagnose.diagnose` (the content
of ``gap.json``) and the figures beside it, so it says nothing gap.json does not.
Wording: an effect *best explains* a gap; the page never claims a mechanism is proven
to be at work.
"""

import math
from pathlib import Path

import pandas as pd

from bpmpipe.campaign.report import DISPLAY_UNITS, STYLE, _e, _image, _num, _table
from bpmpipe.data.atomic import write_text_atomic
from bpmpipe.effects.registry import EFFECTS
from bpmpipe.gap.thresholds import ALPHA, INTERVAL_LEVEL
from bpmpipe.gap.where import split_name
from bpmpipe.lab.comparable import BY_NAME

#: the sections of the page, in order: id -> what it holds (the ids the tests look for;
#: a section without content is left out)
SECTIONS = {
    "answer": "the verdict in words, what it means and how sure it is",
    "gap-map": "the gap map",
    "features": "the table of the features compared",
    "overlays": "lab against model: normalised curves and tangent-modulus profiles",
    "ranking": "the library's effects ranked, with their levels and intervals",
    "repick": "re-picking within the calibration's solution family",
    "shrink": "the gap before and after the named effect is added",
    "cannot-conclude": "what could not be concluded, and why",
    "method": "how to read this page",
}

#: the headline of each kind of verdict, in words
HEADLINES = {
    "none": "No significant gap: on these tests the calibrated model reproduces your lab "
            "data within the scatter of the specimens, of the model's packings and of what "
            "its numerical settings could produce.",
    "effect": "The model departs from your lab data, and one mechanism the model lacks "
              "best explains the departure: {effects}.",
    "pair": "The model departs from your lab data, and two mechanisms the model lacks, "
            "together, best explain the departure: {effects}.",
    "indistinguishable": "The model departs from your lab data, and several mechanisms "
                         "explain the departure equally well with these tests: {effects}.",
    "unexplained": "The model departs significantly from your lab data, and no mechanism "
                   "of the library (alone or in pairs) fits the departure: unexplained. "
                   "This is the honest answer when the mechanism at work is not in the "
                   "library.",
    "repick": "The model departs from your lab data at the calibration's pick, but another "
              "member of the calibration's own solution family (micro-parameters that hit "
              "the same targets) does not: a re-pick, not a missing mechanism, best "
              "explains the gap.",
    "cannot conclude": "Nothing could be concluded about a mechanism: see "
                       "<a href='#cannot-conclude'>what could not be concluded</a>.",
}

#: what each kind of verdict means for the user, in words
MEANINGS = {
    "none": "Nothing in these data calls for a change of the model. That is not proof that "
            "the model is right beyond these tests: a feature the lab data do not hold "
            "cannot show a gap.",
    "effect": "Adding this mechanism to the model, at the level estimated below and with "
              "the micro-parameters re-calibrated to your targets, is the change the "
              "evidence points to. It is the best of the library's candidates, compared "
              "with each other and with the noise; it does not prove that this mechanism "
              "is at work in the rock.",
    "pair": "Neither mechanism alone fits; the two together do, significantly better than "
            "the better one alone. Pairs are fitted as the sum of the two mechanisms' "
            "separate changes (additivity assumed).",
    "indistinguishable": "These tests cannot tell the candidates apart; the test named "
                         "in the statement would.",
    "unexplained": "The departure is real (beyond the noise), but none of the library's "
                   "signatures has its shape. Look at which features depart (table below) "
                   "for what the missing mechanism does.",
    "repick": "Use the family member named below instead of the pick: it keeps your "
              "calibration targets and removes the significant departures, with no new "
              "mechanism.",
    "cannot conclude": "The data and the model could not be compared well enough to name "
                       "or rule out a mechanism.",
}

#: the page's own style, beside the campaign report's
GAP_STYLE = """
#answer { background: #f4f7fb; border: 1px solid #cdd; padding: 0.2em 1em 0.5em; }
#answer h2 { border: none; } p.verdict { font-size: 1.15em; }
tr.significant td { background: #fde8e8; }
"""


def write_gap_report(result, out):
    """Write ``out/gap.html`` (atomically) for the diagnosis ``result``, whose figures
    (``gap_map.png``, the overlays) are in ``out``; returns the path."""
    path = Path(out) / "gap.html"
    write_text_atomic(path, build_gap_report(result, out))
    return path


def build_gap_report(result, folder):
    """The page (an HTML string) of the diagnosis ``result`` (gap.json's content),
    with the figures of ``folder`` embedded."""
    folder = Path(folder)
    body = [
        "<h1>Where the calibrated model departs from your lab data, and why</h1>",
        "<p class='muted'>Lab data <code>{}</code>; calibration campaign <code>{}</code>; "
        "tests {}; the model on {} fresh packings ({}). Stresses in MPa, moduli in GPa; "
        "gap.json beside this page holds every number in SI.</p>".format(
            _e(result.get("lab")), _e(result.get("campaign")),
            _e(", ".join(result.get("lab_tests", []))), len(result.get("seeds", [])),
            _e(", ".join(map(str, result.get("seeds", [])))))]
    body += _section("answer", _answer(result))
    body += _section("gap-map", _gap_map(folder))
    body += _section("features", _features(result))
    body += _section("overlays", _overlays(result, folder))
    body += _section("ranking", _ranking(result))
    body += _section("repick", _repick(result))
    body += _section("shrink", _shrink(result))
    body += _section("cannot-conclude", _cannot(result))
    body += _section("method", _method(result))
    return ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>bpmpipe gap: {_e(result.get('verdict'))}</title>"
            f"<style>{STYLE}{GAP_STYLE}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")


def _section(name, parts):
    if name not in SECTIONS:
        raise KeyError(name)
    return [f"<section id='{name}'>", *parts, "</section>"] if parts else []


def _effects_named(result):
    """The effects of the verdict, in words with what their level measures."""
    kind, verdict = result.get("kind"), result.get("verdict", "")
    if kind not in ("effect", "pair", "indistinguishable"):
        return ""
    names = verdict.replace("+", "|").split("|")
    return (" and " if kind == "pair" else ", ").join(f"<b>{_e(n)}</b>" for n in names)


def _answer(result):
    kind = result.get("kind", "cannot conclude")
    parts = ["<h2>The answer</h2>",
             "<p class='verdict'>" + HEADLINES.get(kind, HEADLINES["cannot conclude"]).format(
                 effects=_effects_named(result)) + "</p>"]
    if result.get("statement"):
        parts.append(f"<p>In the diagnosis' words: <i>{_e(result['statement'])}</i>.</p>")
    parts.append(f"<p><b>What it means.</b> {MEANINGS.get(kind, '')}</p>")
    parts.append("<p><b>How sure.</b> " + " ".join(_how_sure(result)) + "</p>")
    return parts


def _how_sure(result):
    """Sentences on the strength of the evidence, from gap.json's numbers."""
    where = result.get("where") or {}
    rows = where.get("rows", [])
    significant = [r["feature"] for r in rows if r["significant"]]
    kind = result.get("kind")
    out = [("At the pick: " if kind == "repick" else "")
           + f"{len(rows)} feature(s) compared, {len(significant)} of them departing "
           f"significantly after Holm's correction for testing them together "
           f"(family-wise level {where.get('alpha', ALPHA):g})"
           + (": " + ", ".join(significant) if significant else "") + "."]
    tests = result.get("tests") or {}
    if tests.get("gap_p") is not None:
        out.append(f"The test of any gap over the {tests.get('dof')} attributed "
                   f"feature(s) gives p = {tests['gap_p']:.3g} (significant below "
                   f"{ALPHA:g}).")
    ranking = result.get("ranking") or []
    if kind == "effect" and ranking:
        top = ranking[0]
        out.append(f"Its level: eta = {_num(top['eta'])}, {INTERVAL_LEVEL:.0%} interval "
                   f"{_num(top['interval'][0])} to {_num(top['interval'][1])} "
                   f"({_e(_meaning(top['effect']))}); how well it fits what is left: "
                   f"p = {_num(top.get('goodness_of_fit_p'))} (a fit is rejected below "
                   f"{ALPHA:g}).")
        if len(ranking) > 1:
            second = ranking[1]
            out.append(f"The runner-up, {_e(second['effect'])}, trails by "
                       f"{top['criterion'] - second['criterion']:.3g} in the criterion"
                       + (f" (p = {_num(second.get('lead_p'))} that a lead this large "
                          "arises if the runner-up were right)."
                          if second.get("lead_p") is not None else "."))
    if kind == "pair" and result.get("pairs"):
        pair = result["pairs"][0]
        out.append(f"The second mechanism adds significant explanation (p = "
                   f"{_num(pair.get('improvement_p'))}); the pair's fit p = "
                   f"{_num(pair.get('goodness_of_fit_p'))}.")
    if kind == "repick":
        repick = result["repick"]
        m = next(m for m in repick["tried"] if m["end"] == repick["closing_member"])
        out.append(f"At {_e(member_words(m))}: no feature departs significantly, "
                   f"the gap test gives p = {_num(m.get('gap_p'))}, Σz² is "
                   f"{m['chi2']:.3g} against the pick's {m['pick_chi2']:.3g}, and its UCS "
                   f"and E are {100 * m['target_errors']['ucs']:+.1f} % and "
                   f"{100 * m['target_errors']['young']:+.1f} % from the pick's (within the "
                   "campaign's tolerance).")
    # the reason of an unexplained verdict is its statement already: said once
    weak = [c for c in result.get("cannot_conclude", []) if c.get("what") == "attribution"
            and c["reason"] not in (result.get("statement") or "")]
    if weak:
        out.append(("At the pick, the attribution's caveat: " if kind == "repick" else
                    "Caveat: ") + "; ".join(_e(c["reason"]) for c in weak) + ".")
    return out


def _meaning(name):
    entry = EFFECTS.get(name)
    return entry.meaning if entry is not None else "level of the mechanism"


def _gap_map(folder):
    path = folder / "gap_map.png"
    if not path.exists():
        return []
    return ["<h2>The gap map</h2>",
            "<figure class='wide'>" + _image(path.read_bytes(), "gap map") + "</figure>",
            "<p>Each feature of your data, by the stage of the stress-strain curve it "
            "describes, coloured by its standardized departure z = (lab − model) / "
            "(combined uncertainty): red, the lab above the model; blue, below. "
            "<b>*</b>: significant after Holm's correction.</p>"]


def _quantity(name):
    """The display quantity (a key of DISPLAY_UNITS) of a feature."""
    base = split_name(name)[1]
    if base not in BY_NAME or BY_NAME[base].unit != "Pa":
        return "ratio"
    return "modulus" if ("modulus" in base or base.startswith("young")) else "stress"


def feature_value(name, value):
    """``value`` (SI) of feature ``name`` in engineering units, 4 significant digits."""
    if value is None or not math.isfinite(value):
        return "-"
    shown, scale = DISPLAY_UNITS[_quantity(name)]
    return f"{value * scale:.4g}" + (f" {shown}" if shown else "")


def _pm(name, mean, variance):
    sd = math.sqrt(variance) if variance is not None and variance >= 0 else math.nan
    return f"{feature_value(name, mean)} ± {feature_value(name, sd)}"


def _features(result):
    rows = (result.get("where") or {}).get("rows", [])
    if not rows:
        return []
    attributed = (result.get("settings") or {}).get("features")
    table = pd.DataFrame([{
        "feature": r["feature"],
        "what it is": BY_NAME[split_name(r["feature"])[1]].definition,
        "curve stage": r["stage"],
        "lab mean ± sd of the mean": _pm(r["feature"], r["lab_mean"], r["var_lab"]),
        "model mean ± sd of the mean": _pm(r["feature"], r["model_mean"], r["var_model"]),
        "model-form sd": feature_value(r["feature"], math.sqrt(r["var_form"])),
        "z": f"{r['z']:+.2f}",
        "Holm-adjusted p": f"{r['p_adjusted']:.3g}",
        "significant after Holm": "yes" if r["significant"] else "no",
        "used to name a mechanism": _used(r, attributed)} for r in rows])
    classes = ["significant" if r["significant"] else "" for r in rows]
    return ["<h2>The features compared</h2>",
            "<p>Per feature: the lab's mean with the standard deviation of that mean "
            "(the specimens' scatter / √specimens, or a stated sd), the calibrated model's "
            "mean over its fresh packings with the standard deviation of that mean, the "
            "model-form term (what the model's numerical settings, resolution and loading "
            "rate, could move the feature by, and how far it differs across the other "
            "micro-parameter sets that fit the targets as well as the chosen one), the "
            "standardized departure z, and whether "
            "it is significant once all features are tested together (Holm). The "
            "calibration targets (UCS and E of the UCS test) are matched by construction "
            "and are not listed.</p>", _table(table, classes)]


def _used(row, attributed):
    """Whether a feature entered the attribution, and if not, why (in a few words)."""
    if row.get("function_of_others"):
        return "no (a function of others)"
    if attributed is None:
        return "-"
    return "yes" if row["feature"] in attributed else "no (see below)"


def _overlays(result, folder):
    entries = result.get("overlays") or []
    if not entries:
        return []
    parts = ["<h2>Lab against model: the curves</h2>",
             "<p>Left: every curve normalised by its own peak stress and the strain at that "
             "peak (the shape, not the strength: the toe, the linear part, the rounding "
             "before the peak). Right: the tangent modulus along the curve over E_50 "
             "(the tangent over 40–60 % of the peak), against stress / peak: a rising "
             "start is crack closure, a falling end is crack growth. Black: your "
             "specimens; orange: the model's packings.</p>"]
    for entry in entries:
        if entry.get("file") and (folder / entry["file"]).exists():
            png = (folder / entry["file"]).read_bytes()
            parts.append(f"<figure class='wide'>{_image(png, 'overlay ' + entry['test'])}"
                         f"<figcaption>{_e(entry['test'])}: {entry['lab_curves']} lab "
                         f"curve(s), {entry['model_curves']} model run(s)</figcaption>"
                         "</figure>")
        else:
            parts.append(f"<p>{_e(entry['test'])}: no overlay ({_e(entry.get('reason'))}).</p>")
    return parts


def _ranking(result):
    ranking = result.get("ranking") or []
    if not ranking:
        return []
    table = pd.DataFrame([{
        "rank": k + 1, "effect": r["effect"], "what eta measures": _meaning(r["effect"]),
        "criterion D": _num(r["criterion"]), "bootstrap p": _num(r.get("criterion_p")),
        "eta": _num(r["eta"]),
        f"{INTERVAL_LEVEL:.0%} interval": f"{_num(r['interval'][0])} to "
                                          f"{_num(r['interval'][1])}",
        "largest measured level": _num(r.get("max_level")),
        "goodness of fit p": _num(r.get("goodness_of_fit_p")),
        "indistinguishable from": ", ".join(r.get("indistinguishable") or []) or "-"}
        for k, r in enumerate(ranking)])
    parts = ["<h2>The library's mechanisms, ranked</h2>",
             "<p>Each mechanism's measured signature (how it moves every feature once the "
             "model is re-calibrated to your targets) fitted to the departures: its level "
             f"eta, an interval built to hold the true level in {INTERVAL_LEVEL:.0%} of "
             "repetitions (measured on synthetic data: 85-89 %, docs/gap.md), and the "
             "criterion D (how much better "
             "the departures are explained than by no mechanism; larger is better). The "
             "p-values come from a parametric bootstrap, not from tables (a level eta ≥ 0 "
             "sits on a boundary).</p>", _table(table)]
    if result.get("pairs"):
        pairs = pd.DataFrame([{"pair": p["effect"], "criterion D": _num(p["criterion"]),
                               "eta": ", ".join(_num(v) for v in p["eta"]),
                               "improvement p": _num(p.get("improvement_p"))}
                              for p in result["pairs"]])
        parts += ["<h3>Pairs with the best mechanism</h3>", _table(pairs)]
    for group in result.get("indistinguishable") or []:
        for s in group.get("separated_by", []):
            parts.append(f"<p>To separate {_e(' from '.join(s['effects']))}: measure "
                         f"{_e(s['feature'])} ({_e(s['test'])} test, needs "
                         f"{_e(', '.join(s['signals']))}).</p>")
    return parts


def member_words(member):
    """A member of the re-pick in words: an extreme, or a family.csv row."""
    if member.get("row") is not None:
        return (f"family member {member['row']} (row {member['row']} of family.csv, the "
                "best predicted by the family's linear response)")
    return f"the family's {member['end']} end (varying {member['varied']})"


def _repick(result):
    repick = result.get("repick")
    if repick is None:
        return []
    parts = ["<h2>First: would another member of the calibration's family do?</h2>",
             "<p>The calibration has more micro-parameters than targets, so a family of "
             "settings hits the targets equally well; the campaign kept one, the pick. "
             "Before any missing mechanism is named, the family's two extremes, and the "
             "member its linear response predicts to fit your data best, are run on your "
             "tests, on the pick's packings: if one of them removes the departures, the "
             "gap is the pick's, not the model's.</p>"]
    if not repick.get("tried"):
        parts.append(f"<p>Not tried: {_e(repick.get('reason'))}.</p>")
        return parts
    rows = []
    for m in repick["tried"]:
        rows.append({"member": (f"row {m['row']} (predicted best)" if m.get("row") is not None
                                else f"{m['end']} end of {m['varied']}"),
                     "factors": "; ".join(f"{k} = {v:.4g}" for k, v in m["natural"].items()),
                     "UCS vs pick": f"{100 * m['target_errors']['ucs']:+.2f} %",
                     "E vs pick": f"{100 * m['target_errors']['young']:+.2f} %",
                     "targets hold": "yes" if m["targets_hold"] else "no",
                     "Σz² (pick's)": f"{m['chi2']:.3g} ({m['pick_chi2']:.3g})",
                     "significant features": ", ".join(m["significant"]) or "none",
                     "gap test p": _num(m.get("gap_p")),
                     "closes the gap": "yes" if m["closes"] else "no"})
    parts.append(_table(pd.DataFrame(rows)))
    closing = next((m for m in repick["tried"] if m["end"] == repick["closing_member"]), None)
    parts.append("<p>" + (f"A re-pick closes the gap: {_e(member_words(closing))}. "
                          if repick["closes"] else
                          "No member tried closes the gap, so the mechanisms are compared "
                          "next. ")
                 + f"Closing means: {_e(repick['criterion'])}. Cost: {repick['runs']} "
                 "runs.</p>")
    return parts


def _shrink(result):
    shrink = result.get("shrink")
    if not shrink:
        reasons = [c["reason"] for c in result.get("cannot_conclude", [])
                   if c.get("what") == "shrink"]
        return (["<h2>How far the gap shrinks</h2>",
                 f"<p>Not measured: {_e('; '.join(reasons))}.</p>"] if reasons else [])
    if "chi2_before" not in shrink:
        return ["<h2>How far the gap shrinks</h2>",
                f"<p>Not measured: {_e(shrink.get('reason', 'no common feature'))}.</p>"]
    setting = " and ".join(f"{s['effect']} at eta = {s['eta']:.3g}" for s in shrink["setting"])
    table = pd.DataFrame([{"feature": f["feature"], "z before": f"{f['z_before']:+.2f}",
                           "z after": f"{f['z_after']:+.2f}",
                           "lab − model before": feature_value(f["feature"],
                                                               f["difference_before"]),
                           "lab − model after": feature_value(f["feature"],
                                                              f["difference_after"])}
                          for f in shrink["per_feature"]])
    return ["<h2>How far the gap shrinks</h2>",
            f"<p>The model with {_e(setting)} (level fitted on {_e(shrink['fitted_on'])}), "
            "its micro-parameters re-tuned to your targets (strengths × "
            f"{shrink['retune']['strength_factor']:.4g}, moduli × "
            f"{shrink['retune']['modulus_factor']:.4g}), run on other fresh packings. Over "
            f"the {len(shrink['features'])} feature(s) it is measured on, the sum of z² "
            f"goes from <b>{shrink['chi2_before']:.3g}</b> to <b>{shrink['chi2_after']:.3g}"
            f"</b>: the gap shrinks by <b>{100 * shrink['shrink']:.0f} %</b>. The noise "
            f"floor, what is left when only noise remains, is about "
            f"{_num(shrink.get('noise_floor_chi2'))} (one per feature): a shrink cannot go "
            "below it.</p>", *_shrink_caveat(shrink), *_runner_up(result), _table(table)]


def _runner_up(result):
    """The runner-up effect's shrink, added and re-run the same way: the yardstick of
    the named effect's."""
    other = result.get("runner_up_shrink")
    if not other:
        return []
    if "chi2_before" not in other:
        return [f"<p>The runner-up, {_e(other['effect'])}, was not re-run: "
                f"{_e(other.get('reason', 'no common feature'))}.</p>"]
    setting = " and ".join(f"{s['effect']} at eta = {s['eta']:.3g}" for s in other["setting"])
    return [f"<p>For comparison, the runner-up, {_e(setting)}, added and re-run the same "
            f"way on the same packings, takes the sum of z² over its "
            f"{len(other['features'])} feature(s) from {other['chi2_before']:.3g} to "
            f"{other['chi2_after']:.3g}: {100 * other['shrink']:.0f} %.</p>"]


def _shrink_caveat(shrink):
    """What the shrink means when the tests it is measured on showed no gap, and the
    shrink over every feature."""
    parts = []
    if shrink.get("held_out_gap") is False:
        parts.append("<p>Those features showed no gap beyond noise before the effect was "
                     "added (their sum of z² was below the noise floor), so this shrink is "
                     "a ratio of noise, not evidence.</p>")
    overall = shrink.get("overall")
    if overall and overall.get("shrink") is not None:
        parts.append(f"<p>Over all {len(overall['features'])} diagnostic features (where "
                     "the level was fitted, in sample) the sum of z² goes from "
                     f"{overall['chi2_before']:.3g} to {overall['chi2_after']:.3g}: "
                     f"{100 * overall['shrink']:.0f} %.</p>")
    return parts


def _cannot(result):
    entries = result.get("cannot_conclude") or []
    if not entries:
        return []
    items = "".join(f"<li><b>{_e(c.get('feature') or c.get('what'))}</b>: "
                    f"{_e(c['reason'])}</li>" for c in entries)
    return ["<h2>What could not be concluded</h2>",
            "<p>Nothing is dropped silently: every feature or step that could not be "
            "tested or concluded is listed with its reason.</p>", f"<ul>{items}</ul>"]


def _method(result):
    where = result.get("where") or {}
    return ["<h2>How to read this page</h2>",
            "<ul><li><b>z</b>: the departure of the lab mean from the model mean in units "
            "of their combined uncertainty (the specimens' scatter, the model's packings' "
            "scatter and what the numerical settings could produce); |z| around 2 or more "
            "is notable on one feature.</li>"
            f"<li><b>Significant after Holm</b>: {_e(where.get('correction', 'Holm'))}; "
            "testing many features at once would otherwise find departures by chance.</li>"
            "<li><b>eta</b>: the level of a mechanism in the library's units (see the "
            "ranking), 0 = absent.</li>"
            "<li><b>Best explains</b>: the best of the library's candidates against the "
            "others and the noise. The library's mechanisms are the only names the "
            "diagnosis can give; a mechanism outside it comes out unexplained when its "
            "shape differs from theirs.</li></ul>",
            "<p class='muted'>Method: docs/gap.md (Kennedy &amp; O'Hagan 2001 discrepancy, "
            "history-matching implausibility, Holm 1979, Ledoit–Wolf shrinkage, "
            "parametric bootstrap).</p>"]
