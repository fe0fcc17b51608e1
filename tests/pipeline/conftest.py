"""Make the `toystages` plugin importable and give tests a pipeline writer."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import toypipes  # noqa: E402


@pytest.fixture
def write_pipeline(tmp_path):
    """Write a pipeline YAML into tmp_path (see `toypipes.write`)."""

    def write(text: str = toypipes.TOY, name: str = "pipe.yaml") -> Path:
        return toypipes.write(tmp_path, text, name=name)

    return write
