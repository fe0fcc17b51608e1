"""The offscreen preview shows the hand and its overlays."""

import os
import subprocess
import sys

import numpy as np

from factory.hands import load_hand
from factory.hands.preview import render_preview, write_preview


def test_preview_renders_hand_and_overlays(pinch_dir):
    pack = load_hand(pinch_dir / "pinch.yaml")
    image = render_preview(pack, width=160, height=120)
    assert image.shape == (120, 320, 3) and image.dtype == np.uint8
    assert (image.reshape(-1, 3).max(axis=1) > 40).mean() > 0.01  # something is drawn
    red = (image[..., 0] > 150) & (image[..., 1] < 80) & (image[..., 2] < 80)
    assert red.any()  # contact-point markers


def test_write_preview_writes_a_png(pinch_dir, tmp_path):
    pack = load_hand(pinch_dir / "pinch.yaml")
    path = write_preview(pack, tmp_path / "sub" / "pinch.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_missing_offscreen_backend_is_one_clear_line(pinch_dir):
    code = (
        "import sys\n"
        "from factory.errors import FactoryError\n"
        "from factory.hands import load_hand\n"
        "from factory.hands.preview import render_preview\n"
        "try:\n"
        "    render_preview(load_hand(sys.argv[1]), 32, 24)\n"
        "except FactoryError as exc:\n"
        "    print(exc)\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    env["MUJOCO_GL"] = "glfw"
    result = subprocess.run(
        [sys.executable, "-c", code, str(pinch_dir / "pinch.yaml")],
        capture_output=True,
        text=True,
        env=env,
        check=True,
        timeout=120,
    )
    assert result.stdout.strip().splitlines()[-1] == (
        "offscreen rendering failed with MUJOCO_GL='glfw' (an OpenGL platform library has not "
        "been loaded into this process, this most likely means that a valid OpenGL context has "
        "not been created before mjr_makeContext was called); set MUJOCO_GL=osmesa or egl "
        "before the process imports mujoco"
    )
