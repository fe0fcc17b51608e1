"""Run reports: `report/v1` statistics (`report.json`) and a self-contained HTML twin."""

from factory.report.html import render
from factory.report.schema import SCHEMA, violations
from factory.report.stats import compute, count_items
from factory.report.types import ReportData, RunInputs, StageTiming

__all__ = [
    "SCHEMA",
    "ReportData",
    "RunInputs",
    "StageTiming",
    "compute",
    "count_items",
    "render",
    "violations",
]
