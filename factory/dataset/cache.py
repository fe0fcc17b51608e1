"""Decoded training cache: every episode's step arrays, concatenated and memory-mapped.

Training never decodes MCAP per step. On first use the cache decodes every episode once
into `<key>.npy` files (one per step key, all episodes concatenated along steps) plus
`index.json` (episode order and step offsets); later opens memory-map them. The cache
folder is named by a hash of the dataset's actual file hashes, so a changed file builds
a new cache. A file whose hash differs from the manifest, or that cannot be decoded, is
left out (with a warning naming it) and the rest of the dataset still loads.

The cache lives under `$DEXFACTORY_CACHE` (default `~/.cache/dexfactory`), never inside
the dataset folder, which is a committed, hashed pipeline output.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from factory.dataset.reader import CorruptFile, read_episodes
from factory.dataset.types import EpisodeMeta
from factory.dataset.writer import file_sha256

logger = logging.getLogger(__name__)

CACHE_VERSION = "1"
CACHE_ENV = "DEXFACTORY_CACHE"


def cache_root() -> Path:
    """Return the folder holding decoded caches (`$DEXFACTORY_CACHE` or ~/.cache/dexfactory)."""
    root = os.environ.get(CACHE_ENV)
    return Path(root) if root else Path.home() / ".cache" / "dexfactory"


@dataclass(frozen=True)
class DecodedCache:
    """Memory-mapped step arrays of the decodable episodes.

    Attributes:
        folder: the cache folder.
        episodes: (nepisode,) dataset episode indices held, in order.
        offsets: (nepisode + 1,) first step of each episode in the arrays; the last entry
            is the total number of steps `N`.
        arrays: step key -> (N, ...) read-only memory-mapped array, recorded dtype.
        skipped: files left out, with the reason.

    """

    folder: Path
    episodes: np.ndarray
    offsets: np.ndarray
    arrays: dict[str, np.ndarray]
    skipped: dict[str, str]

    def steps(self, episode: int) -> dict[str, np.ndarray]:
        """Return views of one episode's arrays (by dataset episode index)."""
        position = int(np.searchsorted(self.episodes, episode))
        if position >= len(self.episodes) or self.episodes[position] != episode:
            raise KeyError(f"episode {episode} is not in the cache")
        lo, hi = self.offsets[position], self.offsets[position + 1]
        return {k: v[lo:hi] for k, v in self.arrays.items()}


def _key(hashes: list[tuple[str, str]]) -> str:
    record = json.dumps({"version": CACHE_VERSION, "files": sorted(hashes)}, sort_keys=True)
    return hashlib.sha256(record.encode()).hexdigest()[:24]


def open_cache(
    folder: Path,
    files: list[dict],
    episodes: list[EpisodeMeta],
    root: Path | None = None,
) -> DecodedCache:
    """Open the decoded cache of a dataset, building it on first use.

    Args:
        folder: the dataset folder.
        files: the manifest's file entries (`name`, `sha256`).
        episodes: every episode's metadata, by index.
        root: cache root (default `cache_root()`).

    Returns:
        The cache, holding every episode of every intact file.

    """
    actual = {}
    for entry in files:
        path = folder / entry["name"]
        actual[entry["name"]] = file_sha256(path) if path.exists() else "missing"
    target = (root or cache_root()) / _key(sorted(actual.items()))
    if not (target / "index.json").exists():
        _build(folder, files, episodes, actual, target)
    return _load(target)


def _build(
    folder: Path,
    files: list[dict],
    episodes: list[EpisodeMeta],
    actual: dict[str, str],
    target: Path,
) -> None:
    skipped: dict[str, str] = {}
    good = []
    for entry in files:
        name = entry["name"]
        if actual[name] == "missing":
            skipped[name] = "missing"
        elif actual[name] != entry["sha256"]:
            skipped[name] = "sha256 differs from the manifest"
        else:
            good.append(name)
    chosen = [e for e in episodes if e.file in good]
    total = sum(e.nstep for e in chosen)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=target.parent))
    arrays: dict[str, np.ndarray] = {}
    held, offsets, used = [], [0], 0
    for name in good:
        metas = [e for e in chosen if e.file == name]
        try:
            for meta, steps in read_episodes(folder / name, metas):
                for key, value in steps.items():
                    if key not in arrays:
                        arrays[key] = np.lib.format.open_memmap(
                            tmp / f"{key}.npy",
                            mode="w+",
                            dtype=value.dtype,
                            shape=(total, *value.shape[1:]),
                        )
                    arrays[key][used : used + len(value)] = value
                used += meta.nstep
                held.append(meta.index)
                offsets.append(used)
        except CorruptFile as exc:  # raised before any of the file's episodes is yielded
            skipped[name] = str(exc)
    for name, reason in skipped.items():
        logger.warning("decoded cache: leaving out %s (%s)", name, reason)
    for value in arrays.values():
        value.flush()
    index = {"episodes": held, "offsets": offsets, "steps": used, "skipped": skipped}
    (tmp / "index.json").write_text(json.dumps(index))
    try:
        tmp.rename(target)
    except OSError:  # another process built it first
        shutil.rmtree(tmp, ignore_errors=True)


def _load(target: Path) -> DecodedCache:
    index = json.loads((target / "index.json").read_text())
    used = index["steps"]
    arrays = {p.stem: np.load(p, mmap_mode="r")[:used] for p in sorted(target.glob("*.npy"))}
    return DecodedCache(
        folder=target,
        episodes=np.array(index["episodes"], np.int64),
        offsets=np.array(index["offsets"], np.int64),
        arrays=arrays,
        skipped=index["skipped"],
    )
