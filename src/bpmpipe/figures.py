"""The README's figures of the default UCS test, made by a command (``make figures``).

Runs ``bpmpipe ucs --json`` with every parameter at its default (the command a user
types), writes

* ``docs/figures/default_ucs.json``: the responses, the command and where they came
  from (bpmpipe version, git commit, date);
* ``docs/img/default_ucs.png``: the stress-strain curve with the cumulative breaks;

and prints the Markdown table row of the README's "default UCS test" section::

    python -m bpmpipe.figures [--root DIR]

The test's status lines go to stderr as it runs (a few minutes on one core).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from datetime import UTC, datetime
from pathlib import Path

import bpmpipe
from bpmpipe.data.atomic import write_text_atomic
from bpmpipe.data.provenance import git_commit

#: the README table's header, in the order of :func:`table_row`'s cells
TABLE_HEADER = ("| UCS | E (tangent 40–60 %) | E (secant 50 %) | ν | strain at peak | "
                "breaks (tension / shear) | steps |\n|---|---|---|---|---|---|---|")
JSON_PATH = Path("docs/figures/default_ucs.json")
PNG_PATH = Path("docs/img/default_ucs.png")


def table_row(r: dict) -> str:
    """The README table row of a UCS test's responses (``bpmpipe ucs --json``)."""
    mantissa, exponent = f"{r['strain_at_peak']:.2e}".split("e")
    cells = [
        f"{r['ucs_pa'] / 1e6:.1f} MPa",
        f"{r['young_pa'] / 1e9:.1f} GPa",
        f"{r['young_secant_pa'] / 1e9:.1f} GPa",
        f"{r['poisson']:.3f}",
        f"{mantissa}e{int(exponent)}",
        f"{r['breaks_tension']} / {r['breaks_shear']}",
        f"{r['steps']:,}",
    ]
    return "| " + " | ".join(cells) + " |"


def run_default_ucs(png: Path) -> tuple[list[str], dict]:
    """Run the default UCS test through the command line; its command and responses."""
    with tempfile.TemporaryDirectory() as tmp:
        command = ["bpmpipe", "ucs", "--json", "--plot", str(png),
                   "--out", str(Path(tmp) / "run.nc")]
        done = subprocess.run([sys.executable, "-m", *command], stdout=subprocess.PIPE,
                              text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"bpmpipe ucs failed (exit code {done.returncode})")
    lines = [line for line in done.stdout.splitlines() if line.strip()]
    return command, json.loads(lines[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bpmpipe.figures",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--root", type=Path, default=Path("."),
                        help="project folder holding docs/ (default: the current one)")
    args = parser.parse_args(argv)
    png = args.root / PNG_PATH
    png.parent.mkdir(parents=True, exist_ok=True)
    commit = git_commit()  # before the run: its outputs are tracked files
    command, responses = run_default_ucs(png)
    record = {
        "command": " ".join(command[:2] + ["--json"]),
        "bpmpipe_version": bpmpipe.__version__,
        "git_commit": commit,
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "responses": responses,
        "table_row": table_row(responses),
    }
    write_text_atomic(args.root / JSON_PATH, json.dumps(record, indent=2) + "\n")
    print(TABLE_HEADER)
    print(record["table_row"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
