"""`factory status PIPELINE`: per stage, how many shards are cached, stale, missing, failed."""

from __future__ import annotations

import argparse
import json
import sys

from factory.cli.run import add_pipeline_arguments


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the `status` verb."""
    parser = subparsers.add_parser(
        "status", help="show what is built, stale, missing or failed", description=__doc__
    )
    add_pipeline_arguments(parser)
    parser.add_argument("--json", action="store_true", help="the plan as JSON")
    parser.add_argument(
        "--verify", action="store_true", help="check sha256 of cached files, not only sizes"
    )
    parser.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    """Print the status table (or JSON) of a pipeline's outputs."""
    from factory import pipeline
    from factory.pipeline import render

    spec = pipeline.load(args.pipeline, args.set)
    planned = pipeline.plan(spec, pipeline.Selection(verify=args.verify))
    if args.json:
        json.dump(planned.to_json(), sys.stdout, indent=1)
        print()
    else:
        print(render.status_table(planned, getattr(args, "verbose", False)))
    return 0
