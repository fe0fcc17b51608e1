"""Benchmark object preparation (objects per minute) and surface queries (points per second).

    python bench/objects.py                      # procedural set, 2 processes, CoACD defaults
    python bench/objects.py --limit 8 --jobs 2   # first 8 objects
    python bench/objects.py --device cuda        # also time SDF queries on the GPU vs cpu
    python bench/objects.py --mcts-iterations 30 --resolution 1000   # faster CoACD

Preparation (repair, simplify, CoACD) is CPU work, timed with a process pool of `--jobs`
workers; the Warp surface query is timed on `cpu` (baseline) and on `--device`.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from machine import describe

from factory.geometry import CoacdOptions, PrepareOptions, prepare
from factory.geometry.io import load_mesh
from factory.geometry.sources import PROCEDURAL_DIR, procedural_manifest


def _warm_up() -> None:
    """Import the heavy libraries once per worker so per-object times measure work only."""
    import coacd  # noqa: F401
    import fast_simplification  # noqa: F401
    import manifold3d  # noqa: F401
    import scipy.ndimage  # noqa: F401
    import trimesh  # noqa: F401


def _prepare_one(task: tuple[str, int, int]) -> tuple[str, float, int]:
    name, mcts_iterations, resolution = task
    options = PrepareOptions(
        coacd=CoacdOptions(mcts_iterations=mcts_iterations, resolution=resolution)
    )
    start = time.perf_counter()
    prepared = prepare(load_mesh(PROCEDURAL_DIR / name, 2_000_000), options)
    return name, time.perf_counter() - start, len(prepared.pieces)


def _query_rate(device: str, nbatch: int, npoint: int, repeats: int) -> float:
    import warp as wp

    from factory.geometry.warp_mesh import build_mesh, query_surface

    objects = procedural_manifest()["objects"][:nbatch]
    meshes = [build_mesh(load_mesh(PROCEDURAL_DIR / o["file"], 2_000_000), device) for o in objects]
    ids = wp.array([m.id for m in meshes], dtype=wp.uint64, device=device)
    rng = np.random.default_rng(0)
    points = wp.array(
        rng.uniform(-1, 1, size=(len(meshes), npoint, 3)).astype(np.float32),
        dtype=wp.vec3,
        device=device,
    )
    out = query_surface(ids, points, 10.0)  # compile and warm up
    wp.synchronize_device(device)
    start = time.perf_counter()
    for _ in range(repeats):
        query_surface(ids, points, 10.0, out)
    wp.synchronize_device(device)
    return len(meshes) * npoint * repeats / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--limit", type=int, default=None, help="first N procedural objects")
    parser.add_argument("--device", default="cpu", help="device for the surface-query timing")
    parser.add_argument("--points", type=int, default=4096, help="query points per object")
    parser.add_argument("--mcts-iterations", type=int, default=CoacdOptions.mcts_iterations)
    parser.add_argument("--resolution", type=int, default=CoacdOptions.resolution)
    args = parser.parse_args()
    print(f"machine: {describe(args.device)}")
    names = [o["file"] for o in procedural_manifest()["objects"]][: args.limit]
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs, initializer=_warm_up) as pool:
        tasks = [(name, args.mcts_iterations, args.resolution) for name in names]
        results = list(pool.map(_prepare_one, tasks))
    wall = time.perf_counter() - start
    for name, seconds, npiece in results:
        print(f"  {name:24s} {seconds:7.2f} s  {npiece:3d} pieces")
    print(
        f"prepare (CoACD mcts_iterations {args.mcts_iterations}, resolution {args.resolution}): "
        f"{len(names)} objects in {wall:.1f} s with {args.jobs} processes = "
        f"{len(names) / wall * 60:.1f} objects/min"
    )
    baseline = _query_rate("cpu", 16, args.points, 3)
    print(f"surface query cpu: {baseline:.3g} points/s")
    if args.device != "cpu":
        import warp as wp

        rate = _query_rate(args.device, 16, args.points, 50)
        print(
            f"surface query {args.device} ({wp.get_device(args.device).name}): {rate:.3g} "
            f"points/s = {rate / baseline:.1f}x cpu"
        )


if __name__ == "__main__":
    main()
