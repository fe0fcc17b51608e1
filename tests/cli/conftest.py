"""CLI tests reuse the toy stages and pipelines of tests/pipeline."""

from __future__ import annotations

import sys
from pathlib import Path

PIPELINE_TESTS = Path(__file__).resolve().parent.parent / "pipeline"
if str(PIPELINE_TESTS) not in sys.path:
    sys.path.insert(0, str(PIPELINE_TESTS))
