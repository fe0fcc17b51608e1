"""A synthetic dataset with a known noise floor, as training windows.

Each episode has a latent `z`; its hand state, tactile grids and object pose are fixed
linear maps of `z`, and every action is another linear map of `z` plus white noise of a
known std. The best any policy can do is predict the map, so the normalised L2 loss cannot
fall below the noise's share of each action element's variance: the noise floor.
"""

from __future__ import annotations

import numpy as np
import pytest

from factory.dataset.cache import DecodedCache
from factory.dataset.manifest import StatsAccumulator
from factory.dataset.torch_dataset import WindowDataset
from factory.learn.policies.pretrained import FeatureSpec

NEPISODE, NSTEP, NLATENT, NJOINT = 48, 24, 3, 4
NOISE = 0.05


def _synthetic(seed: int = 0):
    rng = np.random.default_rng(seed)
    maps = {
        "qpos": rng.normal(0, 1, (NLATENT, 7 + NJOINT)),
        "object_pose": rng.normal(0, 1, (NLATENT, 7)),
        "tactile": rng.normal(0, 1, (NLATENT, 2 * 2 * 2 * 3)),
        "action": rng.normal(0, 1, (NLATENT, 7 + NJOINT)),
    }
    shapes = {"qpos": (7 + NJOINT,), "object_pose": (7,), "tactile": (2, 2, 2, 3)}
    arrays = {k: [] for k in (*maps, "t")}
    for _ in range(NEPISODE):
        z = rng.normal(0, 1, NLATENT)
        for key, shape in shapes.items():
            arrays[key].append(
                np.tile((z @ maps[key]).reshape(shape), (NSTEP,) + (1,) * len(shape))
            )
        arrays["action"].append(z @ maps["action"] + rng.normal(0, NOISE, (NSTEP, 7 + NJOINT)))
        arrays["t"].append(np.arange(1, NSTEP + 1) / 30.0)
    arrays = {
        k: np.concatenate(v).astype(np.float32 if k != "t" else np.float64)
        for k, v in arrays.items()
    }
    return arrays


def synthetic_data(folder):
    """(windows factory, FeatureSpec, noise floor of the normalised L2 loss)."""
    arrays = _synthetic()
    offsets = np.arange(NEPISODE + 1) * NSTEP
    cache = DecodedCache(
        folder=folder,
        episodes=np.arange(NEPISODE),
        offsets=offsets,
        arrays=arrays,
        skipped={},
    )
    acc = StatsAccumulator(("qpos", "object_pose", "tactile", "action"))
    for e in range(NEPISODE):
        acc.add({k: v[offsets[e] : offsets[e + 1]] for k, v in arrays.items()})
    stats = acc.result()
    from factory.dataset import features
    from factory.dataset.torch_dataset import scale_of

    names = {k: features.feature_name(k) for k in stats}
    scales = {names[k]: scale_of(s) for k, s in stats.items()}
    spec = FeatureSpec(
        shapes={names[k]: tuple(arrays[k].shape[1:]) for k in stats},
        mean={k: m for k, (m, _) in scales.items()},
        std={k: s for k, (_, s) in scales.items()},
        fps=30.0,
    )
    floor = float(np.mean(NOISE**2 / scales["action"][1] ** 2))

    def windows(history: int = 5, horizon: int = 16, first_step: bool = False):
        return WindowDataset(
            cache,
            stats,
            obs_keys=("qpos", "tactile", "object_pose"),
            history=history,
            horizon=horizon,
            normalize=False,
            first_step=first_step,
        )

    return windows, spec, floor


@pytest.fixture(scope="session")
def synthetic(tmp_path_factory):
    """`synthetic_data` of a session folder."""
    return synthetic_data(tmp_path_factory.mktemp("cache"))


@pytest.fixture(autouse=True, scope="session")
def _one_thread():
    """One torch thread: tiny models on a shared 2-core machine run faster, and alike."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
