"""`snakemake --lint` on the workflow (CI profile and configuration): no warning but the
justified ones.

Part of ``make test`` (a few seconds).  Each allowed warning has its reason here, and the
rule it is about must carry the marker comment that points to the justification
(workflow/rules/common.smk) on the line above its definition.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

from conftest import copy_workflow

SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")

#: lint title -> why it is accepted (and the marker comment the rule must carry)
ALLOWED = {
    "Specify a conda environment or container for each rule.": (
        "every rule runs the bpmpipe package of the environment that runs Snakemake "
        "(`make setup`, pyproject.toml); a conda env or container per rule would be an "
        "untested second copy of it, and a container's MPI would not match a cluster's",
        "# lint: software is the bpmpipe environment (common.smk)",
    ),
}

HEADER = re.compile(r"^Lints for (?P<kind>rule|snakefile) (?P<name>\S+)"
                    r"(?: \(line (?P<line>\d+), (?P<file>[^)]+)\))?:$")
ITEM = re.compile(r"^    \* (?P<title>.+):$")


def lints(root):
    """(kind, name, line, file, title) of every lint `snakemake --lint` prints."""
    result = subprocess.run([SNAKEMAKE, "--lint", "--workflow-profile", "profiles/ci"],
                            cwd=root, capture_output=True, text=True, timeout=300,
                            env=os.environ | {"PYTHONWARNINGS": "ignore"})
    text = result.stdout + result.stderr
    assert "Error" not in text and "Traceback" not in text, text[-3000:]
    found, current = [], None
    for line in text.splitlines():
        if match := HEADER.match(line):
            current = match.groupdict()
        elif (match := ITEM.match(line)) and current is not None:
            found.append((current["kind"], current["name"], current["line"],
                          current["file"], match["title"]))
    assert result.returncode == (1 if found else 0), text[-3000:]
    return found


def test_lint_has_only_justified_warnings(tmp_path):
    root = copy_workflow(tmp_path / "workflow")
    found = lints(root)
    unjustified = [entry for entry in found if entry[-1] not in ALLOWED]
    assert not unjustified, unjustified
    for kind, name, line, file, title in found:
        assert kind == "rule", (name, title)
        marker = ALLOWED[title][1]
        lines = Path(file).read_text().splitlines()
        definition = int(line) - 1
        assert re.match(rf"(rule|checkpoint) {name}:", lines[definition]), (file, line)
        assert lines[definition - 1] == marker, (
            f"rule {name} ({file}:{line}) has lint {title!r} without the marker {marker!r}")
