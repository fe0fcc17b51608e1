"""A torch `Dataset` of training windows over the decoded cache.

Each item is anchored at one step `s` of one episode and holds `history` (K) steps of
observations ending at `s` and `horizon` (H) actions starting at `s`. Near an episode's
start the history repeats the first step; near its end the actions repeat the last one
and `action_is_pad` marks them, as LeRobot's `delta_timestamps` windows do. Arrays are
normalised with the dataset's stored statistics (`(x - mean) / std`; an element whose
std is below `STD_FLOOR`, a constant one, is only centred).

Batched reads are the fast path: `__getitems__` gathers a whole batch with one fancy
index per key, and `collate` passes that batch through the `DataLoader` unchanged.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
import torch

from factory.dataset import topics
from factory.dataset.cache import DecodedCache
from factory.dataset.types import KeyStats

logger = logging.getLogger(__name__)

OBS_PREFIX = "observation."
ACTION = "action"
ACTION_IS_PAD = "action_is_pad"
EPISODE = "episode_index"
STEP = "frame_index"
DEFAULT_OBS = (topics.QPOS, topics.OBJECT_POSE)
STD_FLOOR = 1e-6  # below this an element counts as constant (its std is float rounding)


class WindowDataset(torch.utils.data.Dataset):
    """Windows of K observation steps and H future actions, one per step of each episode.

    Items are dicts of tensors:
        `observation.<key>`: (K, ...) float32, normalised (uint8 images stay uint8);
        `action`: (H, na) float32, normalised;
        `action_is_pad`: (H,) bool, True past the episode's end;
        `episode_index`, `frame_index`: () int64.
    A batch from `__getitems__` has a leading batch dimension on each.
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
    ):
        """Index the windows.

        Args:
            cache: the decoded cache.
            stats: normalisation statistics by step key (the manifest's `stats`).
            episodes: dataset episode indices to draw from (default: all in the cache).
            obs_keys: step keys returned as observations.
            history: K, observation steps per window (>= 1).
            horizon: H, future actions per window (>= 1).
            normalize: apply `(x - mean) / std` to float keys with statistics.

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
        self._future = np.arange(horizon)  # (H,)
        self._scale: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for key in (*self.obs_keys, topics.ACTION_KEY):
            if normalize and key in stats and cache.arrays[key].dtype.kind == "f":
                std = np.where(stats[key].std > STD_FLOOR, stats[key].std, 1.0)
                self._scale[key] = (
                    stats[key].mean.astype(np.float32),
                    (1.0 / std).astype(np.float32),
                )

    def __len__(self) -> int:
        return len(self._anchor)

    def _prepare(self, key: str, values: np.ndarray) -> torch.Tensor:
        if values.dtype == np.uint8:
            return torch.from_numpy(values)
        values = values.astype(np.float32, copy=False)
        if key in self._scale:
            mean, inv_std = self._scale[key]
            values = (values - mean) * inv_std
        return torch.from_numpy(values)

    def __getitems__(self, indices: Sequence[int]) -> dict[str, torch.Tensor]:
        """Return a batch of windows (leading dimension B = len(indices))."""
        i = np.asarray(indices, np.int64)
        anchor, start, last = self._anchor[i], self._start[i], self._last[i]  # (B,)
        hist = np.maximum(anchor[:, None] + self._hist, start[:, None])  # (B, K)
        future = anchor[:, None] + self._future  # (B, H)
        pad = future > last[:, None]  # (B, H)
        future = np.minimum(future, last[:, None])
        arrays = self.cache.arrays
        batch = {
            OBS_PREFIX + key: self._prepare(
                key, arrays[key][hist.ravel()].reshape(*hist.shape, *arrays[key].shape[1:])
            )
            for key in self.obs_keys
        }
        action = arrays[topics.ACTION_KEY][future.ravel()].reshape(
            *future.shape, *arrays[topics.ACTION_KEY].shape[1:]
        )
        batch[ACTION] = self._prepare(topics.ACTION_KEY, action)
        batch[ACTION_IS_PAD] = torch.from_numpy(pad)
        batch[EPISODE] = torch.from_numpy(self._episode[i])
        batch[STEP] = torch.from_numpy(anchor - start)
        return batch

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        if not -len(self) <= index < len(self):
            raise IndexError(f"window {index} out of range ({len(self)} windows)")
        return {k: v[0] for k, v in self.__getitems__([index % len(self)]).items()}

    @staticmethod
    def collate(batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Pass a `__getitems__` batch through a `DataLoader` (use as its `collate_fn`)."""
        return batch
