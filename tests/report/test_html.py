"""The HTML report renders in headless Chromium, self-contained and without console errors."""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

from factory import report

CHROMIUM = "/usr/bin/chromium"
pytestmark = pytest.mark.skipif(
    not Path(CHROMIUM).exists(), reason="needs Debian's chromium (setup.sh installs it)"
)


def _render_in_chromium(page: Path, shot: Path) -> str:
    """Screenshot `page`; return Chromium's log (console messages appear as INFO:CONSOLE)."""
    profile = tempfile.mkdtemp()
    try:
        done = subprocess.run(
            [
                CHROMIUM,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--no-first-run",
                f"--user-data-dir={profile}",
                "--enable-logging=stderr",
                "--v=0",
                "--window-size=1200,2400",
                f"--screenshot={shot}",
                page.as_uri(),
            ],
            capture_output=True,
            text=True,
            timeout=120,
        )
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stderr


def _page_errors(log: str) -> list[str]:
    return [line for line in log.splitlines() if re.search(r"CONSOLE|Uncaught", line)]


def test_report_renders_in_chromium(report_data, tmp_path):
    from PIL import Image

    page = tmp_path / "report.html"
    page.write_text(report.render(report_data))
    text = page.read_text()
    assert "http://" not in text and "https://" not in text and "<script" not in text
    assert text.count("data:image/png;base64,") == 9
    shot = tmp_path / "shot.png"
    log = _render_in_chromium(page, shot)
    assert _page_errors(log) == []
    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert pixels.shape == (2400, 1200)
    assert (pixels < 200).mean() > 0.03, "page is blank"
    assert pixels.std() > 20


def test_console_errors_are_detected(tmp_path):
    page = tmp_path / "bad.html"
    page.write_text("<html><body>x<script>console.error('boom'); missing();</script></body></html>")
    errors = _page_errors(_render_in_chromium(page, tmp_path / "bad.png"))
    assert len(errors) == 2 and '"boom"' in errors[0] and "Uncaught ReferenceError" in errors[1]
