"""``snakemake signatures`` plans one base job, one job per (effect, level) and one
job per effect that gathers its levels from the cached runs, with each effect's default
levels and the config's tests, and one job per measured interaction (dry runs of a copy
of the workflow)."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from bpmpipe.effects.registry import EFFECTS
from bpmpipe.effects.runs import default_levels

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")


def _dry_run(folder, target):
    """The text of ``snakemake -n -p target`` on a copy of the workflow in ``folder``."""
    result = subprocess.run([SNAKEMAKE, "-n", "-p", target], cwd=folder,
                            capture_output=True, text=True, timeout=300,
                            env=os.environ | {"PYTHONWARNINGS": "ignore"})
    text = result.stdout + result.stderr
    assert result.returncode == 0, text[-3000:]
    return text


def _copy_workflow(folder):
    for name in ("Snakefile", "workflow", "config", "profiles"):
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, folder / name)
        else:
            shutil.copy2(source, folder / name)


def test_the_signatures_target_plans_every_effect(tmp_path):
    _copy_workflow(tmp_path)
    text = _dry_run(tmp_path, "signatures")
    assert "bpmpipe effect interaction" not in text  # none unless the config asks
    commands = re.findall(r"bpmpipe effect (?:signature|base) .*", text)
    base = [c for c in commands if c.startswith("bpmpipe effect base")]
    assert len(base) == 1 and "--seeds 5" in base[0]
    assert "--tests ucs,bts,triaxial:1.0e+7" in base[0]
    for name in EFFECTS:
        levels = [repr(v) for v in default_levels(name)]
        planned = [c for c in commands if f"--effect {name} " in c]
        assert len(planned) == len(levels) + 1, (name, commands)
        gather = [c for c in planned if f"signatures/{name}.nc" in c]
        assert len(gather) == 1 and f"--levels {','.join(levels)} " in gather[0]
        for level in levels:
            (one,) = [c for c in planned if f"--levels {level} " in c]
            assert f"signatures/levels/{name}/eta_{level}.nc" in one
            # every level job reads and writes the runs of the signatures folder
            assert re.search(r"--cache \S*signatures ", one), one


def test_a_measured_interaction_is_planned_at_the_singles_middle_levels(tmp_path):
    """``signatures.interactions: [heterogeneity+flaws]``: one job, effects in name
    order, at each effect's default level nearest half its largest (the levels its
    signature runs, so their single runs are shared), written where the diagnosis and
    the benchmark read the library (their jobs wait for it)."""
    import yaml

    _copy_workflow(tmp_path)
    path = tmp_path / "config" / "config.yaml"
    config = yaml.safe_load(path.read_text())
    config.setdefault("signatures", {})["interactions"] = ["heterogeneity+flaws"]
    path.write_text(yaml.safe_dump(config))
    # the benchmark's plan needs the whole library, so one dry run shows both
    text = _dry_run(tmp_path, "gap_benchmark_plan")
    (job,) = re.findall(r"bpmpipe effect interaction .*", text)
    half = [min(default_levels(n), key=lambda v, n=n: abs(v - 0.5 * default_levels(n)[-1]))
            for n in ("flaws", "heterogeneity")]
    assert f"--effects flaws,heterogeneity --levels {half[0]!r},{half[1]!r} " in job
    assert "signatures/flaws+heterogeneity.nc" in job
    for name, level in zip(("flaws", "heterogeneity"), half, strict=True):
        assert f"signatures/levels/{name}/eta_{level!r}.nc" in text
    assert "bpmpipe gap-benchmark --plan-only" in text
