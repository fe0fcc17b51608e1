"""Toy pipeline texts and helpers shared by the engine and CLI tests."""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent

TOY = """\
name: toy
seed: 7
outputs: {out}
plugins: [toystages]
stages:
  - id: source
    uses: toy_source
    with: {n: 6, size: 3}
  - id: plus
    uses: toy_map
    needs: [source]
    with: {add: 1.0}
  - id: total
    uses: toy_sum
    needs: [plus]
"""


def write(folder: Path, text: str = TOY, out: str = "out", name: str = "pipe.yaml") -> Path:
    """Write a pipeline YAML into folder; `{out}` becomes folder/out (absolute)."""
    path = folder / name
    path.write_text(text.replace("{out}", str(folder / out)))
    return path


def tree_bytes(root: Path) -> dict[str, bytes]:
    """Return every data file below root (timing.json and run.json left out) by path."""
    return {
        p.relative_to(root).as_posix(): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file() and p.name not in ("timing.json", "run.json", ".lock")
    }


# Key ingredients of a made-up shard, for the store and key tests.
INGREDIENTS = {
    "stage": "toy",
    "version": "1",
    "code": {"m": "0"},
    "params": {"a": 1},
    "inputs": {},
    "files": {"x.obj": "abc"},
    "meta": {},
    "packages": {"numpy": "2"},
    "seed": 7,
}
