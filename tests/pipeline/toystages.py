"""Toy stage types for the engine's tests (imported through a pipeline's `plugins:`).

They do real, if small, work: draw numbers from `ctx.rng`, read upstream shards and
input files, write JSON. Params switch on sleeping, failing and flaky behaviour so the
tests can kill, break and retry runs.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from factory.pipeline.stage import ShardPlan, Stage, register


@dataclass(frozen=True, kw_only=True)
class Noise:
    """Attributes:
    scale: multiplies every value.
    """

    scale: float = 1.0


@dataclass(frozen=True, kw_only=True)
class SourceParams:
    """Attributes:
    n: number of shards.
    size: values per shard.
    mode: distribution drawn from.
    offsets: added to the values of shard i (cycled).
    inputs: text files; shard i reads inputs[i] (if any) and adds its length.
    limit: optional cap on the values.
    noise: nested options.
    sleep: seconds per shard.
    """

    n: int = 4
    size: int = 3
    mode: Literal["uniform", "normal"] = "uniform"
    offsets: tuple[float, ...] = (0.0,)
    inputs: tuple[str, ...] = ()
    limit: int | None = None
    noise: Noise = field(default_factory=Noise)
    sleep: float = 0.0

    def __post_init__(self):
        if self.n < 1:
            raise ValueError(f"n must be >= 1, got {self.n}")
        if self.limit is not None and self.limit < self.size:
            raise ValueError(f"limit ({self.limit}) must be >= size ({self.size})")


@register("toy_source")
class ToySource(Stage):
    """Shards `s000`, `s001`, ... of random numbers."""

    version = "1"
    Params = SourceParams
    batch = 4

    def plan(self, upstream, params):
        return [
            ShardPlan(
                f"s{i:03d}",
                files=tuple(Path(p) for p in params.inputs[i : i + 1]),
                meta={"index": i},
                items=params.size,
            )
            for i in range(params.n)
        ]

    def run(self, shards, upstream, params, ctx):
        for shard in shards:
            rng = ctx.rng(shard)
            draw = rng.uniform if params.mode == "uniform" else rng.normal
            values = draw(size=params.size) * params.noise.scale
            values = values + params.offsets[shard.meta["index"] % len(params.offsets)]
            extra = len(Path(shard.files[0]).read_text()) if shard.files else 0
            out = {"values": [float(v) + extra for v in values], "seed": ctx.seed(shard)}
            (ctx.out(shard) / "values.json").write_text(json.dumps(out))
            ctx.progress.advance(shard.items)
            time.sleep(params.sleep)


@dataclass(frozen=True, kw_only=True)
class MapParams:
    """Attributes:
    add: added to every upstream value.
    fail: shard names that always fail.
    flaky_dir: folder counting attempts per shard.
    flaky_times: a shard fails this many times before it succeeds.
    sleep: seconds per shard.
    """

    add: float = 0.0
    fail: tuple[str, ...] = ()
    flaky_dir: str | None = None
    flaky_times: int = 0
    sleep: float = 0.0


@register("toy_map")
class ToyMap(Stage):
    """One shard per upstream shard: the upstream values plus `add`."""

    version = "1"
    Params = MapParams
    batch = 3

    def plan(self, upstream, params):
        (source,) = list(upstream)
        return [ShardPlan(name, inputs={source.id: (name,)}) for name in source.shards]

    def run(self, shards, upstream, params, ctx):
        (source,) = list(upstream)
        for shard in shards:
            if shard.name in params.fail:
                raise ValueError(f"boom on {shard.name}")
            if params.flaky_dir:
                counter = Path(params.flaky_dir) / shard.name
                seen = int(counter.read_text()) if counter.exists() else 0
                counter.write_text(str(seen + 1))
                if seen < params.flaky_times:
                    raise RuntimeError(f"flaky attempt {seen + 1}")
            data = json.loads((source.dir(shard.name) / "values.json").read_text())
            values = [v + params.add for v in data["values"]]
            (ctx.out(shard) / "values.json").write_text(json.dumps({"values": values}))
            time.sleep(params.sleep)


@dataclass(frozen=True, kw_only=True)
class SumParams:
    """Attributes:
    precision: digits kept.
    """

    precision: int = 6


@register("toy_sum")
class ToySum(Stage):
    """One shard `all`: the sum of every upstream value."""

    version = "1"
    Params = SumParams

    def plan(self, upstream, params):
        inputs = {up.id: tuple(up.shards) for up in upstream}
        return [ShardPlan("all", inputs=inputs)]

    def run(self, shards, upstream, params, ctx):
        (shard,) = shards
        total = 0.0
        for up in upstream:
            for name in shard.inputs[up.id]:
                total += sum(json.loads((up.dir(name) / "values.json").read_text())["values"])
        (ctx.out(shard) / "sum.json").write_text(json.dumps(round(total, params.precision)))
