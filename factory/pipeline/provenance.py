"""`run.json`: the provenance record of the last run, next to the outputs.

Per stage: type, version, params, code hashes. Per shard: key, parents (the upstream
shards it read), what this run did with it (`cached`, `built`, `failed`, `skipped`, or
its planned state when the stage was not selected), timing, host and device. Failures
are carried forward until the shard is built, so `factory status` can show them.
"""

from __future__ import annotations

import json
import platform
import socket
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from factory.pipeline import keys as _keys
from factory.pipeline.cache import Store, write_json
from factory.pipeline.params import to_json

if TYPE_CHECKING:
    from factory.pipeline.executors import Outcome
    from factory.pipeline.runner import Plan, RunOptions, ShardStatus

RUN_JSON = "run.json"
SCHEMA = "run/v1"


def _previous(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return data.get("stages", {}) if isinstance(data, dict) else {}


def _timing(previous: dict, stage_id: str, shard: ShardStatus, store: Store) -> dict:
    """Return a cached shard's timing: from the last run.json if it knew the shard."""
    try:
        record = previous[stage_id]["shards"][shard.name]
    except (KeyError, TypeError):
        record = None
    if isinstance(record, dict) and record.get("key") == shard.key and record.get("timing"):
        return record["timing"]
    return store.timing(stage_id, shard.name)


def write(
    plan: Plan,
    options: RunOptions,
    outcomes: Mapping[str, Outcome],
    failed: Mapping[str, str],
    skipped: set[str],
    started: float,
    status: str,
) -> None:
    """Write `<outputs>/run.json` atomically.

    Args:
        plan: the plan that ran.
        options: how it ran.
        outcomes: `stage[shard]` -> outcome of every shard built now.
        failed: `stage[shard]` -> error of every shard that failed now.
        skipped: `stage[shard]` of shards skipped because an input failed.
        started: `time.time()` at the start.
        status: `ok`, `failed` or `interrupted`.
    """
    spec = plan.spec
    store = Store(spec.outputs)
    previous = _previous(spec.outputs / RUN_JSON)
    failures: dict[str, dict] = {}
    stages = {}
    for stage in plan.stages:
        shards = {}
        for shard in stage.shards:
            label = f"{stage.id}[{shard.name}]"
            if label in outcomes:
                did, timing = "built", outcomes[label].timing
            elif label in failed:
                did, timing = "failed", {}
                failures[label] = {"key": shard.key, "error": failed[label]}
            elif label in skipped:
                did, timing = "skipped", {}
            elif shard.state == "cached":
                did, timing = "cached", _timing(previous, stage.id, shard, store)
            else:
                did, timing = shard.state, {}
                if shard.state == "failed":
                    failures[label] = {"key": shard.key, "error": shard.reasons[0][8:]}
            shards[shard.name] = {
                "key": shard.key,
                "state": did,
                "parents": shard.inputs,
                "files": shard.ingredients["files"],
                "meta": shard.ingredients["meta"],
                "timing": timing,
            }
        stages[stage.id] = {
            "uses": stage.spec.uses,
            "version": str(stage.spec.cls.version),
            "params": to_json(stage.spec.params),
            "code": stage.code,
            "selected": stage.selected,
            "shards": shards,
        }
    record = {
        "schema": SCHEMA,
        "pipeline": spec.name,
        "path": str(spec.path),
        "outputs": str(spec.outputs),
        "command": options.command,
        "status": status,
        "started": started,
        "wall_s": time.time() - started,
        "host": socket.gethostname(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "device": options.device,
        "executor": options.executor,
        "jobs": options.jobs,
        "packages": _keys.package_versions(),
        "failures": failures,
        "stages": stages,
    }
    spec.outputs.mkdir(parents=True, exist_ok=True)
    write_json(spec.outputs / RUN_JSON, record, indent=None)
