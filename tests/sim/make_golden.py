"""Regenerate the golden LEAP grasps on a 5 cm box in `tests/artifacts/sim/`.

`leap_box_grasp.npz` is the hand-made good grasp; `leap_box_grasps8.npz` holds eight
grasps from the same closing at palm offsets around it (some hold, some fail), the fixed
set on which the two backends must agree.

LEAP (its shipped pack) closes on a 5 cm box with `factory.sim.closing.close_hand`: palm
flat over the box (identity orientation, box centre at palm-frame (-0.01, -0.035, -0.065)),
thumb opposed (th_cmc 1.2, th_axl 0.3), every finger frozen at first contact; squeeze =
grasp + 0.1 x (closed - open). Run from the repository root:

    .venv/bin/python tests/sim/make_golden.py

then check that `tests/sim/test_validate.py` passes (the grasp must hold in all six
directions under both presets).
"""

from pathlib import Path

import numpy as np
import trimesh

ARTIFACT = Path(__file__).parents[1] / "artifacts" / "sim" / "leap_box_grasp.npz"
AGREEMENT = ARTIFACT.with_name("leap_box_grasps8.npz")
BOX_SIZE = 0.05
BOX_CENTRE_IN_PALM = np.array([-0.01, -0.035, -0.065])
OPEN = np.array([0.0] * 12 + [1.2, 0.3, 0.0, 0.0])
CLOSED = np.array([1.6, 0.0, 1.4, 1.2] * 3 + [1.9, 0.3, 0.8, 1.2])


def box_object(folder: Path):
    """Write the box mesh into `folder` and return it as a `SimObject`."""
    from factory.sim import SimObject

    path = folder / "box.obj"
    trimesh.creation.box((BOX_SIZE,) * 3).export(path)
    return SimObject(id="box", scale=1.0, pieces=(path,))


def main() -> None:
    import tempfile

    from factory.hands import load_hand
    from factory.sim import build_scene, get_preset, sim_hand
    from factory.sim.closing import close_hand

    hand = sim_hand(load_hand("leap"))
    with tempfile.TemporaryDirectory() as tmp:
        obj = box_object(Path(tmp))
        scene = build_scene(hand, obj, get_preset("factory"))
        centres = [BOX_CENTRE_IN_PALM] + [
            np.array([x, -0.035, z]) for x in (0.0, 0.01, 0.02, -0.02) for z in (-0.065, -0.075)
        ][:7]
        roots = np.array([np.concatenate([-c, [1.0, 0.0, 0.0, 0.0]]) for c in centres])
        grasps = close_hand(scene, hand, roots, OPEN, CLOSED)
    ARTIFACT.parent.mkdir(parents=True, exist_ok=True)
    for path, rows in ((ARTIFACT, slice(0, 1)), (AGREEMENT, slice(0, 8))):
        np.savez(
            path,
            pregrasp=grasps.pregrasp[rows],
            grasp=grasps.grasp[rows],
            squeeze=grasps.squeeze[rows],
            joint_names=np.array(grasps.joint_names),
            box_size=BOX_SIZE,
        )
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
