"""report/v1 validation messages."""

from __future__ import annotations

import copy

from factory.report import violations


def test_violations_name_the_field(report_data):
    bad = copy.deepcopy(report_data.report)
    bad["schema"] = "report/v2"
    del bad["quality"]["ssr"]
    bad["counts"]["grasps"] = -1
    bad["timing"]["grasps"]["wall_s"] = "slow"
    assert violations(bad) == [
        "report.schema: got 'report/v2' (expected 'report/v1')",
        "report.counts.grasps: got -1 (expected >= 0)",
        "report.quality.ssr: missing",
        "report.timing.grasps.wall_s: got str (expected number or null)",
    ]
