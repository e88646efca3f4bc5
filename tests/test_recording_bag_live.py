"""The two real CSV samples, converted by recording_to_bag and played by bag_replay, come out
of a live texture_features_node with the descriptors the offline reader computes."""

from __future__ import annotations

import numpy as np
import pytest
from texture_features.dataset import default_dataset_path

pytestmark = pytest.mark.ros
DATASET = default_dataset_path()


@pytest.mark.skipif(
    DATASET is None, reason="real dataset biotac_slide_20_50 not found (set BIOTAC_SLIDE_20_50)")
def test_real_csv_samples_through_the_live_feature_node(start_node, client, tmp_path):
    from tactile_bags.recording_to_bag import main as recording_to_bag
    from texture_features.csv_source import read_csv_trial

    from tactile_interfaces.msg import TextureDescriptor

    assert DATASET is not None
    samples = sorted((DATASET.parent / "csv_samples").glob("mat*_bio.csv"))
    assert len(samples) == 2, f"expected the two CSV samples beside {DATASET}"
    bag = tmp_path / "real.bag"
    assert recording_to_bag([*map(str, samples), "-o", str(bag), "--finger", "mf"]) == 0

    start_node("texture_features", "texture_features_node")
    out = client.collect(TextureDescriptor, "/texture_features/descriptors")
    client.wait_for_subscribers("/exploration/trial", 1)  # the feature node is up
    # bag_replay's writers need a moment to match the node's readers (a first start event
    # sent before that would be lost); rate 2 is one the busy test machine holds.
    replay = start_node("tactile_bags", "bag_replay",
                        cli=(str(bag), "--rate", "2", "--start-delay", "3"))
    client.spin_until(lambda: len(out) >= 2, 60.0, "the two descriptors")
    assert replay.wait(timeout=30) == 0

    for msg, path in zip(out, samples, strict=True):
        offline = read_csv_trial(path, finger="mf")
        assert (msg.label, list(msg.fingers)) == (offline.label, ["mf"])
        diff = np.abs(np.asarray(msg.values) - offline.descriptor()).max()
        assert diff <= 1e-9, f"{path.name}: live descriptor differs by {diff}"
