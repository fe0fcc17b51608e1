import subprocess
import sys

import pytest
import yaml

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


def test_pack_file_order_survives_moving_the_pack(tmp_path):
    # Shard keys hash the pack's files in this order: a pack YAML that moves from before its
    # assets' folder (in path order) to after it must keep the order, or every key changes.
    leap = load_hand("leap")
    assets = tmp_path / "m"
    for path in leap.files[1:]:
        target = assets / path.relative_to(leap.mjcf_path.parent.resolve())
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(path.read_bytes())
    doc = yaml.safe_load(leap.yaml_path.read_text())
    doc["mjcf"] = f"../m/{leap.mjcf_path.name}"
    contents = []
    for folder in ("a", "z"):
        pack = tmp_path / folder / "leap.yaml"
        pack.parent.mkdir()
        pack.write_text(yaml.safe_dump(doc))
        contents.append([p.read_bytes() for p in pack_files(pack)])
    assert len(contents[0]) == len(leap.files)
    assert contents[0] == contents[1]
