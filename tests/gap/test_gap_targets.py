"""The features the gap diagnosis leaves out: the campaign's targets (its split)."""

from types import SimpleNamespace

import pytest
import yaml

from bpmpipe.campaign.layout import CampaignLayout
from bpmpipe.gap.diagnose import TARGET_FEATURES, target_features


def model_with_targets(tmp_path, targets, confining=1.0e7):
    layout = CampaignLayout(tmp_path)
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "campaign.yaml").write_text(yaml.safe_dump({"targets": targets}))
    return SimpleNamespace(layout=layout, params={"test.confining_stress": confining})


def test_the_seed_methods_targets_are_always_left_out(tmp_path):
    model = model_with_targets(tmp_path, {"ucs": 2.0e8, "young": 6.9e10})
    assert target_features(model) == TARGET_FEATURES == ("ucs:peak_pa", "ucs:young_pa")


@pytest.mark.parametrize(("target", "feature"), [
    ("bts", "bts:bts_pa"), ("poisson", "ucs:poisson"), ("ci_ratio", "ucs:sigma_ci_pa"),
    ("sigma1", "triaxial_5MPa:peak_pa")])
def test_every_other_target_of_the_split_is_left_out_too(tmp_path, target, feature):
    model = model_with_targets(tmp_path, {"ucs": 2.0e8, "young": 6.9e10, target: 1.0},
                               confining=5.0e6)
    assert target_features(model) == (*TARGET_FEATURES, feature)
