"""Grasps/s of the Warp grasp synthesis, BODex and DFC energies, per hand, in one run.

Usage:
    .venv/bin/python bench/grasps.py --device cpu --jobs 2
    .venv/bin/python bench/grasps.py --device cuda --objects 64 --seeds 64

Each (hand, energy) pair first runs a short warm-up (Warp compiles and loads its modules),
then the full default schedule (300 + 100 + 100 iterations) on `objects` spheres and
boxes with `seeds` seeds each, timed with a device synchronise. The BODex/DFC ratio is
measured in the same run; BODex's own figure (49.8 grasps/s, Shadow, RTX 3090) is quoted,
not measured, for scale.
"""

from __future__ import annotations

import argparse
import dataclasses
import multiprocessing
import time

import numpy as np
import trimesh
import warp as wp
from machine import describe

from factory.grasp.synthesize import synthesize
from factory.grasp.types import GraspObject, SynthesisOptions
from factory.hands import list_hands, load_hand

BODEX_3090 = 49.8  # grasps/s, BODex Table III (Shadow, RTX 3090), reference bodex.md §2


def objects(n: int) -> list[GraspObject]:
    out = []
    for k in range(n):
        if k % 2 == 0:
            mesh = trimesh.creation.icosphere(subdivisions=3, radius=0.035 + 0.005 * (k % 3))
        else:
            mesh = trimesh.creation.box(extents=(0.05, 0.06, 0.08))
        half_diag = 0.5 * float(np.linalg.norm(mesh.bounding_box_oriented.extents))
        out.append(
            GraspObject(np.asarray(mesh.vertices), np.asarray(mesh.faces), np.zeros(3), half_diag)
        )
    return out


def run(pack, objs, options, device) -> float:
    rngs = [np.random.default_rng(k) for k in range(len(objs))]
    wp.synchronize_device(device)
    t0 = time.perf_counter()
    synthesize(pack, objs, options, rngs, device)
    wp.synchronize_device(device)
    return time.perf_counter() - t0


def _worker(job):
    hand, nobj, options, device = job
    wp.config.quiet = True
    wp.init()
    pack = load_hand(hand)
    return _warm_then_run(pack, objects(nobj), options, device)


def _warm_then_run(pack, objs, options, device) -> float:
    """Compile every kernel with a 5-iteration run, then return the wall of the real one."""
    warm = dataclasses.replace(options, n_coarse=5, n_pregrasp=5, n_grasp=5, n_screen=1)
    run(pack, objs, warm, device)
    return run(pack, objs, options, device)


def timed(hand, pack, nobj, options, device, jobs) -> float:
    """Wall time of the whole batch; with jobs > 1 the objects are split over processes."""
    if jobs == 1:
        return _warm_then_run(pack, objects(nobj), options, device)
    # each CPU process runs one Warp thread; all start together, the slowest sets the wall
    ctx = multiprocessing.get_context("spawn")
    share = [nobj // jobs + (k < nobj % jobs) for k in range(jobs)]
    with ctx.Pool(jobs) as pool:
        walls = pool.map(_worker, [(hand, n, options, device) for n in share if n])
    return max(walls)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu", help="cpu | cuda | cuda:N")
    parser.add_argument(
        "--hands", nargs="*", default=None, help="default: leap shadow allegro, as shipped"
    )
    parser.add_argument("--energies", nargs="*", default=["bodex", "dfc"])
    parser.add_argument("--objects", type=int, default=2, help="objects per batch")
    parser.add_argument("--seeds", type=int, default=16, help="seeds per object")
    parser.add_argument(
        "--jobs", type=int, default=1, help="CPU processes (Warp runs one thread each)"
    )
    parser.add_argument(
        "--iters-scale", type=float, default=1.0, help="scale of the default schedule"
    )
    parser.add_argument(
        "--oversample",
        type=int,
        default=1,
        help="seeds optimised per kept grasp (grasps/s counts kept)",
    )
    parser.add_argument("--screen", type=int, default=1, help="seeds screened per optimised seed")
    args = parser.parse_args()
    wp.config.quiet = True
    wp.init()
    shipped = list_hands()
    hands = args.hands or [h for h in ("leap", "shadow", "allegro") if h in shipped]
    print(f"machine: {describe(args.device)}")
    print(
        f"warp {wp.__version__}; batch {args.objects} objects x {args.seeds} seeds "
        f"(oversample {args.oversample}, screen {args.screen}); jobs {args.jobs}"
    )
    base = SynthesisOptions(n_seeds=args.seeds, oversample=args.oversample, screen=args.screen)
    s = args.iters_scale
    schedule = {
        name: round(getattr(base, name) * s) for name in ("n_coarse", "n_pregrasp", "n_grasp")
    } | {"n_screen": max(1, round(base.n_screen * s))}
    for hand in hands:
        pack = load_hand(hand)
        rates = {}
        for energy in args.energies:
            opts = dataclasses.replace(base, energy=energy, **schedule)
            wall = timed(hand, pack, args.objects, opts, args.device, args.jobs)
            ngrasp = args.objects * args.seeds
            rates[energy] = ngrasp / wall
            print(
                f"{hand:8s} {energy:6s} {ngrasp:6d} grasps  {wall:8.2f} s  {rates[energy]:9.1f} grasps/s"
                f"  ({rates[energy] / BODEX_3090:.2f}x BODex on a 3090, quoted)"
            )
        if "bodex" in rates and "dfc" in rates:
            print(
                f"{hand:8s} bodex/dfc speed ratio (same run): {rates['bodex'] / rates['dfc']:.2f}"
            )


if __name__ == "__main__":
    main()
