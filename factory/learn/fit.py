"""Train a policy on a dataset folder: the one recipe the `train` stage and verb share.

Opens the dataset, builds the training windows the policy's config asks for (its
observation keys, K and H, in recorded units: the policy normalises with the statistics
of `dataset.json`), records what the checkpoint was trained on, and runs the loop.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from factory.errors import InputError
from factory.learn.policies import PolicyConfig
from factory.learn.train_config import TrainConfig


def fit(
    dataset_path: Path,
    policy_config: PolicyConfig,
    config: TrainConfig,
    work: Path,
    *,
    split: str = "train",
    success_only: bool = True,
    device: str = "cpu",
    threads: int = 0,
    progress: Callable[..., None] = lambda items=1, note="": None,
) -> Path:
    """Train (or resume training) a policy on a dataset; return the final checkpoint folder.

    Args:
        dataset_path: the dataset folder (an export shard).
        policy_config: the policy to train.
        config: the training loop's config.
        work: work folder, resumed from when it holds a checkpoint.
        split: the split to train on.
        success_only: only successful episodes.
        device: torch device.
        threads: torch CPU threads (0: leave torch's default).
        progress: `advance(items, note)`: called once per step, with the losses as note.

    Raises:
        InputError: no episode to train on, or a key the policy needs is not recorded.
    """
    import torch

    from factory import dataset
    from factory.learn import checkpoint
    from factory.learn.policies.pretrained import feature_spec
    from factory.learn.training import train

    if threads:
        torch.set_num_threads(threads)
    ds = dataset.open(dataset_path)
    try:
        spec = feature_spec(ds, policy_config.obs_keys)
    except ValueError as exc:
        raise InputError(f"policy {policy_config.type}: {exc}") from None
    windows = ds.torch(
        split,
        obs_keys=policy_config.obs_keys,
        history=policy_config.history,
        horizon=policy_config.horizon,
        normalize=False,
        success_only=success_only,
        first_step=policy_config.first_step,
    )
    if len(windows) == 0:
        which = "successful " if success_only else ""
        raise InputError(
            f"{dataset_path}: no {which}episodes in the {split!r} split to train on "
            "(expected a dataset with trajectories of its train objects)"
        )
    episodes = [e for e in ds.split(split) if e.success or not success_only]
    meta = {
        "dataset": {
            "hash": checkpoint.dataset_hash(ds.manifest),
            "pipeline_hash": ds.manifest.get("pipeline_hash", ""),
            "hand": ds.hand,
            "split": split,
            "success_only": success_only,
            "episodes": len(episodes),
            "objects": sorted({e.object_id for e in episodes}),
            "windows": len(windows),
        },
    }

    def report(step: int, losses: dict[str, float]) -> None:
        progress(1, " ".join(f"{k} {v:.4g}" for k, v in losses.items()))

    return train(
        policy_config, spec, windows, config, work, device=device, meta=meta, progress=report
    )
