"""Benchmark: a second `factory run` of a finished 1,000-shard pipeline must take < 2 s.

Builds a toy pipeline (the engine tests' `toystages` plugin: source -> map -> sum), runs
it once, then times a second run as a user would see it: a fresh `factory` process,
wall clock including interpreter start, planning 1,000 cached shards and writing
run.json. Prints the figure, the machine, and the ratio against the first run.

    .venv/bin/python bench/cache.py [--shards 1000] [--jobs 2] [--device cpu]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import describe

ROOT = Path(__file__).resolve().parent.parent
PLUGINS = ROOT / "tests" / "pipeline"
LIMIT_S = 2.0

PIPELINE = """\
name: bench_cache
seed: 0
outputs: {out}
plugins: [toystages]
stages:
  - id: source
    uses: toy_source
    with: {{n: {n}, size: 4}}
  - id: plus
    uses: toy_map
    needs: [source]
    with: {{add: 1.0}}
  - id: total
    uses: toy_sum
    needs: [plus]
"""


def _timed(command: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Return (wall, CPU) seconds of a subprocess; CPU (user + sys) is less load-sensitive."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"{' '.join(command)} failed ({done.returncode}):\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shards", type=int, default=1000, help="total shards (about)")
    parser.add_argument("--jobs", type=int, default=2, help="--jobs of the first run")
    parser.add_argument("--device", default="cpu", help="--device handed to the stages")
    parser.add_argument("--repeat", type=int, default=3, help="cached runs timed (best kept)")
    args = parser.parse_args()
    script = Path(sys.executable).parent / "factory"
    main = "import sys; from factory.cli import main; sys.exit(main())"
    factory = [str(script)] if script.exists() else [sys.executable, "-c", main]
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(PLUGINS), os.environ.get("PYTHONPATH", "")])
    )
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench_cache.yaml"
        n = max(1, args.shards // 2)
        path.write_text(PIPELINE.format(out=Path(tmp) / "out", n=n))
        shards = 2 * n + 1
        base = [*factory, "run", str(path), "--device", args.device]
        first, _ = _timed([*base, "--jobs", str(args.jobs)], env)
        cached, cpu = min(_timed(base, env) for _ in range(args.repeat))
    print(f"machine: {describe(args.device)}")
    print(f"pipeline: {shards} shards (source {n} -> plus {n} -> total 1), device {args.device}")
    print(f"first run (--jobs {args.jobs}): {first:.2f} s")
    print(
        f"second run, all cached (best of {args.repeat}): {cached:.2f} s wall, {cpu:.2f} s CPU"
        f" (limit {LIMIT_S:.1f} s wall); load average {os.getloadavg()[0]:.1f}"
    )
    print(f"ratio first / cached: {first / cached:.1f}x")
    if cached >= LIMIT_S:
        sys.exit(f"cached run took {cached:.2f} s >= {LIMIT_S:.1f} s")


if __name__ == "__main__":
    main()
