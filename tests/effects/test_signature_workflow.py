"""``snakemake signatures`` plans one base job, one job per (effect, level) and one
job per effect that gathers its levels from the cached runs, with each effect's default
levels and the config's tests (a dry run of a copy of the workflow)."""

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


def test_the_signatures_target_plans_every_effect(tmp_path):
    for name in ("Snakefile", "workflow", "config", "profiles"):
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, tmp_path / name)
        else:
            shutil.copy2(source, tmp_path / name)
    result = subprocess.run([SNAKEMAKE, "-n", "-p", "signatures"], cwd=tmp_path,
                            capture_output=True, text=True, timeout=300,
                            env=os.environ | {"PYTHONWARNINGS": "ignore"})
    text = result.stdout + result.stderr
    assert result.returncode == 0, text[-3000:]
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
