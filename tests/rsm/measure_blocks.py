"""Coverage and width of fresh-seed 95 % intervals by design.blocks (docs/campaign.md).

The measurement behind the default ``design.blocks: 1``: 4000 synthetic campaigns per
case on the default design (half fraction, 6 centre runs), with seed-to-seed and
within-seed sd like the default campaign's (UCS 4.0 / 5.1 MPa, E 1.0 / 0.38 GPa),
fitted with the packing as a random effect; beside it the coverage of the OLS interval
(residual variance only) on the same data.  Not a test (no ``test_`` prefix).
Run: ``PYTHONPATH=src .venv/bin/python tests/rsm/measure_blocks.py`` (~2 s).
"""

import numpy as np
from scipy import stats

from bpmpipe.doe import assign_seeds, central_composite
from bpmpipe.rsm.packing import fit_with_packings
from bpmpipe.rsm.terms import model_matrix, quadratic_terms

FACTORS = {f"x{i}": (0.0, 1.0) for i in range(5)}
TERMS = quadratic_terms(5)
SCATTER = (("ucs", 4.0, 5.1), ("young", 1.0, 0.38))
N_SETS = 4000


def measure(blocks, seed_sd, within_sd, rng):
    """(fresh-seed coverage, OLS coverage, median half-width, median df) at one point."""
    table = assign_seeds(central_composite(FACTORS, fraction="half", center_points=6,
                                           levels="axial"), 1, True, blocks)
    x = model_matrix(table[[f"coded.{name}" for name in FACTORS]].to_numpy(), TERMS)
    beta = rng.normal(0.0, 3.0, len(TERMS))
    seeds = table["seed"].to_numpy()
    packing = np.searchsorted(np.unique(seeds), seeds)
    offsets = rng.normal(0.0, seed_sd, (packing.max() + 1, N_SETS))
    y = (x @ beta)[:, None] + offsets[packing] + rng.normal(0.0, within_sd, (len(x), N_SETS))
    fit = fit_with_packings(x, y, seeds)
    row = model_matrix(rng.uniform(-1.0, 1.0, (1, 5)), TERMS)
    fresh = (row @ beta)[:, None] + rng.normal(0.0, seed_sd, (1, N_SETS)) \
        + rng.normal(0.0, within_sd, (1, N_SETS))
    mean, half = fit.interval(row, 0.95)
    n, p = x.shape
    b = np.linalg.pinv(x) @ y
    scale = np.sum((y - x @ b) ** 2, axis=0) / (n - p)
    leverage = float((row @ np.linalg.inv(x.T @ x) @ row.T)[0, 0])
    ols_half = stats.t.ppf(0.975, n - p) * np.sqrt(scale * (1.0 + leverage))
    return (float(np.mean(np.abs(fresh - mean) <= half)),
            float(np.mean(np.abs(fresh - row @ b) <= ols_half)),
            float(np.median(half)), float(np.median(fit.fresh_df)))


def main():
    rng = np.random.default_rng(1)
    print("blocks response coverage(fresh) coverage(OLS) median-half-width median-df")
    for blocks in (1, 2, 3):
        for response, seed_sd, within_sd in SCATTER:
            fresh, ols, half, df = measure(blocks, seed_sd, within_sd, rng)
            print(f"{blocks} {response} {fresh:.3f} {ols:.3f} {half:.2f} {df:.1f}")


if __name__ == "__main__":
    main()
