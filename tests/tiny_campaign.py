"""A tiny calibrated campaign (resolution 6) for the signature and gap tests (a helper
module, not a conftest, so each test file keeps its own fixtures)."""

import json

import yaml

#: the pick of the tiny campaign (natural factor values)
PICK = {"bond.tensile_strength": 1.7e8, "bond.cohesion": 1.7e8,
        "bond.effective_modulus": 9.0e10, "bond.friction_angle": 30.0,
        "bond.stiffness_ratio": 2.5}
#: its physics: the smallest specimen the parameter table allows, quiet
PHYSICS = {"specimen": {"resolution": 6.0, "install_gap_ratio": 0.05},
           "test": {"progress_every": 0}}


def write_campaign(folder, tolerance=None):
    """The files of a campaign that a signature reads, in ``folder``."""
    (folder / "config").mkdir(parents=True)
    (folder / "config" / "physics.yaml").write_text(yaml.safe_dump(PHYSICS))
    record = {"campaign": "tiny", **PHYSICS,
              "validation": {"tolerance": tolerance or {"ucs": 0.05, "young": 0.03,
                                                        "poisson": 0.15}}}
    (folder / "config" / "campaign.yaml").write_text(yaml.safe_dump(record))
    (folder / "optimum.json").write_text(json.dumps(
        {"reachable": True, "pick": {"natural": PICK, "coded": {}}}))
    return folder


def hand_signature(effect, kind, scale, tests="ucs", levels=(0.5, 1.0)):
    """A signature over the features of ``tests``: every feature moves by ``scale`` of a
    typical size at the largest of its two ``levels`` (half at the first), with a small
    diagonal uncertainty (the diagnosis needs only its form)."""
    import numpy as np

    from bpmpipe.effects.runs import feature_names, parse_tests
    from bpmpipe.effects.signature import Signature

    names = feature_names(parse_tests(tests))
    size = np.array([1e8 if n.endswith("_pa") else 1e-3 if "strain" in n else 0.05
                     for n in names])
    change = np.stack([scale * size, 2 * scale * size])
    cov = np.stack([np.diag((0.1 * scale * size) ** 2), np.diag((0.2 * scale * size) ** 2)])
    return Signature(effect, kind, tuple(names), list(levels), change, cov,
                     np.zeros(len(names)), 3)
