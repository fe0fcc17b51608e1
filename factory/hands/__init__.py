"""Hand packs: a vendor MJCF plus a `handpack/v1` YAML annotation -> `HandModel` + batched FK.

```python
from factory.hands import load_hand, HandKinematics
pack = load_hand("leap")
kin = HandKinematics(pack.model, device="cpu")
xpos, xquat = kin.forward(qpos)  # qpos: wp.array (B, nq) [root xyz, root quat wxyz, joints]
```
"""

from factory.hands.kinematics import HandKinematics as HandKinematics
from factory.hands.kinematics import qpos_root_pos as qpos_root_pos
from factory.hands.kinematics import qpos_root_quat as qpos_root_quat
from factory.hands.kinematics import transform_point as transform_point
from factory.hands.kinematics import wxyz_to_xyzw as wxyz_to_xyzw
from factory.hands.kinematics import xyzw_to_wxyz as xyzw_to_wxyz
from factory.hands.mjcf import hand_spec as hand_spec
from factory.hands.pack import list_hands as list_hands
from factory.hands.pack import load_hand as load_hand
from factory.hands.types import KEYPOINT_FINGERS as KEYPOINT_FINGERS
from factory.hands.types import HandModel as HandModel
from factory.hands.types import HandPack as HandPack
from factory.hands.types import HandSpec as HandSpec
from factory.hands.types import JointType as JointType
