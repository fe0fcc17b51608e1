"""`factory dag PIPELINE`: the stage graph as text, Mermaid or Graphviz dot."""

from __future__ import annotations

import argparse

from factory.cli.run import add_pipeline_arguments


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the `dag` verb."""
    parser = subparsers.add_parser("dag", help="print the stage graph", description=__doc__)
    add_pipeline_arguments(parser)
    parser.add_argument("--format", choices=("text", "mermaid", "dot"), default="text")
    parser.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    """Print the graph of a validated pipeline."""
    from factory import pipeline
    from factory.pipeline import render

    print(render.dag(pipeline.load(args.pipeline, args.set), args.format))
    return 0
