"""Seeds and progress rendering."""

from __future__ import annotations

import io

from factory.pipeline.context import shard_seed
from factory.pipeline.progress import StageProgress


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


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_draws_a_bar_on_a_terminal():
    stream = _Terminal()
    bar = StageProgress("grasps", 2, 10, stream)
    bar.advance(5)
    bar.shard_done(5)
    bar.shard_done(5)
    bar.close()
    last = stream.getvalue().split("\r")[-1]
    assert last.startswith("grasps [########################] 2/2 shards, 10/10 items, ")
    assert "ETA 0:00:00" in last and last.endswith("\n")


def test_progress_logs_plain_lines_elsewhere(caplog):
    import logging

    stream = io.StringIO()
    with caplog.at_level(logging.INFO):
        bar = StageProgress("grasps", 1, 3, stream)
        bar.shard_done(3)
        bar.close()
    assert stream.getvalue() == ""
    assert caplog.messages[-1].startswith("grasps: 1 shards done in ")
