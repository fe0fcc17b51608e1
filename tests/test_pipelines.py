"""Every shipped pipeline is a valid spec whose plan imports no heavy package."""

import subprocess
import sys
from pathlib import Path

import pytest

PIPELINES = sorted((Path(__file__).resolve().parents[1] / "pipelines").glob("*.yaml"))


@pytest.mark.parametrize("path", PIPELINES, ids=[p.stem for p in PIPELINES])
def test_shipped_pipeline_plans_without_importing_warp_mujoco_or_torch(path, tmp_path):
    code = (
        "import sys; from factory.pipeline import runner, spec; "
        f"p = runner.plan(spec.load({str(path)!r})); "
        "assert p.todo() > 0; "
        "print(sorted(m for m in ('warp', 'mujoco', 'torch') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, check=False
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
