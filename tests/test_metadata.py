"""Project metadata: one version, a valid citation file, a changelog, the README table
row of the default UCS test made from the responses."""

import re
import tomllib
from pathlib import Path

import yaml

import bpmpipe
from bpmpipe.figures import table_row

ROOT = Path(__file__).resolve().parents[1]


def test_version_has_one_source():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in project["project"]
    assert project["project"]["dynamic"] == ["version"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {
        "attr": "bpmpipe.__version__"}
    assert re.fullmatch(r"\d+\.\d+\.\d+(\.dev\d+|rc\d+)?", bpmpipe.__version__)


def test_citation_file_cites_the_model_and_the_method():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0"
    assert cff["type"] == "software" and cff["license"] == "MIT"
    assert {"title", "authors", "message"} <= set(cff)
    dois = {ref["doi"] for ref in cff["references"]}
    assert dois == {"10.1016/j.ijrmms.2004.09.011", "10.1016/j.ijrmms.2007.01.004"}


def test_changelog_and_license():
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert "## [Unreleased]" in changelog
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")


def test_readme_table_row_of_ucs_responses():
    responses = {"ucs_pa": 134.4e6, "young_pa": 35.81e9, "young_secant_pa": 35.46e9,
                 "poisson": 0.2441, "strain_at_peak": 0.0039403, "breaks_tension": 793,
                 "breaks_shear": 126, "steps": 44120}
    assert table_row(responses) == ("| 134.4 MPa | 35.8 GPa | 35.5 GPa | 0.244 | 3.94e-3 "
                                    "| 793 / 126 | 44,120 |")
