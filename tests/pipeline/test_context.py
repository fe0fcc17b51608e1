"""Shard seeds."""

from __future__ import annotations

from factory.pipeline.context import shard_seed


def test_shard_seed_depends_only_on_seed_stage_and_shard():
    seed = shard_seed(0, "grasps", "mug@0.080")
    assert seed == shard_seed(0, "grasps", "mug@0.080")
    others = {
        shard_seed(1, "grasps", "mug@0.080"),
        shard_seed(0, "objects", "mug@0.080"),
        shard_seed(0, "grasps", "mug@0.100"),
    }
    assert seed not in others and len(others) == 3
    assert 0 <= seed < 2**63
