"""A synthetic campaign folder: a real design table and run files from a known truth.

The responses are quadratics in the coded factors plus seeded noise, the curves a linear
rise to the peak and a linear drop, so every stage after ``simulate`` can be tested
without the DEM.
"""

import numpy as np
import yaml

from bpmpipe.campaign.config import validate_config
from bpmpipe.campaign.design import unit_levels_of, write_design
from bpmpipe.campaign.layout import CampaignLayout
from bpmpipe.campaign.simulate import write_failed_run
from bpmpipe.data.provenance import provenance
from bpmpipe.data.runfile import write_run
from bpmpipe.doe.coding import to_coded
from bpmpipe.params import resolve
from conftest import SCHEMA

#: relative noise of the synthetic responses
NOISE = 0.004

#: samples of a synthetic curve
CURVE_SAMPLES = 60


def truth(coded):
    """UCS [Pa], E [Pa] and Poisson's ratio at coded settings x (rows), factors in config order.

    UCS rises with tensile strength and cohesion, E with the bond modulus and falls with
    the stiffness ratio, Poisson's ratio rises with the stiffness ratio.
    """
    x = np.atleast_2d(coded)
    ucs = 2.0e8 + 3.0e7 * x[:, 0] + 1.5e7 * x[:, 1] + 4.0e6 * x[:, 0] * x[:, 1] \
        - 3.0e6 * x[:, 0] ** 2
    young = 6.9e10 + 1.2e10 * x[:, 2] - 3.0e9 * x[:, 4] + 1.0e9 * x[:, 2] ** 2
    poisson = 0.24 + 0.02 * x[:, 4] - 0.004 * x[:, 3]
    return ucs, young, poisson


def campaign_config(default_config, **targets):
    """The default campaign, small: 2 centre runs, 2 validation seeds, own name."""
    config = default_config
    config["campaign"] = "synthetic"
    config["design"]["center_points"] = 3
    config["validation"]["replicates"] = 2
    config["targets"].update(targets)
    return validate_config(config, SCHEMA)


def write_synthetic_run(path, campaign, settings, seed, rng):
    """A run file at natural ``settings`` on packing ``seed``, responses from :func:`truth`."""
    levels = campaign_levels(campaign)
    coded = np.array([to_coded(settings[name], *levels[name]) for name in campaign.factors])
    ucs, young, poisson = (float(v[0]) * (1.0 + NOISE * rng.standard_normal())
                           for v in truth(coded))
    params = resolve(overrides=list(settings.items()) + [("specimen.seed", seed)],
                     base=campaign.physics)
    peak = ucs / young
    strain = np.linspace(0.0, 1.4 * peak, CURVE_SAMPLES)
    stress = np.where(strain <= peak, young * strain, ucs - 2.0 * young * (strain - peak))
    curves = {"step": np.arange(CURVE_SAMPLES), "time": 1e-6 * np.arange(CURVE_SAMPLES),
              "axial_strain": strain, "lateral_strain": -poisson * strain,
              "axial_stress": stress, "breaks_tension": np.zeros(CURVE_SAMPLES),
              "breaks_shear": np.zeros(CURVE_SAMPLES)}
    responses = {"ucs_pa": ucs, "young_pa": young, "young_secant_pa": 0.98 * young,
                 "poisson": poisson, "strain_at_peak": peak, "breaks_tension": 10,
                 "breaks_shear": 3, "particles": 500, "bonds": 1100, "steps": 1000,
                 "wall_s": 1.5, "timestep_s": 1e-7, "toe_fraction": 0.0}
    breaks = {"step": np.zeros(0, dtype=np.int64), "mode": np.zeros(0, dtype=np.int8),
              "gid_a": np.zeros(0, dtype=np.int64), "gid_b": np.zeros(0, dtype=np.int64),
              "position": np.zeros((0, 3))}
    write_run(path, curves=curves, responses=responses, params=params,
              provenance=provenance(params, seed=seed), breaks=breaks)


def campaign_levels(campaign):
    """Natural values at coded -1/+1 of each factor of a campaign's design."""
    return unit_levels_of(campaign.design_table())


def write_synthetic_campaign(root, campaign, *, failed_run=None, seed=7):
    """Design table, campaign record and a run file per design run in ``root``.

    ``failed_run`` (a run id) gets a failure run file instead, as a simulation that
    failed with exit code 3.
    """
    layout = CampaignLayout(root)
    design = campaign.design_table()
    write_design(design, layout.design)
    layout.root.joinpath("config").mkdir(parents=True, exist_ok=True)
    layout.root.joinpath("config", "campaign.yaml").write_text(yaml.safe_dump(campaign.config))
    rng = np.random.default_rng(seed)
    for _, row in design.iterrows():
        settings = {name: float(row[name]) for name in campaign.factors}
        if row["run_id"] == failed_run:
            params = resolve(overrides=list(settings.items()) +
                             [("specimen.seed", int(row["seed"]))], base=campaign.physics)
            write_failed_run(layout.run(row["run_id"]), params=params, seed=int(row["seed"]),
                             ranks=1, exit_code=3,
                             message="simulation failed: kinetic energy diverged at step 812")
        else:
            write_synthetic_run(layout.run(row["run_id"]), campaign, settings,
                                int(row["seed"]), rng)
    return layout
