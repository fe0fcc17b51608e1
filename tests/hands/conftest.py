"""Shared fixtures: loaded packs (session scope, Warp modules compile once) and a tiny hand."""

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")  # offscreen previews; before mujoco is imported


from pathlib import Path

import pytest

from factory.hands import load_hand

TWO_FINGER_MJCF = """\
<mujoco model="pinch">
  <compiler angle="radian"/>
  <worldbody>
    <body name="base" pos="0 0 0.3" quat="0.7071068 0.7071068 0 0">
      <geom name="palm" type="box" size="0.03 0.01 0.04"/>
      <body name="left_proximal" pos="0.02 0 0.04">
        <joint name="left_j1" type="hinge" axis="0 1 0" range="-0.5 1.2"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.04" size="0.008"/>
        <body name="left_distal" pos="0 0 0.04" quat="0.9659258 0 0.258819 0">
          <joint name="left_j2" type="hinge" axis="0 1 0" pos="0 0 0.002" range="0 1.4"/>
          <joint name="left_slide" type="slide" axis="0 0 1" range="0 0.01"/>
          <geom name="left_tip" type="capsule" fromto="0 0 0 0 0 0.03" size="0.008"/>
        </body>
      </body>
      <body name="right_proximal" pos="-0.02 0 0.04">
        <joint name="right_j1" type="hinge" axis="0 -1 0" range="-0.5 1.2"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.04" size="0.008"/>
        <body name="right_distal" pos="0 0 0.04">
          <joint name="right_j2" type="hinge" axis="0 -1 0" range="0 1.4"/>
          <geom name="right_tip" type="sphere" size="0.009" pos="0 0 0.015"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""

TWO_FINGER_PACK = """\
schema: handpack/v1
name: pinch
side: right
mjcf: pinch.xml
root_body: base
palm:
  body: base
  pos: [0, 0, 0.04]
  approach: [0, 0, 1]
  thumb: [1, 0, 0]
fingers:
  left:
    bodies: [left_proximal, left_distal]
    tip_body: left_distal
    contact_points:
      - [left_distal, [-0.008, 0, 0.02]]
    primary: true
  right:
    bodies: [right_proximal, right_distal]
    tip_body: right_distal
    contact_points:
      - [right_distal, [0.009, 0, 0.015]]
    primary: true
thumb: left
keypoints:
  wrist: [base, [0, 0, -0.04]]
  thumb: [[base, [0.02, 0, 0.03]], [left_proximal, [0, 0, 0]], [left_distal, [0, 0, 0]], [left_distal, [0, 0, 0.038]]]
  index: [[base, [-0.02, 0, 0.03]], [right_proximal, [0, 0, 0]], [right_distal, [0, 0, 0]], [right_distal, [0, 0, 0.024]]]
init_qpos: {left_j1: 0.2, right_j1: 0.2}
"""


@pytest.fixture(scope="session")
def leap():
    return load_hand("leap")


@pytest.fixture(scope="session")
def shadow():
    return load_hand("shadow")


@pytest.fixture(scope="session")
def allegro():
    return load_hand("allegro")


@pytest.fixture
def pinch_dir(tmp_path: Path) -> Path:
    """A folder holding only a two-finger MJCF and its pack YAML."""
    (tmp_path / "pinch.xml").write_text(TWO_FINGER_MJCF)
    (tmp_path / "pinch.yaml").write_text(TWO_FINGER_PACK)
    return tmp_path


@pytest.fixture
def pinch_text() -> str:
    """The two-finger pack YAML text (its MJCF path is `pinch.xml`)."""
    return TWO_FINGER_PACK
