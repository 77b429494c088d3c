"""The gap diagnosis' page (gap.html) on a hand-made gap.json: the verdict in words
first, the tables equal to gap.json's numbers, every reason of cannot_conclude shown,
images embedded, never "causes"."""

import copy
import io
from html.parser import HTMLParser

import pytest
from PIL import Image

from bpmpipe.gap.report import HEADLINES, SECTIONS, build_gap_report, write_gap_report


def _row(feature, z, significant, stage="toe", **more):
    return {"feature": feature, "test": feature.split(":")[0], "stage": stage,
            "lab_mean": 1.0 + z * 0.01, "model_mean": 1.0, "difference": z * 0.01,
            "var_lab": 1e-4, "var_model": 4e-5, "var_form": 1e-6, "form_from": [], "z": z,
            "df": 5.0, "p": 0.001 if significant else 0.4,
            "p_adjusted": 0.003 if significant else 0.8, "significant": significant,
            "function_of_others": False, **more}


RESULT = {
    "lab": "data/lab.yaml", "campaign": "results/tiny", "lab_tests": ["ucs", "bts"],
    "seeds": [500, 501, 502],
    "verdict": "flaws", "kind": "effect",
    "statement": "flaws best explains the gap: eta = 0.3, 90% interval 0.2 to 0.45",
    "where": {"correction": "Holm (step-down, family-wise error rate)", "alpha": 0.05,
              "rows": [_row("ucs:toe_fraction", 4.2, True),
                       _row("ucs:tangent_profile_20", -0.7, False),
                       {**_row("bts:bts_pa", 1.1, False, stage="peak"),
                        "lab_mean": 9.3e6, "model_mean": 9.0e6, "var_lab": 1e11,
                        "var_model": 4e10, "var_form": 0.0}]},
    "ranking": [{"effect": "flaws", "criterion": 12.5, "criterion_p": 0.005, "eta": 0.3,
                 "interval": [0.2, 0.45], "max_level": 1.0, "chi2": 1.2,
                 "goodness_of_fit_p": 0.6, "lead_p": None, "indistinguishable": []},
                {"effect": "heterogeneity", "criterion": 3.0, "criterion_p": 0.2,
                 "eta": 0.1, "interval": [0.0, 0.3], "max_level": 1.0, "chi2": 9.0,
                 "goodness_of_fit_p": 0.01, "lead_p": 0.01, "indistinguishable": []}],
    "pairs": [{"effect": "flaws+heterogeneity", "criterion": 12.9, "eta": [0.3, 0.02],
               "chi2": 1.0, "improvement": 0.4, "improvement_p": 0.6}],
    "indistinguishable": [],
    "tests": {"gap_p": 0.005, "chi2": 18.0, "chi2_p": 0.005, "dof": 2,
              "max_criterion_p": 0.005},
    "settings": {"features": ["ucs:toe_fraction", "ucs:tangent_profile_20"]},
    "repick": {"tried": [
        {"end": end, "varied": "bond.stiffness_ratio",
         "natural": {"bond.stiffness_ratio": ratio, "bond.cohesion": 1.7e8},
         "target_errors": {"ucs": 0.01, "young": -0.02}, "targets_hold": True,
         "chi2": chi2, "pick_chi2": 18.6, "features": ["ucs:toe_fraction"],
         "significant": ["ucs:toe_fraction"], "gap_p": 0.01, "closes": False}
        for end, ratio, chi2 in (("low", 1.5, 15.0), ("high", 3.5, 25.0))],
        "pick_chi2": 18.6, "features": ["ucs:toe_fraction"], "closes": False,
        "closing_member": None, "runs": 12, "simulated": 12,
        "criterion": "targets within the campaign's tolerance of the pick's, no "
                     "Holm-significant feature, and the attribution's gap test not "
                     "significant (alpha 0.05)"},
    "shrink": {"setting": [{"effect": "flaws", "eta": 0.3}],
               "fitted_on": "the UCS features (the other tests held out)",
               "seeds": [503, 504, 505], "retune": {"strength_factor": 1.05,
                                                    "modulus_factor": 0.98,
                                                    "target_errors": {}},
               "measured_on": ["bts:bts_pa"], "features": ["bts:bts_pa"],
               "chi2_before": 1.21, "chi2_after": 0.25, "shrink": 0.7934,
               "per_feature": [{"feature": "bts:bts_pa", "z_before": 1.1, "z_after": 0.5,
                                "difference_before": 3e5, "difference_after": 1.4e5}],
               "noise_floor_chi2": 1.0},
    "overlays": [{"test": "ucs", "file": "overlay_ucs.png", "lab_curves": 3,
                  "model_curves": 3},
                 {"test": "triaxial_10MPa", "file": None, "lab_curves": 0,
                  "model_curves": 3,
                  "reason": "the lab data hold no curve of this test: nothing to overlay"}],
    "cannot_conclude": [
        {"feature": "ucs:sigma_ci_pa", "reason": "absent from the lab data"},
        {"feature": "bts:bts_pa", "reason": "no signature of the library holds this "
                                             "feature: it is compared, not attributed"},
        {"what": "pairs", "reason": "fitted as the sum of the singles' signatures"}],
}


class Page(HTMLParser):
    """The page's text per section id, its tables (rows of cell texts) per section,
    and the sources of its images."""

    def __init__(self, text):
        super().__init__()
        self.section, self.text, self.tables, self.images = None, {}, {}, []
        self.verdict, self._in_verdict, self._row, self._cell = "", False, None, None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "section":
            self.section = attrs["id"]
        elif tag == "table":
            self.tables.setdefault(self.section, []).append([])
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th"):
            self._cell = ""
        elif tag == "img":
            self.images.append(attrs["src"])
        elif tag == "p" and attrs.get("class") == "verdict":
            self._in_verdict = True

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self._row.append(self._cell.strip())
            self._cell = None
        elif tag == "tr":
            self.tables[self.section][-1].append(self._row)
        elif tag == "p":
            self._in_verdict = False

    def handle_data(self, data):
        self.text[self.section] = self.text.get(self.section, "") + data
        if self._cell is not None:
            self._cell += data
        if self._in_verdict:
            self.verdict += data


def _png(path):
    buffer = io.BytesIO()
    Image.new("RGB", (40, 20), "white").save(buffer, format="PNG")
    path.write_bytes(buffer.getvalue())


@pytest.fixture
def folder(tmp_path):
    _png(tmp_path / "gap_map.png")
    _png(tmp_path / "overlay_ucs.png")
    return tmp_path


def test_the_page_says_the_verdict_in_words_first(folder):
    page = Page(build_gap_report(RESULT, folder))
    order = [s for s in SECTIONS if s in page.text]
    assert order[0] == "answer" and order == [s for s in SECTIONS if s in order]
    assert "best explain" in page.verdict and "flaws" in page.verdict
    assert "causes" not in " ".join(page.text.values()).lower()
    answer = page.text["answer"]
    # how sure: the numbers of gap.json, in words
    assert "1 of them departing significantly" in answer and "ucs:toe_fraction" in answer
    assert "p = 0.005" in answer and "0.2 to 0.45" in answer


def test_the_feature_table_is_gap_json(folder):
    page = Page(build_gap_report(RESULT, folder))
    (table,) = page.tables["features"]
    head, *rows = table
    rows = [dict(zip(head, r, strict=True)) for r in rows]
    where = RESULT["where"]["rows"]
    assert [r["feature"] for r in rows] == [r["feature"] for r in where]
    assert [r["z"] for r in rows] == [f"{r['z']:+.2f}" for r in where]
    assert [r["significant after Holm"] for r in rows] == \
        ["yes" if r["significant"] else "no" for r in where]
    # engineering units and the uncertainty of the mean: 9.3 MPa +- sqrt(1e11) Pa
    assert rows[2]["lab mean ± sd of the mean"] == "9.3 MPa ± 0.3162 MPa"
    assert rows[2]["used to name a mechanism"].startswith("no")
    assert rows[0]["used to name a mechanism"] == "yes"


def test_the_ranking_repick_and_shrink_are_gap_json(folder):
    page = Page(build_gap_report(RESULT, folder))
    head, *rows = page.tables["ranking"][0]
    rows = [dict(zip(head, r, strict=True)) for r in rows]
    assert [r["effect"] for r in rows] == ["flaws", "heterogeneity"]
    assert rows[0]["90% interval"] == "0.2 to 0.45" and rows[0]["eta"] == "0.3"
    head, *rows = page.tables["repick"][0]
    assert [dict(zip(head, r, strict=True))["closes the gap"] for r in rows] == ["no", "no"]
    assert "12 runs" in page.text["repick"]
    shrink = page.text["shrink"]
    assert "1.21" in shrink and "0.25" in shrink and "79 %" in shrink
    assert "noise floor" in shrink and "ratio of noise" not in shrink


def test_a_shrink_on_tests_without_a_gap_is_called_noise(folder):
    import copy

    result = copy.deepcopy(RESULT)
    result["shrink"].update({"chi2_before": 0.32, "chi2_after": 0.58, "shrink": -0.84,
                             "held_out_gap": False,
                             "overall": {"features": ["ucs:toe_fraction", "bts:bts_pa"],
                                         "chi2_before": 20.1, "chi2_after": 2.3,
                                         "shrink": 0.8856}})
    shrink = Page(build_gap_report(result, folder)).text["shrink"]
    assert "ratio of noise" in shrink and "Over all 2 diagnostic features" in shrink
    assert "89 %" in shrink


def test_the_runner_up_shrink_stands_beside_the_named_one(folder):
    import copy

    result = copy.deepcopy(RESULT)
    result["runner_up_shrink"] = {**copy.deepcopy(RESULT["shrink"]), "effect": "heterogeneity",
                                  "setting": [{"effect": "heterogeneity", "eta": 0.4}],
                                  "chi2_after": 0.9, "shrink": 0.2562}
    shrink = Page(build_gap_report(result, folder)).text["shrink"]
    assert "runner-up, heterogeneity at eta = 0.4" in shrink and "26 %" in shrink
    result["runner_up_shrink"] = {"effect": "heterogeneity",
                                  "reason": "the fitted level is 0 on the fitting features"}
    shrink = Page(build_gap_report(result, folder)).text["shrink"]
    assert "heterogeneity, was not re-run: the fitted level is 0" in shrink


def test_every_reason_is_shown_and_images_are_embedded(folder):
    path = write_gap_report(RESULT, folder)
    assert sorted(p.name for p in folder.iterdir()) == ["gap.html", "gap_map.png",
                                                        "overlay_ucs.png"]
    page = Page(path.read_text())
    for entry in RESULT["cannot_conclude"]:
        assert entry["reason"] in page.text["cannot-conclude"]
    assert "no curve of this test" in page.text["overlays"]
    assert len(page.images) == 2
    assert all(src.startswith("data:image/png;base64,") for src in page.images)


@pytest.mark.parametrize("kind, verdict", [("none", "none"), ("unexplained", "unexplained"),
                                           ("pair", "flaws+heterogeneity"),
                                           ("repick", "repick"),
                                           ("cannot conclude", "cannot conclude")])
def test_each_kind_of_verdict_has_its_headline(folder, kind, verdict):
    result = copy.deepcopy(RESULT)
    result.update(kind=kind, verdict=verdict, statement="")
    if kind == "repick":
        result["repick"].update(closes=True, closing_member="low")
        result["repick"]["tried"][0]["closes"] = True
    page = Page(build_gap_report(result, folder))
    expected = HEADLINES[kind].split(":")[0].split("<")[0]
    assert page.verdict.startswith(expected.format(effects="")[:40])
    assert "causes" not in " ".join(page.text.values()).lower()
    if kind == "repick":
        assert "low end" in page.text["answer"]
