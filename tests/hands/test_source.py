import subprocess
import sys

import pytest

from factory.hands import load_hand
from factory.hands.source import pack_files


@pytest.mark.parametrize("hand", ["leap", "shadow", "allegro"])
def test_pack_files_are_the_files_load_hand_reads(hand):
    assert pack_files(hand) == load_hand(hand).files


def test_pack_files_imports_neither_mujoco_nor_warp():
    code = (
        "import sys; from factory.hands.source import pack_files; pack_files('leap'); "
        "print(sorted(m for m in ('mujoco', 'warp') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
