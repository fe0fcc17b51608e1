"""Benchmark DexPilot retargeting: our batched Warp solver against per-frame SLSQP.

Both solve the same DexPilot cost (task vectors, switching weights, pinch projection with
hysteresis, regulariser, warm start, low-pass filter) on the same keypoint sequences. No
human recordings ship offline, so sequences are generated from the hand itself: minimum-
jerk finger motions from the pack's initial pose to random poses, their 21 keypoints
shrunk to human scale with hand-size, shape and tracking noise. Fingertip error is the
distance between the robot fingertips at the solution and at the pose that generated the
keypoints. dex-retargeting (PyPI) needs a URDF of the hand, which no PyPI wheel ships for
our packs; the script says so instead of printing a column.

    python bench/retarget.py --hand leap --episodes 256 --frames 60 --device cpu
    python bench/retarget.py --hand leap --episodes 8192 --frames 60 --device cuda
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from machine import describe


def _sequences(pack, hand, nseq: int, nframe: int, rng: np.random.Generator):
    """Return robot joint paths (B, T, nq) and the human keypoints they give (B, T, 21, 3)."""
    from factory.teleop.keypoints import HumanHandParams, humanize, robot_keypoints

    lo, hi = hand.jnt_range.T
    start = np.clip(pack.model.init_qpos[7:], lo, hi)
    goal = lo + (hi - lo) * rng.uniform(0.15, 0.6, (nseq, hand.nq))
    s = np.linspace(0.0, 1.0, nframe)
    s = (10 * s**3 - 15 * s**4 + 6 * s**5)[None, :, None]  # minimum jerk
    q = start[None, None] * (1 - s) + goal[:, None] * s
    kp = robot_keypoints(pack.model, q)
    human, relative = humanize(kp, HumanHandParams(), rng)
    return q, human, relative


def _tip_error(hand, q_solved: np.ndarray, q_true: np.ndarray) -> np.ndarray:
    from factory.teleop.tree import forward_points

    a = forward_points(hand, q_solved.reshape(-1, hand.nq))[:, 1:]
    b = forward_points(hand, q_true.reshape(-1, hand.nq))[:, 1:]
    return np.linalg.norm(a - b, axis=-1)


def _describe(err: np.ndarray) -> str:
    return (
        f"tip err mean {err.mean() * 1e3:6.2f} mm  p95 {np.percentile(err, 95) * 1e3:6.2f} mm"
        f"  max {err.max() * 1e3:6.1f} mm"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hand", default="leap")
    parser.add_argument("--episodes", type=int, default=256, help="sequences solved together")
    parser.add_argument("--frames", type=int, default=60, help="frames per sequence (30 Hz)")
    parser.add_argument("--slsqp-episodes", type=int, default=4, help="sequences SLSQP solves")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    import warp as wp

    from factory.hands import load_hand
    from factory.teleop.dexpilot import DexPilot
    from factory.teleop.hand import retarget_hand
    from factory.teleop.keypoints import calibrate, human_points
    from factory.teleop.slsqp import SlsqpRetargeter

    wp.init()
    print(f"machine: {describe(args.device)}")
    pack = load_hand(args.hand)
    hand = retarget_hand(pack.model, name=args.hand)
    rng = np.random.default_rng(args.seed)
    q_true, keypoints, relative = _sequences(pack, hand, args.episodes, args.frames, rng)
    human = calibrate(human_points(keypoints, hand), relative)  # (B, T, npoint, 3)
    nslsqp = min(args.slsqp_episodes, args.episodes)

    solver = DexPilot(hand, args.episodes, device=args.device)
    solver.retarget(human[:, :1])  # compile and warm up
    solver.reset()
    wp.synchronize_device(args.device)
    t0 = time.perf_counter()
    ours = solver.retarget(human)
    wp.synchronize_device(args.device)
    ours_s = time.perf_counter() - t0
    ours_fps = args.episodes * args.frames / ours_s

    t0 = time.perf_counter()
    ref = [SlsqpRetargeter(hand).retarget(human[b]) for b in range(nslsqp)]
    ref_s = time.perf_counter() - t0
    ref_fps = nslsqp * args.frames / ref_s
    ref_raw = np.concatenate([r.raw for r in ref])
    ref_cost = np.concatenate([r.cost for r in ref])

    print(f"hand {args.hand}: {hand.nq} joints, {hand.nvec} task vectors; "
          f"{args.episodes} sequences x {args.frames} frames")  # fmt: skip
    print(f"ours   (Warp {args.device}, batched): {ours_fps:10.1f} frames/s  "
          f"{_describe(_tip_error(hand, ours.raw, q_true))}  (all sequences)")  # fmt: skip
    print(f"ours   on the SLSQP subset:               "
          f"{_describe(_tip_error(hand, ours.raw[:nslsqp], q_true[:nslsqp]))}"
          f"  mean cost {ours.cost[:nslsqp].mean():.4f}")  # fmt: skip
    print(f"SLSQP  (scipy, per frame, {nslsqp} seq): {ref_fps:10.1f} frames/s  "
          f"{_describe(_tip_error(hand, ref_raw, q_true[:nslsqp]))}"
          f"  mean cost {ref_cost.mean():.4f}")  # fmt: skip
    print("dex-retargeting: n/a (needs a URDF of the hand; no PyPI wheel ships one for "
          f"{args.hand})")  # fmt: skip
    print(f"speed-up ours / SLSQP: {ours_fps / ref_fps:.1f}x")


if __name__ == "__main__":
    main()
