"""Hand packs: a vendor MJCF plus a `handpack/v1` YAML annotation -> `HandModel` + batched FK.

```python
from factory.hands import load_hand, HandKinematics
pack = load_hand("leap")
kin = HandKinematics(pack.model, device="cpu")
xpos, xquat = kin.forward(qpos)  # qpos: wp.array (B, nq) [root xyz, root quat wxyz, joints]
```

Names load lazily (PEP 562), so `factory.hands.source.pack_files` can be used while planning
without importing mujoco or warp.
"""

import importlib

_EXPORTS = {
    "HandKinematics": "factory.hands.kinematics",
    "qpos_root_pos": "factory.hands.kinematics",
    "qpos_root_quat": "factory.hands.kinematics",
    "transform_point": "factory.hands.kinematics",
    "wxyz_to_xyzw": "factory.hands.kinematics",
    "xyzw_to_wxyz": "factory.hands.kinematics",
    "hand_spec": "factory.hands.mjcf",
    "load_hand": "factory.hands.pack",
    "list_hands": "factory.hands.source",
    "pack_files": "factory.hands.source",
    "KEYPOINT_FINGERS": "factory.hands.types",
    "HandModel": "factory.hands.types",
    "HandPack": "factory.hands.types",
    "HandSpec": "factory.hands.types",
    "JointType": "factory.hands.types",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'factory.hands' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
