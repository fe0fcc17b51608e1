"""A torch `Dataset` of training windows over the decoded cache, with LeRobot's batch keys.

Each item is anchored at one step `s` of one episode and holds `history` (K) steps of
observations ending at `s` (after the episode's first step, with `first_step`) and
`horizon` (H) actions starting at `s`. Near an episode's
start the history repeats the first step; near its end the actions repeat the last one
and `action_is_pad` marks them, as LeRobot's `delta_timestamps` windows do. Keys follow
LeRobot (`factory.dataset.features`): `observation.state`, `observation.tactile`,
`observation.images.<cam>` (float CHW in [0, 1]), `action`, `timestamp`, ... Float arrays
are normalised with the dataset's stored statistics (`(x - mean) / std`; an element whose
std is below `STD_FLOOR`, a constant one, is only centred); `unnormalize` inverts it.

A plain `DataLoader(windows, batch_size=B)` works: `__getitems__` gathers the whole batch
with one fancy index per key and hands the default collate per-item views of it.
`batch(indices)` returns that gathered batch directly (the fastest path).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
import torch

from factory.dataset import features, topics
from factory.dataset.cache import DecodedCache
from factory.dataset.types import KeyStats

logger = logging.getLogger(__name__)

DEFAULT_OBS = (topics.QPOS, topics.OBJECT_POSE)
STD_FLOOR = 1e-6  # below this an element counts as constant (its std is float rounding)


def scale_of(stats: KeyStats) -> tuple[np.ndarray, np.ndarray]:
    """Return (mean, std) of a key as float32, a constant element's std set to one."""
    std = np.where(stats.std > STD_FLOOR, stats.std, 1.0)
    return stats.mean.astype(np.float32), std.astype(np.float32)


def as_feature(values: np.ndarray) -> torch.Tensor:
    """Return recorded step values as a batch tensor, as training and evaluation both read them.

    Images (uint8 (..., h, w, 3)) become float (..., 3, h, w) in [0, 1]; everything else
    float32.
    """
    if values.dtype == np.uint8:
        image = torch.from_numpy(np.ascontiguousarray(values)).movedim(-1, -3)
        return image.to(torch.float32).div_(255.0)
    return torch.from_numpy(np.ascontiguousarray(values, dtype=np.float32))


class WindowDataset(torch.utils.data.Dataset):
    """Windows of K observation steps and H future actions, one per step of each episode.

    Items are dicts (LeRobot's keys, `factory.dataset.features`):
        `observation.state` etc.: (K, ...) float32, normalised (K + 1 with `first_step`);
        `observation.images.<cam>`: (K, 3, h, w) float32 in [0, 1];
        `action`: (H, na) float32, normalised;
        `action_is_pad`: (H,) bool, True past the episode's end;
        `timestamp`: () float32, s since the episode's first step;
        `episode_index`, `frame_index`, `index`: () int64;
        `task`: str.
    `batch(indices)` returns the same keys with a leading batch dimension (`task` a list).
    """

    def __init__(
        self,
        cache: DecodedCache,
        stats: dict[str, KeyStats],
        *,
        episodes: Sequence[int] | None = None,
        obs_keys: Sequence[str] = DEFAULT_OBS,
        history: int = 1,
        horizon: int = 16,
        normalize: bool = True,
        tasks: Sequence[str] = (),
        first_step: bool = False,
    ):
        """Index the windows.

        Args:
            cache: the decoded cache.
            stats: normalisation statistics by step key (the manifest's `stats`).
            episodes: dataset episode indices to draw from (default: all in the cache).
            obs_keys: step keys returned as observations (`qpos`, `tactile`, `rgb_front`).
            history: K, observation steps per window (>= 1).
            horizon: H, future actions per window (>= 1).
            normalize: apply `(x - mean) / std` to float keys with statistics.
            tasks: instruction per dataset episode index (default: empty strings).
            first_step: each window's observations start with the episode's first step
                (K + 1 steps in all).

        Raises:
            ValueError: K or H < 1, or a key the cache does not hold.

        """
        if history < 1 or horizon < 1:
            raise ValueError(f"history {history} and horizon {horizon} must both be >= 1")
        missing = [k for k in (*obs_keys, topics.ACTION_KEY) if k not in cache.arrays]
        if missing:
            raise ValueError(
                f"keys {missing} are not in the dataset (expected some of "
                f"{', '.join(sorted(cache.arrays))})"
            )
        self.cache = cache
        self.obs_keys = tuple(obs_keys)
        self.history = history
        self.horizon = horizon
        self.tasks = tuple(tasks)
        wanted = cache.episodes if episodes is None else np.asarray(episodes, np.int64)
        position = np.flatnonzero(np.isin(cache.episodes, wanted))
        starts = cache.offsets[position]
        ends = cache.offsets[position + 1]
        lengths = ends - starts
        self._anchor = np.concatenate(
            [np.arange(a, b) for a, b in zip(starts, ends, strict=True)] or [np.zeros(0, int)]
        ).astype(np.int64)  # (nwindow,) global step of each window's anchor
        self._start = np.repeat(starts, lengths)  # (nwindow,)
        self._last = np.repeat(ends - 1, lengths)  # (nwindow,)
        self._episode = np.repeat(cache.episodes[position], lengths)
        self._hist = np.arange(-history + 1, 1)  # (K,)
        self._first_step = first_step
        self._future = np.arange(horizon)  # (H,)
        self._scale: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for key in (*self.obs_keys, topics.ACTION_KEY):
            if normalize and key in stats and cache.arrays[key].dtype.kind == "f":
                self._scale[key] = scale_of(stats[key])

    def __len__(self) -> int:
        return len(self._anchor)

    def _prepare(self, key: str, values: np.ndarray) -> torch.Tensor:
        if key in self._scale:
            mean, std = self._scale[key]
            values = (values.astype(np.float32, copy=False) - mean) / std
        return as_feature(values)

    def unnormalize(self, feature: str, values: torch.Tensor) -> torch.Tensor:
        """Return a normalised batch value (`action`, `observation.state`) in recorded units."""
        key = features.step_key(feature)
        if key not in self._scale:
            return values
        mean, std = (torch.from_numpy(a).to(values) for a in self._scale[key])
        return values * std + mean

    def batch(self, indices: Sequence[int]) -> dict:
        """Return a batch of windows (leading dimension B = len(indices))."""
        i = np.asarray(indices, np.int64)
        anchor, start, last = self._anchor[i], self._start[i], self._last[i]  # (B,)
        hist = np.maximum(anchor[:, None] + self._hist, start[:, None])  # (B, K)
        if self._first_step:
            hist = np.concatenate([start[:, None], hist], axis=1)  # (B, K + 1)
        future = anchor[:, None] + self._future  # (B, H)
        pad = future > last[:, None]  # (B, H)
        future = np.minimum(future, last[:, None])
        arrays = self.cache.arrays
        batch = {
            features.feature_name(key): self._prepare(
                key, arrays[key][hist.ravel()].reshape(*hist.shape, *arrays[key].shape[1:])
            )
            for key in self.obs_keys
        }
        action = arrays[topics.ACTION_KEY][future.ravel()].reshape(
            *future.shape, *arrays[topics.ACTION_KEY].shape[1:]
        )
        batch[features.ACTION] = self._prepare(topics.ACTION_KEY, action)
        batch[features.ACTION_IS_PAD] = torch.from_numpy(pad)
        t = arrays[topics.T]
        batch[features.TIMESTAMP] = torch.from_numpy((t[anchor] - t[start]).astype(np.float32))
        batch[features.FRAME_INDEX] = torch.from_numpy(anchor - start)
        batch[features.EPISODE_INDEX] = torch.from_numpy(self._episode[i])
        batch[features.INDEX] = torch.from_numpy(anchor)
        episodes = self._episode[i].tolist()
        batch[features.TASK] = [self.tasks[e] if e < len(self.tasks) else "" for e in episodes]
        return batch

    def __getitems__(self, indices: Sequence[int]) -> list[dict]:
        """Return the windows as items for the default collate (views of one gathered batch)."""
        batch = self.batch(indices)
        return [{k: v[b] for k, v in batch.items()} for b in range(len(indices))]

    def __getitem__(self, index: int) -> dict:
        if not -len(self) <= index < len(self):
            raise IndexError(f"window {index} out of range ({len(self)} windows)")
        return {k: v[0] for k, v in self.batch([index % len(self)]).items()}
