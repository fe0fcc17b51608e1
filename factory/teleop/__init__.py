"""Teleop-style trajectory synthesis: operator wrist motion, DexPilot retargeting, rollout.

Modules, in pipeline order: `operator` (wrist motion and finger intent towards a grasp),
`keypoints` (robot keypoints -> a tracked human hand, human keypoints -> retargeting
points), `dexpilot` (the batched Warp DexPilot solver; `slsqp` is the paper's per-frame
reference), `rollout` (MuJoCo execution with tactile and camera recording), `tasks`
(instructions), `synthesize` (all of it for one object's grasps) and `recording`
(retargeting recorded human keypoint sequences). Nothing is re-exported here, so that
importing `factory.teleop.types` or `factory.teleop.operator` (stage parameters) loads
neither Warp nor MuJoCo.
"""
