"""Regenerate the committed procedural object set in `assets/objects/`.

    python scripts/generate_objects.py            # seed 0, the committed set
    python scripts/generate_objects.py --check    # exit 1 if the files differ

Writes `<id>.obj` per object and `manifest.json` (id, kind, drawn parameters, file,
sha256, vertex and triangle counts). Output is byte-identical for a given seed.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

from factory.geometry.io import format_obj
from factory.geometry.procedural import describe_set, generate_set
from factory.geometry.sources import PROCEDURAL_DIR, PROCEDURAL_LICENSE


def build(seed: int) -> dict[str, str]:
    """Return file name -> text of the whole set."""
    files: dict[str, str] = {}
    entries = []
    for obj in generate_set(seed):
        text = format_obj(obj.mesh)
        name = f"{obj.id}.obj"
        files[name] = text
        entries.append(
            {
                "id": obj.id,
                "kind": obj.kind,
                "params": obj.params,
                "file": name,
                "sha256": hashlib.sha256(text.encode()).hexdigest(),
                "nvert": obj.mesh.nvert,
                "nface": obj.mesh.nface,
            }
        )
    manifest = {
        "schema": "procedural/v1",
        "seed": seed,
        "generator": "scripts/generate_objects.py",
        "license": PROCEDURAL_LICENSE,
        "catalogue": describe_set(),
        "objects": entries,
    }
    files["manifest.json"] = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    return files


def main() -> int:
    """Write (or with --check compare) the procedural set; return the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=PROCEDURAL_DIR)
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    args = parser.parse_args()
    files = build(args.seed)
    if args.check:
        stale = [
            n
            for n, t in files.items()
            if not (args.out / n).is_file() or (args.out / n).read_text() != t
        ]
        for name in stale:
            print(f"{args.out / name}: differs from the generator", file=sys.stderr)
        return 1 if stale else 0
    args.out.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (args.out / name).write_text(text)
    print(f"wrote {len(files) - 1} objects and manifest.json to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
