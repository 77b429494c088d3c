"""Resolution convergence: the intervals against their closed forms, the statement, and
``bpmpipe convergence`` end to end on tiny specimens."""

import json
import math

import numpy as np
import pytest
import yaml
from scipy import stats

from bpmpipe.campaign.convergence import (
    HOLD_BAND,
    mean_interval,
    relative_change,
    summarize,
)
from bpmpipe.cli.main import main
from bpmpipe.errors import InputError


def test_mean_interval_is_the_t_interval():
    x = [1.0, 2.0, 4.0, 7.0]
    mean, sd, (lo, hi) = mean_interval(x, 0.95)
    expected = stats.t.interval(0.95, 3, loc=np.mean(x), scale=stats.sem(x))
    assert mean == pytest.approx(3.5)
    assert sd == pytest.approx(np.std(x, ddof=1))
    assert (lo, hi) == pytest.approx(expected, rel=1e-12)


def test_relative_change_without_scatter_is_exact():
    change, interval = relative_change([100.0, 100.0], [110.0, 110.0])
    assert change == pytest.approx(0.10)
    assert interval == pytest.approx((0.10, 0.10))


def test_relative_change_interval_is_the_delta_method_with_welch_df():
    ref, other = np.array([100.0, 104.0, 96.0]), np.array([90.0, 95.0, 100.0, 91.0])
    change, (lo, hi) = relative_change(ref, other, 0.95)
    q = other.mean() / ref.mean()
    a = other.var(ddof=1) / 4 / ref.mean() ** 2
    b = q**2 * ref.var(ddof=1) / 3 / ref.mean() ** 2
    df = (a + b) ** 2 / (a**2 / 3 + b**2 / 2)
    half = stats.t.ppf(0.975, df) * math.sqrt(a + b)
    assert change == pytest.approx(q - 1)
    assert (lo, hi) == pytest.approx((q - 1 - half, q - 1 + half), rel=1e-12)


def _runs(scale_at_20):
    runs = []
    for resolution, scale in ((13.5, 1.0), (20.0, scale_at_20)):
        for k, noise in enumerate((-0.01, 0.0, 0.01)):
            runs.append({"resolution": resolution, "seed": k,
                         "ucs_pa": 1.0e8 * scale * (1 + noise), "young_pa": 3.0e10,
                         "poisson": 0.25 * (1 + noise), "bts_pa": 1.0e7 * (1 + noise)})
    return runs


def test_summary_says_where_the_calibration_holds():
    held = summarize(_runs(1.0), 13.5)
    assert held["holds_at"] == [13.5, 20.0]
    assert held["table"]["20"]["ucs"]["change"] == pytest.approx(0.0, abs=1e-12)
    moved = summarize(_runs(1.0 + 2 * HOLD_BAND), 13.5)
    assert moved["holds_at"] == [13.5]
    assert "+16.0%" in moved["statement"]
    with pytest.raises(InputError, match="calibration resolution 10"):
        summarize(_runs(1.0), 10.0)


@pytest.fixture()
def tiny_campaign(tmp_path):
    root = tmp_path / "c"
    (root / "config").mkdir(parents=True)
    # tiny and fast: a short relaxation and a 15x faster loading than the default
    physics = {"specimen": {"resolution": 6.0},
               "test": {"progress_every": 0, "relax_steps": 200, "strain_per_transit": 1e-3,
                        "sample_every": 10}}
    (root / "config" / "physics.yaml").write_text(yaml.safe_dump(physics))
    (root / "optimum.json").write_text(json.dumps(
        {"reachable": True, "pick": {"natural": {"bond.tensile_strength": 1.5e8},
                                     "coded": {}}}))
    (root / "design.csv").write_text("run_id,seed\nr1,1\nr2,4\n")
    return root


def test_convergence_command_end_to_end(tiny_campaign, capsys):
    out = tiny_campaign / "conv" / "c.json"
    assert main(["convergence", "--campaign", str(tiny_campaign), "--resolutions", "6,6.5",
                 "--seeds", "2", "--out", str(out), "--quiet"]) == 0
    result = json.loads(out.read_text())
    assert result["seeds"] == [5, 6]  # after the design's seeds
    assert result["calibration_resolution"] == 6.0
    assert len(result["runs"]) == 4
    for run in result["runs"]:
        assert run["ucs_pa"] > 0 and run["bts_pa"] > 0 and run["young_pa"] > 0
    assert set(result["table"]) == {"6", "6.5"}
    assert out.with_suffix(".png").stat().st_size > 0
    assert "Calibrated at resolution 6" in capsys.readouterr().out


def test_convergence_refuses_bad_input(tiny_campaign, tmp_path, capsys):
    assert main(["convergence", "--campaign", str(tiny_campaign), "--resolutions",
                 "6,x"]) == 2
    assert "--resolutions" in capsys.readouterr().err
    assert main(["convergence", "--campaign", str(tiny_campaign), "--resolutions",
                 "6.5,7"]) == 2
    assert "calibration resolution 6" in capsys.readouterr().err
    assert main(["convergence", "--campaign", str(tmp_path / "none")]) == 2
    assert not (tiny_campaign / "convergence").exists()
