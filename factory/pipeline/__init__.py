"""The engine: pipeline specs, the artifact cache, planning and execution.

It knows nothing about grasps: stage types register themselves (`stage.register`) and
are imported by name when a pipeline uses them.
"""

from factory.pipeline.runner import Plan, RunOptions, Selection, execute, plan, run
from factory.pipeline.spec import PipelineSpec, StageSpec, load
from factory.pipeline.stage import RunContext, ShardPlan, Stage, Upstream, register

__all__ = [
    "PipelineSpec",
    "Plan",
    "RunContext",
    "RunOptions",
    "Selection",
    "ShardPlan",
    "Stage",
    "StageSpec",
    "Upstream",
    "execute",
    "load",
    "plan",
    "register",
    "run",
]
