"""Batched hand FK throughput: Warp `HandKinematics` vs MuJoCo's `mj_kinematics`, same run.

Measures, for one hand and one batch size, in poses per second:

- baseline: MuJoCo C `mj_kinematics` on the floating-hand model, one pose at a time, one
  thread (what a CPU loop over grasps costs);
- Warp forward: `HandKinematics.forward` (all bodies) plus `transform_points` of the
  collision-sphere centres, on `--device`;
- Warp forward + backward: the same under `wp.Tape`, backpropagating a scalar loss to qpos
  (what one grasp-optimiser step pays for kinematics).

Prints the machine (CPU model and cores, or the CUDA card), the figures and the ratios against
the baseline. Examples:

    .venv/bin/python bench/hands_fk.py --hand leap --batch 1024
    .venv/bin/python bench/hands_fk.py --hand shadow --batch 65536 --device cuda
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
import warp as wp
from machine import describe

from factory.hands import HandKinematics, hand_spec, load_hand
from factory.hands.check import random_qpos


@wp.kernel
def _sum_norms(points: wp.array2d(dtype=wp.vec3), loss: wp.array(dtype=float)):
    worldid, pointid = wp.tid()
    wp.atomic_add(loss, 0, wp.length(points[worldid, pointid]))


def _time(fn, repeat: int) -> float:
    """Return the best wall time of `repeat` calls (after one warm-up call)."""
    fn()
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    """Run the benchmark and print its report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hand", default="leap", help="pack name or YAML (default leap)")
    parser.add_argument("--batch", type=int, default=1024, help="poses per launch")
    parser.add_argument("--device", default="cpu", help="Warp device: cpu, cuda, cuda:0")
    parser.add_argument("--repeat", type=int, default=5, help="timed repetitions (best kept)")
    parser.add_argument("--baseline-poses", type=int, default=2000, help="poses for MuJoCo")
    args = parser.parse_args()

    wp.config.log_level = wp.LOG_WARNING
    pack = load_hand(args.hand)
    model = pack.model
    device = wp.get_device(args.device)
    rng = np.random.default_rng(0)
    machine = f"{describe(args.device)}, Warp {wp.config.version}"

    m = hand_spec(pack).compile()
    d = mujoco.MjData(m)
    host = random_qpos(pack, rng, args.baseline_poses)

    def baseline() -> None:
        for q in host:
            d.qpos[:] = q
            mujoco.mj_kinematics(m, d)

    base_s = _time(baseline, max(1, args.repeat // 2)) / args.baseline_poses

    kin = HandKinematics(model, device=args.device)
    qpos_np = random_qpos(pack, rng, args.batch).astype(np.float32)
    qpos = wp.array(qpos_np, dtype=float, device=device)
    qpos_grad = wp.array(qpos_np, dtype=float, device=device, requires_grad=True)
    sphere_body = wp.array(model.sphere_bodyid, dtype=int, device=device)
    sphere_pos = wp.array(model.sphere_pos.astype(np.float32), dtype=wp.vec3, device=device)
    xpos = wp.empty((args.batch, model.nbody), dtype=wp.vec3, device=device)
    xquat = wp.empty((args.batch, model.nbody), dtype=wp.quat, device=device)
    spheres = wp.empty((args.batch, model.nsphere), dtype=wp.vec3, device=device)

    def forward() -> None:
        kin.forward(qpos, xpos, xquat)
        kin.transform_points(xpos, xquat, sphere_body, sphere_pos, spheres)
        wp.synchronize_device(device)

    loss = wp.zeros(1, dtype=float, device=device, requires_grad=True)

    def forward_backward() -> None:
        loss.zero_()
        tape = wp.Tape()
        with tape:
            gx, gq = kin.forward(qpos_grad)
            pts = kin.transform_points(gx, gq, sphere_body, sphere_pos)
            wp.launch(_sum_norms, dim=pts.shape, inputs=[pts, loss], device=device)
        tape.backward(loss)
        wp.synchronize_device(device)

    fwd_s = _time(forward, args.repeat) / args.batch
    bwd_s = _time(forward_backward, args.repeat) / args.batch

    print(
        f"hands FK benchmark: {pack.name} ({model.nbody} bodies, {model.njnt} joints, "
        f"{model.nsphere} spheres), batch {args.batch}"
    )
    print(f"machine: {machine}")
    print(f"baseline mujoco mj_kinematics (1 thread): {1 / base_s:12,.0f} poses/s")
    print(
        f"warp forward + sphere points ({args.device}): {1 / fwd_s:12,.0f} poses/s "
        f"({base_s / fwd_s:.2f}x baseline)"
    )
    print(
        f"warp forward + backward ({args.device}):     {1 / bwd_s:12,.0f} poses/s "
        f"({base_s / bwd_s:.2f}x baseline)"
    )


if __name__ == "__main__":
    main()
