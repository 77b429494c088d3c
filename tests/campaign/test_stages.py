"""The stages after simulate, on a synthetic campaign, through the command line."""

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy import stats
from synthetic import campaign_config, write_synthetic_campaign, write_synthetic_run

from bpmpipe.campaign.__main__ import main
from bpmpipe.campaign.collect import read_dataset
from bpmpipe.campaign.design import read_design
from bpmpipe.campaign.fit import response_data
from bpmpipe.campaign.layout import (
    DERIVED_RESPONSES,
    FIT_FIGURES,
    FIT_TABLES,
    SENSITIVITY_FIGURES,
    TEST_RESPONSES,
)
from bpmpipe.campaign.optimize import (
    extreme_settings,
    planned_extreme_runs,
    planned_seeds,
    validation_settings,
)
from bpmpipe.campaign.report import (
    DISPLAY_UNITS,
    fmt,
    in_units,
    report_input_files,
    report_inputs,
    write_report,
)
from bpmpipe.campaign.tracking import campaign_status, run_table
from bpmpipe.rsm import read_model
from bpmpipe.rsm.equivalence import replicates_for_power, tost
from bpmpipe.rsm.packing import fit_with_packings
from bpmpipe.rsm.terms import model_matrix
from conftest import DEFAULT_CONFIG

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

#: the responses of a campaign of UCS tests only
UCS_RESPONSES = TEST_RESPONSES["ucs"]


def run_stages(layout, campaign, targets):
    """collect, fit, sensitivity, optimize; the validation runs at the pick; validate, report.

    Each stage is given its input and output files, as the Snakefile's rules give them.
    """
    design = read_design(layout.design)
    runs = [layout.run(run_id) for run_id in design["run_id"]]
    models = [layout.model(response) for response in campaign.responses]
    other_runs = [argument for test in campaign.other_tests for argument in
                  (f"--{test}-runs", *[layout.run(run_id, test) for run_id in design["run_id"]])]
    assert main(["collect", "--design", layout.design, "--runs", *runs, *other_runs,
                 "--out", layout.dataset]) == 0
    derived = [f"--derived={name}" for name in campaign.responses if name in DERIVED_RESPONSES]
    assert main(["fit", "--dataset", layout.dataset, "--summary", layout.fit_summary,
                 "--transform", "ucs=none", *derived]) == 0
    assert main(["sensitivity", "--dataset", layout.dataset,
                 "--summary", layout.sensitivity_summary, *derived]) == 0
    assert main(["optimize", "--design", layout.design, "--models", *models,
                 "--out", layout.optimum, "--family", layout.family,
                 *[f"--target={k}={v!r}" for k, v in targets.items()],
                 *[f"--target-sd={k}={v!r}" for k, v in campaign.target_sd.items()
                   if k in targets],
                 *[f"--diagnostic={k}={v!r}" for k, v in campaign.diagnostic.items()],
                 *[f"--validation-tolerance={k}={v!r}"
                   for k, v in campaign.validation["tolerance"].items() if k != "poisson"],
                 f"--replicates={campaign.validation['replicates']}",
                 "--extreme-replicates=2", "--validation-seeds",
                 *map(str, campaign.validation_seeds())]) == 0
    settings = validation_settings(layout.optimum)
    seeds = planned_seeds(layout.optimum)
    rng = np.random.default_rng(11)
    for seed in seeds:
        write_synthetic_run(layout.validation_run(seed), campaign, settings, seed, rng)
        for test in campaign.other_tests:
            write_synthetic_run(layout.validation_run(seed, test), campaign, settings, seed,
                                rng, test=test)
    extremes = planned_extreme_runs(layout.optimum)
    for end, seed in extremes:
        write_synthetic_run(layout.extreme_run(end, seed), campaign,
                            extreme_settings(layout.optimum, end), seed, rng)
    assert main(["validate", "--optimum", layout.optimum, "--models", *models,
                 "--seeds", *map(str, seeds), "--runs",
                 *[layout.validation_run(s) for s in seeds],
                 *[argument for test in campaign.other_tests for argument in
                   (f"--{test}-runs", *[layout.validation_run(s, test) for s in seeds])],
                 "--extreme-runs", *[layout.extreme_run(e, s) for e, s in extremes],
                 "--dataset", layout.dataset, "--out", layout.validation,
                 *[f"--tolerance={k}={v!r}" for k, v in campaign.validation["tolerance"].items()
                   if k != "poisson"]]) == 0
    assert main(["report", "--seeds", *map(str, seeds), "--inputs",
                 *report_input_files(layout, seeds, campaign.responses),
                 "--out", layout.report]) == 0


@pytest.fixture(scope="module")
def reached(tmp_path_factory):
    campaign = campaign_config(yaml.safe_load(DEFAULT_CONFIG.read_text()))
    layout = write_synthetic_campaign(tmp_path_factory.mktemp("reached") / "synthetic",
                                      campaign, failed_run="a03")
    run_stages(layout, campaign, campaign.targets)
    return campaign, layout


@pytest.fixture(scope="module")
def unreachable(tmp_path_factory):
    campaign = campaign_config(yaml.safe_load(DEFAULT_CONFIG.read_text()), ucs=4.0e8)
    layout = write_synthetic_campaign(tmp_path_factory.mktemp("unreachable") / "synthetic",
                                      campaign)
    run_stages(layout, campaign, campaign.targets)
    return campaign, layout


def every_test_campaign(root):
    """The synthetic campaign with a Brazilian and a triaxial test per design run, BTS,
    the triaxial peak and sigma_ci / UCS three more targets, in ``root``, through every
    stage; one design run's Brazilian test failed as a simulation (its UCS test did not).
    """
    config = yaml.safe_load(DEFAULT_CONFIG.read_text())
    config["design"]["tests"] = ["ucs", "bts", "triaxial"]
    config["target_sd"] |= {"bts": 1.3e6, "sigma1": 2.2e7, "ci_ratio": 0.05}
    del config["diagnostic"]["bts"]
    del config["diagnostic"]["ci_ratio"]
    campaign = campaign_config(config, bts=9.3e6, sigma1=2.4e8, ci_ratio=0.45)
    layout = write_synthetic_campaign(root, campaign, failed_bts_run="a05")
    run_stages(layout, campaign, campaign.targets)
    return campaign, layout


@pytest.fixture(scope="module")
def brazilian(tmp_path_factory):
    return every_test_campaign(tmp_path_factory.mktemp("brazilian") / "synthetic")


def test_a_brazilian_test_per_design_run_is_collected_beside_the_ucs_test(brazilian):
    _, layout = brazilian
    dataset = read_dataset(layout.dataset)
    assert json.loads(dataset.attrs["tests_json"]) == ["ucs", "bts", "triaxial"]
    assert np.all(dataset["triaxial_status"] == "done")
    assert np.all(dataset["triaxial_confining_pa"] == 1.0e7)
    assert np.all(dataset["triaxial_sigma1_peak_pa"] > dataset["ucs_pa"])
    a05 = dataset.sel(run="a05")
    assert str(a05["status"].item()) == "done" and math.isfinite(float(a05["ucs_pa"]))
    assert str(a05["bts_status"].item()) == "failed"
    assert "split at the jaws" in str(a05["bts_failure_message"].item())
    assert math.isnan(float(a05["bts_pa"]))
    done = dataset.where(dataset["bts_status"] == "done", drop=True)
    assert np.all(done["bts_steps"] == 800) and np.all(dataset["steps"] == 1000)
    assert np.all(np.isfinite(done["bts_pa"]))


def test_the_brazilian_test_is_fitted_and_its_failed_run_left_out_of_its_fit_only(brazilian):
    _, layout = brazilian
    summary = json.loads(Path(layout.fit_summary).read_text())
    assert list(summary) == ["ucs", "young", "poisson", "bts", "sigma1", "ci_ratio"]
    for response in ("ucs", "young", "poisson", "sigma1", "ci_ratio"):
        assert summary[response]["excluded_runs"] == [], response
    # sigma_ci / UCS is computed from its parts, which every dataset holds
    assert "ci_ratio" not in read_dataset(layout.dataset)
    assert summary["ci_ratio"]["variable"] == "sigma_ci_pa / ucs_pa"
    assert summary["bts"]["excluded_runs"] == [
        {"run": "a05", "reason": "bts run failed: simulation failed: the disc split at the "
                                 "jaws"}]
    assert summary["bts"]["variable"] == "bts_pa"
    assert summary["bts"]["statistics"]["r_squared"] > 0.99
    assert read_model(layout.model("bts")).response == "bts"


def test_bts_and_the_triaxial_peak_as_targets_are_hit_and_validated(brazilian):
    campaign, layout = brazilian
    optimum = json.loads(Path(layout.optimum).read_text())
    assert optimum["reachable"], optimum["message"]
    assert optimum["split"]["targets"] == {"ucs": 2.0e8, "young": 6.9e10, "bts": 9.3e6,
                                           "sigma1": 2.4e8, "ci_ratio": 0.45}
    for response, target in campaign.targets.items():
        assert optimum["predictions"][response]["mean"] == pytest.approx(target, rel=1e-3)
    validation = json.loads(Path(layout.validation).read_text())
    bts = validation["responses"]["bts"]
    assert list(bts["observed"]) == [str(s) for s in validation["seeds"]]
    assert bts["tolerance"] == 0.10 and bts["equivalence"] is not None
    assert bts["relative_error"] == pytest.approx(bts["mean"] / 9.3e6 - 1.0)
    ci_ratio = validation["responses"]["ci_ratio"]  # derived from each UCS run file
    assert ci_ratio["mean"] == pytest.approx(0.45, rel=0.05) and ci_ratio["tolerance"] == 0.10
    sigma1 = validation["responses"]["sigma1"]
    assert sigma1["tolerance"] == 0.05 and sigma1["equivalent"] is not None
    assert len(sigma1["observed"]) == len(validation["seeds"])
    for member in validation["extremes"].values():  # the extremes run the UCS test only
        assert member["observed"]["bts"] == {} and member["mean"]["bts"] is None
        assert member["mean"]["ci_ratio"] == pytest.approx(0.45, rel=0.2)  # a UCS response
    page = Path(layout.report).read_text()
    assert "<section id='response-bts'>" in page and "<section id='response-sigma1'>" in page


def test_validate_refuses_a_run_file_given_as_another_test(brazilian, tmp_path, capsys):
    campaign, layout = brazilian
    seeds = planned_seeds(layout.optimum)
    out = tmp_path / "validation.json"
    ucs_runs = [layout.validation_run(s) for s in seeds]
    code = main(["validate", "--optimum", layout.optimum,
                 "--models", *[layout.model(r) for r in campaign.responses],
                 "--seeds", *map(str, seeds), "--runs", *ucs_runs, "--bts-runs", *ucs_runs,
                 "--triaxial-runs", *[layout.validation_run(s, "triaxial") for s in seeds],
                 "--out", str(out)])
    assert code == 2
    assert "a run file of the bts test; it is of the ucs test" in capsys.readouterr().err
    assert not out.exists()


def test_progress_counts_every_test_of_every_run(brazilian):
    campaign, layout = brazilian
    table = run_table(layout.root)
    design = table[table["kind"] == "design"]
    assert sorted(design["test"].unique()) == ["bts", "triaxial", "ucs"]
    assert len(design) == 3 * len(read_design(layout.design))
    bts = design[design["test"] == "bts"].set_index("run")
    assert bts.loc["a05", "status"] == "failed"
    assert "split at the jaws" in bts.loc["a05", "reason"]
    dataset = read_dataset(layout.dataset)
    np.testing.assert_allclose(bts["bts_mpa"].drop("a05"),
                               dataset["bts_pa"].drop_sel(run="a05").to_numpy() * 1e-6,
                               rtol=1e-12)
    triaxial = design[design["test"] == "triaxial"]
    np.testing.assert_allclose(triaxial["sigma1_mpa"],
                               dataset["triaxial_sigma1_peak_pa"].to_numpy() * 1e-6, rtol=1e-12)
    assert triaxial["ucs_mpa"].isna().all()
    status = campaign_status(layout.root)
    assert status["complete"]
    assert status["runs"]["design"] == {"total": 3 * 29, "done": 3 * 29 - 1, "failed": 1,
                                        "remaining": 0, "retry": 0}
    assert list(status["failed"]) == ["a05-bts"]


def test_collect_refuses_a_run_file_of_the_wrong_test(brazilian, tmp_path, capsys):
    _, layout = brazilian
    design = read_design(layout.design)
    runs = [layout.run(run_id) for run_id in design["run_id"]]
    out = tmp_path / "campaign.nc"
    assert main(["collect", "--design", layout.design, "--runs", *runs, "--bts-runs", *runs,
                 "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert "bts run f01" in error and "a run file of the bts test; it is of the ucs test" in error
    assert not out.exists()


def test_fit_writes_tables_models_and_figures(reached):
    _, layout = reached
    for response in UCS_RESPONSES:
        for table in FIT_TABLES:
            assert Path(layout.fit_table(response, table)).stat().st_size > 0
        for figure in FIT_FIGURES:
            assert Path(layout.fit_figure(response, figure)).read_bytes()[:8] == PNG_SIGNATURE
        assert read_model(layout.model(response)).response == response
    summary = json.loads(Path(layout.fit_summary).read_text())
    assert summary["ucs"]["excluded_runs"] == [
        {"run": "a03", "reason": "run failed: simulation failed: kinetic energy diverged at "
                                 "step 812"}]
    assert summary["young"]["statistics"]["r_squared"] > 0.99
    anova = pd.read_csv(layout.fit_table("ucs", "anova"))
    assert {"sum_sq", "df", "F", "p"} <= set(anova.columns)


def test_sensitivity_finds_the_governing_factors_of_the_truth(reached):
    _, layout = reached
    for response in UCS_RESPONSES:
        for figure in SENSITIVITY_FIGURES:
            path = layout.sensitivity_figure(response, figure)
            assert Path(path).read_bytes()[:8] == PNG_SIGNATURE
    summary = json.loads(Path(layout.sensitivity_summary).read_text())
    assert summary["ucs"]["seed_paper"]["holds"]
    assert summary["young"]["seed_paper"]["found_governing"] == ["bond.effective_modulus"]
    assert summary["poisson"]["ranked_factors"][0]["factor"] == "bond.stiffness_ratio"


def test_optimum_hits_the_targets_inside_the_box(reached):
    campaign, layout = reached
    optimum = json.loads(Path(layout.optimum).read_text())
    assert optimum["reachable"]
    for response, target in campaign.targets.items():
        assert optimum["predictions"][response]["mean"] == pytest.approx(target, rel=1e-3)
        low = optimum["predictions"][response]["pi_lower"]
        assert low < target < optimum["predictions"][response]["pi_upper"]
    assert all(abs(x) <= 1.0 + 1e-9 for x in optimum["pick"]["coded"].values())
    assert len(pd.read_csv(layout.family)) == len(optimum["family"]) >= 1


def test_validation_compares_fresh_runs_with_the_prediction(reached):
    campaign, layout = reached
    validation = json.loads(Path(layout.validation).read_text())
    assert validation["validated"]
    assert validation["seeds"] == campaign.validation_seeds()
    ucs = validation["responses"]["ucs"]
    assert set(ucs) >= {"target", "predicted", "interval", "observed", "mean",
                        "relative_error", "inside_interval", "within_tolerance"}
    assert list(ucs["observed"]) == [str(s) for s in campaign.validation_seeds()]
    assert ucs["mean"] == pytest.approx(np.mean(list(ucs["observed"].values())))
    assert ucs["relative_error"] == pytest.approx(ucs["mean"] / ucs["target"] - 1.0)
    assert ucs["within_tolerance"] is True
    assert validation["responses"]["poisson"]["target"] is None


def test_validation_weighs_the_mean_against_the_packing_scatter(reached):
    """The interval of a mean of n fresh seeds, the equivalence test and the seeds its
    power needs come from the surface's fresh-seed variance, recomputed here by hand."""
    campaign, layout = reached
    validation = json.loads(Path(layout.validation).read_text())
    ucs = validation["responses"]["ucs"]
    statistics = json.loads(Path(layout.model("ucs")).read_text())["statistics"]
    sd, df = statistics["fresh_seed_sd"], statistics["fresh_seed_df"]
    assert sd == pytest.approx(math.hypot(statistics["seed_sd"],
                                          statistics["within_seed_sd"]), rel=1e-12)
    margin = 0.05 * ucs["target"]
    assert ucs["replicates_for_power"] == replicates_for_power(margin, sd, prior_df=df)
    values = np.array(list(ucs["observed"].values()))
    n = len(values)
    test = tost(values, ucs["target"], margin, prior_variance=sd**2, prior_df=df)
    for key in ("mean", "sd", "df", "p", "t_lower", "t_upper"):
        assert ucs["equivalence"][key] == pytest.approx(test[key], rel=1e-12)
    assert ucs["equivalence"]["interval"] == pytest.approx(test["interval"], rel=1e-12)
    assert ucs["equivalent"] == test["equivalent"]
    t = stats.t.ppf(0.975, df)
    low, high = ucs["mean_interval"]
    # at least the packing scatter of a mean of n, centred on the prediction
    assert (high - low) / 2 >= t * sd / math.sqrt(n) * (1 - 1e-12)
    assert (low + high) / 2 == pytest.approx(ucs["predicted"], rel=1e-9)
    half = stats.t.ppf(0.975, n - 1) * values.std(ddof=1) / math.sqrt(n)
    np.testing.assert_allclose(ucs["observed_mean_ci"], [values.mean() - half,
                                                         values.mean() + half], rtol=1e-12)
    assert ucs["target_inside_observed_ci"] == bool(abs(values.mean() - ucs["target"]) <= half)


def test_validation_runs_are_added_to_a_refit(reached):
    _, layout = reached
    validation = json.loads(Path(layout.validation).read_text())
    optimum = json.loads(Path(layout.optimum).read_text())
    dataset = read_dataset(layout.dataset)
    ucs = validation["responses"]["ucs"]
    surface = read_model(layout.model("ucs"))
    coded, values, _ = response_data(dataset, "ucs")
    seed_of = dict(zip(dataset["run"].values.astype(str), dataset["seed"].values, strict=True))
    pick = np.array([[optimum["pick"]["coded"][n] for n in surface.factors]])
    n = len(ucs["observed"])
    x = np.vstack([coded[list(surface.factors)].to_numpy(), np.repeat(pick, n, axis=0)])
    y = np.concatenate([values, list(ucs["observed"].values())])
    seeds = [seed_of[r] for r in coded.index] + [int(s) for s in ucs["observed"]]
    packed = fit_with_packings(model_matrix(x, surface.terms), y, np.array(seeds))
    assert ucs["refit"]["runs"] == len(values) + n
    assert ucs["refit"]["predicted"] == pytest.approx(
        float(model_matrix(pick, surface.terms)[0] @ packed.coefficients[:, 0]), rel=1e-12)
    assert ucs["refit"]["seed_sd"] == pytest.approx(np.sqrt(packed.seed_variance[0]))


def test_optimum_records_the_split_the_ranges_and_the_plan(reached):
    campaign, layout = reached
    optimum = json.loads(Path(layout.optimum).read_text())
    assert optimum["split"] == campaign.split()
    feasible = {row["factor"]: row for row in optimum["feasible"]}
    assert set(feasible) == set(campaign.factors)
    # the synthetic truth has no friction-angle effect on UCS or E: free
    assert feasible["bond.friction_angle"]["identified"] is False
    plan = optimum["validation_plan"]
    assert plan["seeds"] == campaign.validation_seeds()[:plan["replicates"]]
    assert plan["extreme_seeds"] == plan["seeds"][:2]
    validation = json.loads(Path(layout.validation).read_text())
    assert set(validation["extremes"]) == {"low", "high"}
    for entry in validation["extremes"].values():
        assert set(entry["observed"]["ucs"]) == {str(s) for s in plan["extreme_seeds"]}


def test_report_is_self_contained_and_names_the_failed_run(reached):
    _, layout = reached
    page = Path(layout.report).read_text()
    assert page.count("data:image/png;base64,") == 1 + len(UCS_RESPONSES) * (
        len(FIT_FIGURES) + len(SENSITIVITY_FIGURES))
    assert "<img alt='stress-strain curves'" in page
    for heading in ("Summary", "Design", "Run status", "Stress-strain curves",
                    "ANOVA", "Pareto", "Calibration", "Validation", "Provenance"):
        assert heading in page, heading
    assert "<b>a03</b>" in page and "kinetic energy diverged at step 812" in page
    assert "src='http" not in page and "src=\"http" not in page


def test_report_answers_first_in_engineering_units(reached):
    """The four questions on top, the pick in MPa/GPa/degrees; long tables collapsed,
    every table in its own scroll box; no raw SI stress outside the configuration."""
    _, layout = reached
    page = Path(layout.report).read_text()
    sections = re.findall(r"<section id='([\w-]+)'>", page)
    assert sections[0] == "answers"
    answers = page[page.index("<section id='answers'>"):page.index("</section>")]
    for question in ("What micro-parameters do I use?", "How well do they reproduce my rock?",
                     "How sure are we?", "What does the model still get wrong?"):
        assert question in answers, question
    assert "make gap" in answers and "gap/gap.html" in answers
    optimum = json.loads(Path(layout.optimum).read_text())
    natural = optimum["pick"]["natural"]
    assert f"{natural['bond.tensile_strength'] / 1e6:.4g} MPa" in answers
    assert f"{natural['bond.effective_modulus'] / 1e9:.4g} GPa" in answers
    assert f"{natural['bond.friction_angle']:.4g}°" in answers
    assert "goal met" in answers and "200 MPa" in answers
    assert page.count("<table>") == page.count("<div class='scroll'><table>")
    for collapsed in ("Design table", "Run table", "Terms eliminated", "Family of solutions"):
        assert f"<details><summary>{collapsed}" in page, collapsed
    text = re.sub(r"<pre>.*?</pre>|src='data:[^']*'", "", page, flags=re.S)
    assert not re.search(r"\d\.\d*e\+(0[6-9]|1[01])\b", text)  # e.g. 1.375e+08 (Pa)


def test_report_units_helper():
    assert fmt("bond.tensile_strength", 1.375e8) == "137.5 MPa"
    assert fmt("bond.effective_modulus", 7.5e10) == "75 GPa"
    assert fmt("ucs", 2.0e8) == "200 MPa" and fmt("young_pa", 6.9e10) == "69 GPa"
    assert fmt("bond.friction_angle", 30.0) == "30°"
    assert fmt("specimen.diameter", 0.05) == "50 mm"
    assert fmt("poisson", 0.23456) == "0.2346" and fmt("bond.stiffness_ratio", 2.5) == "2.5"
    assert fmt("ucs", None) == "-" and fmt("ucs", math.nan) == "-"
    assert fmt("bond.cohesion", 1.375e8, with_unit=False) == "137.5"
    frame = in_units(pd.DataFrame({"run": ["f01"], "bond.cohesion": [1.375e8],
                                   "coded.bond.cohesion": [-1.0], "predicted.young": [6.9e10]}))
    assert list(frame.columns) == ["run", "bond.cohesion [MPa]", "coded.bond.cohesion",
                                   "predicted.young [GPa]"]
    assert frame.iloc[0].tolist() == ["f01", pytest.approx(137.5), -1.0, pytest.approx(69.0)]
    assert set(DISPLAY_UNITS) >= {"stress", "modulus", "angle", "length"}


def test_runs_and_status_list_every_run(reached):
    campaign, layout = reached
    table = run_table(layout.root)
    extremes = planned_extreme_runs(layout.optimum)
    assert len(table) == (len(campaign.design_table()) + len(planned_seeds(layout.optimum))
                          + len(extremes))
    assert sorted(table[table["kind"] == "extreme"]["run"]) == sorted(
        f"extreme_{end}_s{seed}" for end, seed in extremes)
    assert table.set_index("run").loc["a03", "status"] == "failed"
    status = campaign_status(layout.root)
    assert status["runs"]["design"]["failed"] == 1
    assert status["runs"]["validation"] == {"total": 2, "done": 2, "failed": 0,
                                            "remaining": 0, "retry": 0}
    assert status["runs"]["extreme"]["total"] == len(extremes)
    assert status["runs"]["extreme"]["done"] == len(extremes)
    assert status["complete"]


def test_status_shows_remaining_and_retried_runs(reached, tmp_path, capsys):
    _, layout = reached
    copy = Path(shutil.copytree(layout.root, tmp_path / "copy"))
    (copy / "runs" / "f02.nc").unlink()
    (copy / "runs" / "f03.nc").unlink()
    (copy / "runs" / "f03.failed.json").write_text(json.dumps(
        {"exit_code": 137, "message": "Killed", "attempts": 1}))
    assert main(["status", str(copy)]) == 0
    text = capsys.readouterr().out
    assert "1 remaining" in text and "2 failed (1 to retry)" in text
    assert "f03: did not finish (exit 137" in text
    assert main(["runs", str(copy), "--format", "json"]) == 0
    rows = {row["run"]: row for row in json.loads(capsys.readouterr().out)}
    assert rows["f02"]["status"] == "remaining" and rows["f03"]["retry"]


def test_unreachable_targets_say_which_range_to_widen(unreachable):
    _, layout = unreachable
    optimum = json.loads(Path(layout.optimum).read_text())
    assert not optimum["reachable"]
    assert "NOT reachable" in optimum["message"]
    assert optimum["family"] == []
    widened = {w["factor"]: w["bound"] for w in optimum["widen"]}
    assert widened.get("bond.tensile_strength") == "high"
    assert all(abs(x) <= 1.0 + 1e-9 for x in optimum["pick"]["coded"].values())
    validation = json.loads(Path(layout.validation).read_text())
    assert validation["validated"] is False
    page = Path(layout.report).read_text()
    assert "Not validated" in page and "Factor ranges to widen" in page
    answers = page[page.index("<section id='answers'>"):page.index("</section>")]
    assert "None yet: the targets are not reachable" in answers
    assert "The nearest reachable point, not a solution" in answers


def test_bad_stage_input_is_exit_code_2(tmp_path, capsys):
    assert main(["collect", "--design", str(tmp_path / "design.csv"), "--runs",
                 str(tmp_path / "runs" / "f01.nc"), "--out",
                 str(tmp_path / "campaign.nc")]) == 2
    assert "design" in capsys.readouterr().err


def test_collect_reads_exactly_the_run_files_it_is_given(reached, tmp_path, capsys):
    _, layout = reached
    design = read_design(layout.design)
    runs = [layout.run(run_id) for run_id in design["run_id"]]
    out = str(tmp_path / "campaign.nc")
    assert main(["collect", "--design", layout.design, "--runs", *runs[1:],
                 "--out", out]) == 2
    assert design["run_id"].iloc[0] in capsys.readouterr().err
    assert main(["collect", "--design", layout.design, "--runs", *runs, runs[0],
                 "--out", out]) == 2
    assert "one run file per design run" in capsys.readouterr().err


def test_report_refuses_inputs_other_than_what_it_reads(reached, tmp_path, capsys):
    campaign, layout = reached
    seeds = campaign.validation_seeds()
    files = report_input_files(layout, seeds)
    assert main(["report", "--seeds", *map(str, seeds), "--inputs", *files[1:],
                 "--out", str(tmp_path / "report.html")]) == 2
    assert "exactly the files the report reads" in capsys.readouterr().err


def test_report_reads_only_its_declared_inputs(reached, tmp_path):
    """A copy of the campaign holding only the report's inputs makes the same report."""
    campaign, layout = reached
    seeds = campaign.validation_seeds()
    copy = tmp_path / "synthetic"
    for path in report_input_files(layout, seeds):
        if Path(path).exists():  # the synthetic campaign has no specimen files
            target = copy / Path(path).relative_to(layout.root)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, target)
    assert not (copy / "runs").exists()
    copied = type(layout)(copy)
    assert set(report_inputs(copied, seeds)) == set(report_inputs(layout, seeds))
    page = Path(write_report(copied, seeds, copy / "report.html")).read_text()
    assert "<b>a03</b>" in page and "kinetic energy diverged at step 812" in page
    assert page.count("data:image/png;base64,") == Path(layout.report).read_text().count(
        "data:image/png;base64,")
