"""A synthetic campaign folder: a real design table and run files from a known truth.

The responses are quadratics in the coded factors plus seeded noise, the curves a linear
rise to the peak and a linear drop, so every stage after ``simulate`` can be tested
without the DEM.
"""

from pathlib import Path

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


def bts_truth(coded):
    """BTS [Pa] at coded settings x (rows): rises with the tensile strength and, less, with
    the friction angle, so that with UCS and E it pins a third direction of the factors."""
    x = np.atleast_2d(coded)
    return 9.3e6 + 2.5e6 * x[:, 0] + 0.3e6 * x[:, 1] + 1.2e6 * x[:, 3] - 0.2e6 * x[:, 0] ** 2


def campaign_config(default_config, **targets):
    """The default campaign, small: 2 centre runs, 2 validation seeds, own name."""
    config = default_config
    config["campaign"] = "synthetic"
    config["design"]["center_points"] = 3
    config["validation"]["replicates"] = 2
    config["targets"].update(targets)
    return validate_config(config, SCHEMA)


def ci_ratio_truth(coded):
    """sigma_ci / UCS at coded settings x (rows): falls with the tensile strength, rises
    with the stiffness ratio."""
    x = np.atleast_2d(coded)
    return 0.45 - 0.02 * x[:, 0] + 0.04 * x[:, 4]


def sigma1_truth(coded):
    """Peak axial stress [Pa] of the triaxial test at sigma_3 = 10 MPa: the UCS plus a
    strengthening that rises with the friction angle (Mohr-Coulomb, k = 3 to 5)."""
    x = np.atleast_2d(coded)
    return truth(x)[0] + 1.0e7 * (4.0 + 1.0 * x[:, 3])


def write_synthetic_run(path, campaign, settings, seed, rng, test="ucs"):
    """A run file at natural ``settings`` on packing ``seed``, responses from :func:`truth`
    (a UCS test), :func:`bts_truth` (``test="bts"``) or :func:`sigma1_truth`
    (``test="triaxial"``)."""
    levels = campaign_levels(campaign)
    coded = np.array([to_coded(settings[name], *levels[name]) for name in campaign.factors])
    if test == "bts":
        write_synthetic_bts_run(path, campaign, settings, seed, rng, coded)
        return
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
                 "wall_s": 1.5, "timestep_s": 1e-7, "toe_fraction": 0.0,
                 "sigma_ci_pa": ucs * float(ci_ratio_truth(coded)[0])
                 * (1.0 + NOISE * rng.standard_normal())}
    if test == "triaxial":
        sigma1 = float(sigma1_truth(coded)[0]) * (1.0 + NOISE * rng.standard_normal())
        responses = {key: value for key, value in responses.items() if key != "ucs_pa"}
        responses |= {"confining_pa": 1.0e7, "sigma1_peak_pa": sigma1,
                      "deviator_peak_pa": sigma1 - 1.0e7, "steps": 1200}
    breaks = {"step": np.zeros(0, dtype=np.int64), "mode": np.zeros(0, dtype=np.int8),
              "gid_a": np.zeros(0, dtype=np.int64), "gid_b": np.zeros(0, dtype=np.int64),
              "position": np.zeros((0, 3))}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    write_run(path, curves=curves, responses=responses, params=params,
              provenance=provenance(params, seed=seed), breaks=breaks, test=test)


def write_synthetic_bts_run(path, campaign, settings, seed, rng, coded):
    """A Brazilian run file: BTS from :func:`bts_truth` with noise, a linear load curve."""
    bts = float(bts_truth(coded)[0]) * (1.0 + NOISE * rng.standard_normal())
    params = resolve(overrides=list(settings.items()) + [("specimen.seed", seed),
                                                         ("specimen.shape", "disc")],
                     base=campaign.physics)
    peak_load = bts * np.pi * 0.05 * 0.025 / 2.0
    strain = np.linspace(0.0, 2e-3, CURVE_SAMPLES)
    curves = {"step": np.arange(CURVE_SAMPLES), "time": 1e-6 * np.arange(CURVE_SAMPLES),
              "diametral_strain": strain, "load": peak_load * strain / strain[-1],
              "breaks_tension": np.zeros(CURVE_SAMPLES), "breaks_shear": np.zeros(CURVE_SAMPLES)}
    responses = {"bts_pa": bts, "peak_load_n": peak_load, "diametral_strain_at_peak": 2e-3,
                 "breaks_tension": 40, "breaks_shear": 2, "particles": 300, "bonds": 700,
                 "steps": 800, "wall_s": 0.9, "timestep_s": 1e-7}
    breaks = {"step": np.zeros(0, dtype=np.int64), "mode": np.zeros(0, dtype=np.int8),
              "gid_a": np.zeros(0, dtype=np.int64), "gid_b": np.zeros(0, dtype=np.int64),
              "position": np.zeros((0, 3))}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    write_run(path, curves=curves, responses=responses, params=params,
              provenance=provenance(params, seed=seed), breaks=breaks, test="bts")


def campaign_levels(campaign):
    """Natural values at coded -1/+1 of each factor of a campaign's design."""
    return unit_levels_of(campaign.design_table())


def write_synthetic_campaign(root, campaign, *, failed_run=None, seed=7, failed_bts_run=None):
    """Design table, campaign record and a run file per design run and test in ``root``.

    ``failed_run`` (a run id) gets a failure run file instead, as a simulation that
    failed with exit code 3; ``failed_bts_run`` the same for its Brazilian test (with
    ``bts`` in the campaign's tests).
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
        if "triaxial" in campaign.tests:
            write_synthetic_run(layout.run(row["run_id"], "triaxial"), campaign, settings,
                                int(row["seed"]), rng, test="triaxial")
        if "bts" not in campaign.tests:
            continue
        if row["run_id"] == failed_bts_run:
            params = resolve(overrides=list(settings.items()) +
                             [("specimen.seed", int(row["seed"])), ("specimen.shape", "disc")],
                             base=campaign.physics)
            Path(layout.run(row["run_id"], "bts")).parent.mkdir(parents=True, exist_ok=True)
            write_failed_run(layout.run(row["run_id"], "bts"), params=params,
                             seed=int(row["seed"]), ranks=1, exit_code=3, test="bts",
                             message="simulation failed: the disc split at the jaws")
        else:
            write_synthetic_run(layout.run(row["run_id"], "bts"), campaign, settings,
                                int(row["seed"]), rng, test="bts")
    return layout
