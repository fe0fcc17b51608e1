"""Policy registry, configs, chunk execution and the BC model's inputs."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from factory.learn.policies import BCConfig, get_policy_class, make_policy, policy_config
from factory.learn.policies.chunking import History, OpenLoop, TemporalEnsemble
from factory.learn.policies.pretrained import FeatureSpec


def test_registry_finds_models_by_naming_convention():
    from factory.learn.policies.bc.modeling_bc import BCPolicy

    assert get_policy_class("bc") is BCPolicy
    with pytest.raises(ValueError) as err:
        get_policy_class("act")
    assert str(err.value) == "policy type: got 'act' (expected one of bc)"
    assert policy_config(BCConfig(history=1).to_dict()) == BCConfig(history=1)


def test_open_loop_runs_n_actions_then_asks_again():
    run = OpenLoop(2)
    chunk = torch.arange(12.0).view(1, 4, 3)
    assert run.needs_chunk()
    run.push(chunk)
    assert torch.equal(run.pop(), chunk[:, 0]) and not run.needs_chunk()
    assert torch.equal(run.pop(), chunk[:, 1]) and run.needs_chunk()


def test_temporal_ensemble_weights_older_chunks_first():
    run = TemporalEnsemble(coeff=np.log(2.0))  # weights 1, 1/2 from the oldest
    run.push(torch.zeros(1, 3, 1))
    assert run.pop().item() == 0.0
    run.push(torch.full((1, 3, 1), 3.0))
    assert run.pop().item() == pytest.approx((0 * 1 + 3 * 0.5) / 1.5)


def test_history_repeats_the_first_step_until_k_are_seen():
    history = History(3)
    a, b = {"x": torch.tensor([[1.0]])}, {"x": torch.tensor([[2.0]])}
    assert history.add(a)["x"].tolist() == [[[1.0], [1.0], [1.0]]]
    assert history.add(b)["x"].tolist() == [[[1.0], [1.0], [2.0]]]


def test_windows_with_the_first_step_are_the_same_in_training_and_in_closed_loop(synthetic):
    """`first_step`: the closed loop's history holds the episode's first observation before
    its K latest, exactly as the training window of the same step does."""
    from factory.dataset.torch_dataset import WindowDataset, as_feature

    cache = synthetic[0]().cache
    windows = WindowDataset(cache, {}, obs_keys=("t",), history=3, horizon=2, first_step=True)
    t = cache.arrays["t"]  # (T,) the one step array that changes every step
    history = History(3, first_step=True)
    for step in range(6):  # the first episode's first steps: windows 0..5
        online = history.add({"t": as_feature(t[step : step + 1])})["t"][0]
        assert torch.equal(online, windows[step]["observation.t"])
    assert online.tolist() == as_feature(t[[0, 3, 4, 5]]).tolist()  # first, then the K latest


def test_bc_reads_a_camera_and_tactile_and_predicts_a_chunk():
    spec = FeatureSpec(
        shapes={
            "observation.state": (9,),
            "observation.tactile": (2, 2, 2, 3),
            "observation.environment_state": (7,),
            "observation.images.front": (3, 16, 20),
            "action": (9,),
        },
        mean={
            k: np.zeros(s, np.float32) for k, s in (("observation.state", (9,)), ("action", (9,)))
        },
        std={k: np.ones(s, np.float32) for k, s in (("observation.state", (9,)), ("action", (9,)))},
        fps=30.0,
    )
    config = BCConfig(
        camera="front", history=2, horizon=4, n_action_steps=2, hidden_dims=(16, 4, 16)
    )
    assert config.obs_keys == ("qpos", "tactile", "object_pose", "rgb_front")
    policy = make_policy(config, spec)
    batch = {k: torch.rand(3, 2, *s) for k, s in spec.shapes.items() if k != "action"}
    batch["action"] = torch.rand(3, 4, 9)
    batch["action_is_pad"] = torch.zeros(3, 4, dtype=torch.bool)
    loss, parts = policy(batch)
    loss.backward()
    assert policy.image.net[0].weight.grad.abs().sum() > 0  # the image reaches the loss
    assert policy.predict_action_chunk(batch).shape == (3, 4, 9)
    with pytest.raises(ValueError) as err:
        BCConfig(hidden_dims=())
    assert str(err.value) == "hidden_dims: got [] (expected widths >= 1)"


def test_relative_wrist_targets_are_offsets_from_the_hand():
    spec = FeatureSpec(
        shapes={"observation.state": (9,), "action": (9,)},
        mean={"observation.state": np.zeros(9, np.float32), "action": np.full(9, 0.5, np.float32)},
        std={"observation.state": np.ones(9, np.float32), "action": np.ones(9, np.float32)},
        fps=30.0,
    )
    batch = {"observation.state": torch.rand(2, 1, 9)}
    for relative, expected in ((True, batch["observation.state"][:, -1:, :3]), (False, 0.5)):
        config = BCConfig(history=1, horizon=2, n_action_steps=1, use_tactile=False,
                          use_object_pose=False, hidden_dims=(4,), relative_wrist=relative,
                          frame="world")  # fmt: skip
        policy = make_policy(config, spec)
        torch.nn.init.zeros_(policy.mlp[-1].weight), torch.nn.init.zeros_(policy.mlp[-1].bias)
        chunk = policy.predict_action_chunk(batch)
        torch.testing.assert_close(
            chunk[..., :3], torch.broadcast_to(torch.as_tensor(expected), (2, 2, 3))
        )
