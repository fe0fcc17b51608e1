"""The offscreen preview shows the hand and its overlays."""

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
