"""Text renderings of a `Plan`: the dry run, the status table and the DAG."""

from __future__ import annotations

from collections import defaultdict

from factory.pipeline.cache import Store
from factory.pipeline.runner import CACHED, STATES, Plan, StagePlan
from factory.pipeline.spec import PipelineSpec

_SHOWN = 4


def _groups(stage: StagePlan, verbose: bool) -> list[str]:
    """Return one line per (state, reasons) group of a stage's unbuilt shards."""
    groups: dict[tuple[str, tuple[str, ...]], list[str]] = defaultdict(list)
    for shard in stage.shards:
        if shard.state != CACHED:
            groups[(shard.state, tuple(shard.reasons))].append(shard.name)
    lines = []
    for (state, reasons), names in groups.items():
        limit = len(names) if verbose else _SHOWN
        shown = ", ".join(names[:limit]) + (
            f", +{len(names) - limit} more" if len(names) > limit else ""
        )
        why = list(reasons) if verbose else list(reasons[:_SHOWN])
        more = f"; +{len(reasons) - len(why)} more" if len(reasons) > len(why) else ""
        lines.append(f"  {len(names)} {state} ({'; '.join(why)}{more}): {shown}")
    return lines


def plan_text(plan: Plan, verbose: bool = False) -> str:
    """Render what a run would do and why (`factory run --dry-run`)."""
    lines = [f"pipeline {plan.spec.name}: {plan.todo()} shards to build"]
    for stage in plan.stages:
        counts = stage.counts()
        todo = len(stage.todo())
        note = "" if stage.selected else " (not selected)"
        summary = ", ".join(f"{counts[s]} {s}" for s in STATES if counts[s])
        lines.append(
            f"{stage.id} ({stage.spec.uses}): {len(stage.shards)} shards, {summary or 'none'};"
            f" would run {todo}{note}"
        )
        lines += _groups(stage, verbose)
    return "\n".join(lines)


def status_table(plan: Plan, verbose: bool = False) -> str:
    """Render the per-stage table of `factory status`, with wall times of built shards."""
    store = Store(plan.spec.outputs)
    header = ["stage", "uses", "shards", *STATES, "wall_s"]
    rows = []
    for stage in plan.stages:
        counts = stage.counts()
        wall = sum(
            store.timing(stage.id, s.name).get("wall_s", 0.0)
            for s in stage.shards
            if s.state == CACHED
        )
        rows.append(
            [stage.id, stage.spec.uses, str(len(stage.shards))]
            + [str(counts[s]) for s in STATES]
            + [f"{wall:.1f}"]
        )
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    lines = [f"pipeline {plan.spec.name} ({plan.spec.outputs})"]
    for row in [header, *rows]:
        lines.append(
            "  ".join(
                c.ljust(w) if i < 2 else c.rjust(w)
                for i, (c, w) in enumerate(zip(row, widths, strict=True))
            )
        )
    for stage in plan.stages:
        groups = _groups(stage, verbose)
        if groups:
            lines.append(f"{stage.id}:")
            lines += groups
    return "\n".join(lines)


def dag(spec: PipelineSpec, form: str) -> str:
    """Render the stage graph as `text`, `mermaid` or `dot`."""
    if form == "mermaid":
        lines = ["flowchart LR"]
        lines += [f'  {s.id}["{s.id} ({s.uses})"]' for s in spec.stages]
        lines += [f"  {up} --> {s.id}" for s in spec.stages for up in s.needs]
        return "\n".join(lines)
    if form == "dot":
        lines = [f'digraph "{spec.name}" {{', "  rankdir=LR;"]
        lines += [f'  "{s.id}" [label="{s.id}\\n({s.uses})"];' for s in spec.stages]
        lines += [f'  "{up}" -> "{s.id}";' for s in spec.stages for up in s.needs]
        return "\n".join([*lines, "}"])
    lines = []
    for s in spec.stages:
        needs = f" <- {', '.join(s.needs)}" if s.needs else ""
        lines.append(f"{s.id} ({s.uses}){needs}")
    return "\n".join(lines)
