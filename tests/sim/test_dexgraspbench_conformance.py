"""Our `dexgraspbench` preset against the DexGraspBench evaluator's own verdicts.

The fixture (`tests/artifacts/conformance/dexgraspbench/README.md`) holds the peer's inputs
and outcomes on 96 quickstart grasps per hand (MuJoCo 3.3.3); we validate the same grasps
(MuJoCo 4.x), mapped back through the inverse of the export, and compare grasp by grasp.
"""

from __future__ import annotations

import numpy as np
import pytest

HANDS = ["leap", "shadow", "allegro"]


def _check_displacements(c):
    """Where both hold, the object ends where the peer's did."""
    both = c.peer_success & c.ours_success
    assert both.any()
    assert np.allclose(c.ours_delta_pos[both], c.peer_delta_pos[both], atol=1e-3)
    assert np.allclose(c.ours_delta_angle[both], c.peer_delta_angle[both], atol=1.0)


@pytest.mark.parametrize("hand", HANDS)
def test_conformance_subset(hand, tmp_path, peer_conformance):
    """Two grasps on each of four objects: verdicts and displacements."""
    c = peer_conformance.compare(
        hand, tmp_path, per_object=2, objects=("banana", "box_000", "cylinder_000", "mug")
    )
    assert len(c.ids) == 8
    assert (c.peer_success == c.ours_success).all(), list(c.ids[c.peer_success != c.ours_success])
    _check_displacements(c)


@pytest.mark.slow
@pytest.mark.parametrize("hand", HANDS)
def test_conformance_full(hand, tmp_path, peer_conformance):
    """All 96 grasps: >= 98% the same verdict, SSR within one point of the peer's."""
    c = peer_conformance.compare(hand, tmp_path)
    assert len(c.ids) == 96
    assert c.agreement >= 0.98, list(c.ids[c.peer_success != c.ours_success])
    assert abs(c.ours_success.mean() - c.peer_success.mean()) <= 0.01  # one grasp is 1.04
    _check_displacements(c)
