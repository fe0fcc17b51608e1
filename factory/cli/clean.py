"""`factory clean PIPELINE`: remove unreferenced or corrupted shards and leftover tmp."""

from __future__ import annotations

import argparse

from factory.cli.run import add_pipeline_arguments


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the `clean` verb."""
    parser = subparsers.add_parser(
        "clean", help="remove unreferenced or corrupted shards", description=__doc__
    )
    add_pipeline_arguments(parser)
    parser.add_argument(
        "--verify", action="store_true", help="check sha256 of every file, not only sizes"
    )
    parser.add_argument("-n", "--dry-run", action="store_true", help="only say what would go")
    parser.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    """Clean a pipeline's outputs folder (holding its lock)."""
    from factory import pipeline
    from factory.pipeline.clean import clean
    from factory.pipeline.lock import Lock

    spec = pipeline.load(args.pipeline, args.set)
    planned = pipeline.plan(spec)
    verb = "would remove" if args.dry_run else "removed"
    if args.dry_run:
        result = clean(planned, args.verify, dry_run=True)
    else:
        with Lock(spec.outputs):
            result = clean(planned, args.verify, dry_run=False)
    for item in result.unreferenced:
        print(f"{verb} unreferenced {item}")
    for item in result.corrupted:
        print(f"{verb} corrupted {item}")
    print(
        f"{verb} {len(result.unreferenced)} unreferenced, {len(result.corrupted)} corrupted,"
        f" {result.tmp} temporary"
    )
    return 0
