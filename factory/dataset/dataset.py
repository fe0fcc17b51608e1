"""`factory.dataset.open(path)`: a dataset's episodes, grasps, splits and statistics.

A thin facade over the manifest (`manifest.py`), the MCAP reader (`reader.py`), the
decoded cache (`cache.py`) and the torch windows (`torch_dataset.py`, imported only when
asked for). Opening reads `dataset.json` only; nothing is decoded until asked.
"""

from __future__ import annotations

import logging
import zipfile
import zlib
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from factory.dataset import manifest, topics
from factory.dataset.reader import CorruptFile, read_episode, read_episodes_meta
from factory.dataset.types import EpisodeMeta, KeyStats
from factory.errors import FactoryError, InputError

if TYPE_CHECKING:
    from factory.dataset.cache import DecodedCache
    from factory.dataset.torch_dataset import WindowDataset

logger = logging.getLogger(__name__)


class Dataset:
    """An exported dataset.

    Attributes:
        folder: the dataset folder (holding `dataset.json` and the MCAP files).
        manifest: the parsed `dataset.json` (empty for a lone MCAP file).
        episodes: every episode's metadata, by index.
        stats: normalisation statistics by step key (train split).

    """

    def __init__(self, folder: Path, manifest_: dict[str, Any], episodes: list[EpisodeMeta]):
        self.folder = folder
        self.manifest = manifest_
        self.episodes = episodes
        self.stats: dict[str, KeyStats] = manifest.stats_from_json(manifest_.get("stats", {}))
        self._grasps: dict[str, np.ndarray] | None = None

    def __len__(self) -> int:
        return len(self.episodes)

    def __repr__(self) -> str:
        return f"Dataset({str(self.folder)!r}, {len(self.episodes)} episodes)"

    @property
    def fps(self) -> float:
        """Control and recording rate, Hz (`fps` of `dataset.json`; 0 when unknown)."""
        return float(self.manifest.get("fps", 0.0))

    @property
    def hand(self) -> str:
        """Hand pack name."""
        return self.manifest.get("hand", self.episodes[0].hand if self.episodes else "")

    def split(self, name: str) -> list[EpisodeMeta]:
        """Return the episodes of a split (`train`, `val`, `test`).

        Raises:
            InputError: unknown split name.

        """
        if name not in topics.SPLITS:
            raise InputError(f"split: got {name!r} (expected one of {', '.join(topics.SPLITS)})")
        return [e for e in self.episodes if e.split == name]

    def episode(self, index: int) -> dict[str, np.ndarray]:
        """Decode one episode's step arrays, exactly as recorded.

        Raises:
            FactoryError: the file holding it is damaged (named in the message).

        """
        meta = self.episodes[index]
        try:
            return read_episode(self.folder / meta.file, meta)
        except CorruptFile as exc:  # its message starts with the file name
            raise FactoryError(f"{self.folder}/{exc}") from None
        except OSError as exc:
            raise FactoryError(f"{self.folder / meta.file}: {exc.strerror}") from None

    def __iter__(self) -> Iterator[tuple[EpisodeMeta, dict[str, np.ndarray]]]:
        """Yield (metadata, step arrays) per episode, skipping damaged files with a warning.

        A file whose sha256 differs from the manifest is skipped whole, as the decoded cache
        (and so `torch()`) leaves it out, even where its episodes would still decode.
        """
        problems: dict[str, str | None] = {}
        for meta in self.episodes:
            if meta.file not in problems:
                problems[meta.file] = self._file_problem(meta.file)
            if problems[meta.file] is not None:
                logger.warning(
                    "skipping episode %d: %s: %s", meta.index, meta.file, problems[meta.file]
                )
                continue
            try:
                yield meta, read_episode(self.folder / meta.file, meta)
            except (CorruptFile, OSError) as exc:
                logger.warning("skipping episode %d: %s", meta.index, exc)

    def _file_problem(self, name: str) -> str | None:
        """Return why a file fails its manifest checksum (None if it passes, or no manifest)."""
        from factory.dataset.writer import file_sha256

        expected = {f["name"]: f["sha256"] for f in self.manifest.get("files", [])}
        if name not in expected:
            return None
        path = self.folder / name
        if not path.exists():
            return "missing"
        if file_sha256(path) != expected[name]:
            return "sha256 differs from the manifest"
        return None

    @property
    def grasps(self) -> dict[str, np.ndarray]:
        """The grasp-level export (`grasps.npz`): validated grasps with their metrics.

        Raises:
            InputError: the dataset has no grasp export.
            FactoryError: the file is damaged (named in the message).

        """
        if self._grasps is None:
            path = self.folder / topics.GRASPS_FILE
            if not path.exists():
                raise InputError(f"{path}: this dataset has no grasp export")
            try:
                with np.load(path, allow_pickle=False) as npz:
                    self._grasps = {k: npz[k] for k in npz.files}
            except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
                raise FactoryError(
                    f"{path}: damaged grasp export ({exc}) (expected the .npz archive the"
                    " export wrote; re-run the export stage)"
                ) from None
        return self._grasps

    def cache(self, root: Path | None = None) -> DecodedCache:
        """Return the decoded, memory-mapped training cache (built on first use)."""
        from factory.dataset.cache import open_cache

        files = self.manifest.get("files")
        if files is None:
            raise InputError(f"{self.folder}: a lone MCAP file has no manifest to cache")
        return open_cache(self.folder, files, self.episodes, root)

    def torch(
        self,
        split: str | None = "train",
        *,
        obs_keys: tuple[str, ...] | None = None,
        history: int = 1,
        horizon: int = 16,
        normalize: bool = True,
        success_only: bool = False,
        cache_root: Path | None = None,
        first_step: bool = False,
    ) -> WindowDataset:
        """Return a torch `Dataset` of windows (K history steps, H future actions).

        Args:
            split: `train`, `val`, `test`, or None for every episode.
            obs_keys: observation step keys (default `qpos`, `object_pose`); batches name
                them as LeRobot does (`factory.dataset.features`).
            history: K.
            horizon: H.
            normalize: normalise with the stored statistics.
            success_only: only episodes whose rollout succeeded (filtered behaviour cloning).
            cache_root: where the decoded cache lives (default `$DEXFACTORY_CACHE`).
            first_step: windows start with the episode's first observation (K + 1 steps).

        """
        from factory.dataset.torch_dataset import DEFAULT_OBS, WindowDataset

        chosen = self.episodes if split is None else self.split(split)
        episodes = [e.index for e in chosen if e.success or not success_only]
        return WindowDataset(
            self.cache(cache_root),
            self.stats,
            episodes=episodes,
            obs_keys=obs_keys or DEFAULT_OBS,
            history=history,
            horizon=horizon,
            normalize=normalize,
            tasks=[e.task for e in self.episodes],
            first_step=first_step,
        )


def find_dataset(path: Path | str) -> Path:
    """Return the dataset folder `path` names: itself, or the one dataset below it.

    A run's outputs folder (`outputs/quickstart`) and its export stage's folder
    (`outputs/quickstart/export`) hold the dataset one or two levels down, in the export
    stage's `dataset` shard.

    Raises:
        InputError: no dataset there, or several (each named).

    """
    path = Path(path)
    if (path / topics.DATASET_MANIFEST).is_file():
        return path
    if not path.is_dir():
        raise InputError(f"{path}: no such dataset (expected a dataset folder or an .mcap file)")
    found = sorted(
        {
            p.parent
            for pattern in ("*/" + topics.DATASET_MANIFEST, "*/*/" + topics.DATASET_MANIFEST)
            for p in path.glob(pattern)
            if not any(part.startswith(".") for part in p.relative_to(path).parts)
        }
    )
    if len(found) == 1:
        return found[0]
    if found:
        raise InputError(
            f"{path}: holds {len(found)} datasets (expected one of "
            f"{', '.join(str(f) for f in found)})"
        )
    raise InputError(
        f"{path}: no {topics.DATASET_MANIFEST} here or below (expected the dataset folder of"
        " an export stage, <outputs>/<export stage id>/dataset)"
    )


def open_dataset(path: Path | str) -> Dataset:
    """Open a dataset folder (an export stage's output) or a single MCAP file of one.

    A run's outputs folder or its export stage's folder opens the dataset inside it. A
    lone MCAP file's episodes take their splits from the `dataset.json` beside it, if any.

    Raises:
        InputError: the path is neither, or its manifest is unreadable.

    """
    path = Path(path)
    if path.is_file() and path.suffix == ".mcap":
        try:
            episodes = read_episodes_meta(path)
        except CorruptFile as exc:
            raise InputError(f"{path}: {exc}") from None
        return Dataset(path.parent, {}, _with_splits(episodes, path.parent))
    folder = find_dataset(path)
    record = manifest.read(folder)
    episodes = [manifest.episode_from_json(e) for e in record["episodes"]]
    return Dataset(folder, record, episodes)


def _with_splits(episodes: list[EpisodeMeta], folder: Path) -> list[EpisodeMeta]:
    """Return MCAP episode metadata with the split the manifest beside the file gives."""
    if not (folder / topics.DATASET_MANIFEST).is_file():
        return episodes
    try:
        listed = manifest.read(folder)["episodes"]
    except (InputError, KeyError):
        return episodes
    splits = {(e.get("file"), e.get("index")): e.get("split", "") for e in listed}
    return [replace(e, split=splits.get((e.file, e.index), e.split)) for e in episodes]
