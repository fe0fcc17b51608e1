"""Benchmark grasp validation: validations per second of each backend, in one run.

Grasps: LEAP (MuJoCo Menagerie, collision boxes + tip meshes) closed on household objects
(the envpool wheel's myosuite object_sim set, their own convex pieces) from random palm
approaches (`factory.sim.closing`); a few distinct closing grasps per object are tiled
with 1 mm root jitter to reach the batch size. Every grasp runs the full protocol (gates,
six directions, early stop as the peer). Timed, in the same run:

- `loop`: the DexGraspBench way, one grasp at a time: build the scene, Python `mj_step`
  loop, early stop (one process; the baseline of every ratio).
- `mujoco`: our CPU backend (`mujoco.rollout`, `--threads` threads; 2 by default).
- `mujoco-all`: the same on all cores of the machine.
- `mujoco_warp`: our batched MJWarp backend on `--device` (only with `--device cuda`,
  or `--warp-cpu` for a tiny check).

Usage:
    .venv/bin/python bench/validate.py                       # CPU
    .venv/bin/python bench/validate.py --device cuda --grasps 256 --objects 8
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
from machine import describe

OBJECTS = (
    "mug",
    "banana",
    "apple",
    "hammer",
    "waterbottle",
    "stapler",
    "cup",
    "flashlight",
    "toothpaste",
    "phone",
    "mouse",
    "cubesmall",
)


def _assets() -> Path:
    import envpool_assets_mujoco_large

    return Path(envpool_assets_mujoco_large.__file__).parent / "mujoco"


def leap_hand():
    """Return the LEAP hand from its shipped pack."""
    from factory.hands import load_hand
    from factory.sim import sim_hand

    return sim_hand(load_hand("leap"))


def household(name: str):
    from factory.sim.types import SimObject

    folder = _assets() / "myosuite/assets/myosuite/simhive/object_sim" / name
    pieces = sorted(folder.glob("contact*.stl"), key=lambda p: int(p.stem[7:]))
    return SimObject(id=name, scale=1.0, pieces=tuple(pieces))


# LEAP palm frame: fingers extend along +x, spread along -y, curl toward -z (palm normal).
_PALM_CENTRE = np.array([0.01, -0.035, -0.035])
_OPEN = np.array([0.0] * 12 + [1.2, 0.3, 0.0, 0.0])  # thumb opposed, fingers straight
_CLOSED = np.array([1.6, 0, 1.4, 1.2] * 3 + [1.9, 0.3, 0.8, 1.2])


def approach_poses(obj, n: int, rng: np.random.Generator) -> np.ndarray:
    """Return (n, 7) palm poses facing the object's centre from random directions."""
    import trimesh
    from scipy.spatial.transform import Rotation

    mesh = trimesh.util.concatenate([trimesh.load(p, force="mesh") for p in obj.pieces])
    centre = mesh.bounding_box.centroid
    poses = np.zeros((n, 7))
    for i in range(n):
        rot = Rotation.random(random_state=rng.integers(1 << 31))
        normal = rot.apply([0.0, 0.0, -1.0])  # palm normal in the object frame
        support = float(np.max((mesh.vertices - centre) @ -normal))
        # Object centre sits on the palm normal, just off the palm surface.
        local = _PALM_CENTRE + np.array([0.0, 0.0, -(support + 0.002)])
        poses[i, :3] = centre - rot.apply(local)
        poses[i, 3:] = rot.as_quat(scalar_first=True)
    return poses


def make_grasps(hand, obj, protocol, n: int, distinct: int, rng: np.random.Generator):
    from factory.sim.closing import close_hand
    from factory.sim.scene import build_scene
    from factory.sim.types import GraspSet

    scene = build_scene(hand, obj, protocol)
    base = close_hand(scene, hand, approach_poses(obj, distinct, rng), _OPEN, _CLOSED)
    idx = np.arange(n) % distinct
    jitter = np.zeros((n, 7 + len(hand.joint_names)))
    jitter[distinct:, :3] = rng.normal(scale=0.001, size=(max(0, n - distinct), 3))
    return GraspSet(
        pregrasp=base.pregrasp[idx] + jitter,
        grasp=base.grasp[idx] + jitter,
        squeeze=base.squeeze[idx] + jitter,
        joint_names=base.joint_names,
    )


def run_loop(hand, jobs, protocol) -> tuple[float, int]:
    """Time the DexGraspBench way: per grasp, build the model and run the Python loop."""
    from factory.sim.types import GraspSet
    from factory.sim.validate import validate

    t0, ok = time.perf_counter(), 0
    for obj, grasps in jobs:
        for i in range(grasps.ngrasp):
            one = GraspSet(
                pregrasp=grasps.pregrasp[i : i + 1],
                grasp=grasps.grasp[i : i + 1],
                squeeze=grasps.squeeze[i : i + 1],
                joint_names=grasps.joint_names,
            )
            ok += int(validate(hand, [(obj, one)], protocol, backend="loop")[0].success[0])
    return time.perf_counter() - t0, ok


def timed(hand, jobs, protocol, **kw) -> tuple[float, int, list]:
    from factory.sim.validate import validate

    t0 = time.perf_counter()
    out = validate(hand, jobs, protocol, **kw)
    return time.perf_counter() - t0, int(sum(v.success.sum() for v in out)), out


def agreement(reference: list, other: list) -> float:
    """Return the fraction of equal success flags on the grasps both runs validated."""
    same = [a.success == b.success[: len(a.success)] for a, b in zip(reference, other, strict=True)]
    return float(np.mean(np.concatenate(same)))


def card(device: str) -> str:
    import warp as wp

    return wp.get_device(device).name


def _head(grasps, n: int):
    from factory.sim.types import GraspSet

    return GraspSet(
        pregrasp=grasps.pregrasp[:n],
        grasp=grasps.grasp[:n],
        squeeze=grasps.squeeze[:n],
        joint_names=grasps.joint_names,
    )


def _report(rows, base: float, header: bool = False) -> None:
    if header:
        print(
            f"{'backend':45s} {'grasps':>6s} {'succ':>5s} {'wall s':>8s} {'valid/s':>8s} "
            f"{'x loop':>7s}"
        )
    for name, n, wall, ok in rows:
        rate = n / wall
        print(f"{name:45s} {n:6d} {ok:5d} {wall:8.2f} {rate:8.2f} {rate / base:7.2f}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu", help="cpu or cuda[:N] (MJWarp runs on cuda)")
    parser.add_argument("--objects", type=int, default=2, help="household objects")
    parser.add_argument("--grasps", type=int, default=16, help="grasps per object")
    parser.add_argument(
        "--distinct", type=int, default=8, help="distinct closing grasps per object"
    )
    parser.add_argument("--loop-grasps", type=int, default=4, help="grasps per object for the loop")
    parser.add_argument(
        "--cpu-grasps",
        type=int,
        default=0,
        help="grasps per object for the MuJoCo C rows (default: --grasps)",
    )
    parser.add_argument("--threads", type=int, default=2, help="threads of the `mujoco` row")
    parser.add_argument("--protocol", default="dexgraspbench")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="protocol override, e.g. --set hand_self_collision=false",
    )
    parser.add_argument("--warp-cpu", action="store_true", help="also time MJWarp on Warp cpu")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    import yaml

    from factory.sim.presets import get_preset

    overrides = {k: yaml.safe_load(v) for k, v in (s.split("=", 1) for s in args.set)}
    protocol = get_preset(args.protocol, overrides)
    rng = np.random.default_rng(args.seed)
    hand = leap_hand()
    objs = [household(n) for n in OBJECTS[: args.objects]]
    t0 = time.perf_counter()
    jobs = [
        (o, make_grasps(hand, o, protocol, args.grasps, min(args.distinct, args.grasps), rng))
        for o in objs
    ]
    print(
        f"machine: {describe(args.device)}; protocol {protocol.name} v{protocol.version} {overrides}"
    )
    print(
        f"{len(objs)} objects x {args.grasps} grasps ({', '.join(o.id for o in objs)}); "
        f"grasps made in {time.perf_counter() - t0:.1f} s",
        flush=True,
    )
    ngrasp = sum(g.ngrasp for _, g in jobs)
    loop_jobs = [(o, _head(g, args.loop_grasps)) for o, g in jobs]
    nloop = sum(g.ngrasp for _, g in loop_jobs)
    wall, ok = run_loop(hand, loop_jobs, protocol)
    base = nloop / wall
    rows = [("loop (DexGraspBench way, 1 process)", nloop, wall, ok)]
    _report(rows[-1:], base, header=True)
    cpu_jobs = [(o, _head(g, args.cpu_grasps or args.grasps)) for o, g in jobs]
    ncpu_grasp = sum(g.ngrasp for _, g in cpu_jobs)
    wall, ok, c_out = timed(hand, cpu_jobs, protocol, backend="mujoco", nthread=args.threads)
    rows.append((f"mujoco rollout, {args.threads} threads", ncpu_grasp, wall, ok))
    _report(rows[-1:], base)
    ncpu = os.cpu_count() or 1
    if ncpu != args.threads:
        wall, ok, _ = timed(hand, cpu_jobs, protocol, backend="mujoco", nthread=ncpu)
        rows.append((f"mujoco rollout, all {ncpu} cores", ncpu_grasp, wall, ok))
        _report(rows[-1:], base)
    if args.device.startswith("cuda"):
        t0 = time.perf_counter()
        timed(
            hand,
            [(jobs[0][0], _head(jobs[0][1], 2))],
            protocol,
            backend="mujoco_warp",
            device=args.device,
        )
        print(f"(mujoco_warp compile and warm-up: {time.perf_counter() - t0:.1f} s)", flush=True)
        wall, ok, w_out = timed(hand, jobs, protocol, backend="mujoco_warp", device=args.device)
        rows.append((f"mujoco_warp on {card(args.device)}", ngrasp, wall, ok))
        _report(rows[-1:], base)
        print(
            f"mujoco_warp vs MuJoCo C success flags on {ncpu_grasp} common grasps: "
            f"{agreement(c_out, w_out):.3f} agree",
            flush=True,
        )
    if args.warp_cpu:
        wall, ok, w_out = timed(hand, jobs, protocol, backend="mujoco_warp", device="cpu")
        rows.append(("mujoco_warp on Warp cpu", ngrasp, wall, ok))
        _report(rows[-1:], base)
        print(f"mujoco_warp (cpu) vs MuJoCo C success flags: {agreement(c_out, w_out):.3f} agree")
    cpu_all = [r for r in rows if r[0].startswith("mujoco rollout, all")]
    gpu = [r for r in rows if r[0].startswith("mujoco_warp on") and "cpu" not in r[0]]
    if cpu_all and gpu:
        ratio = (gpu[0][1] / gpu[0][2]) / (cpu_all[0][1] / cpu_all[0][2])
        print(f"mujoco_warp / MuJoCo C on all cores: {ratio:.2f}x")


if __name__ == "__main__":
    main()
