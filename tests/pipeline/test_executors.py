"""Executors: the process pool forwards progress; Ray runs the same tasks (slow)."""

from __future__ import annotations

import pytest
from toypipes import tree_bytes

from factory.errors import FactoryError
from factory.pipeline import load, run
from factory.pipeline.executors import RayExecutor
from factory.pipeline.runner import RunOptions, Selection


def test_ray_missing_says_how_to_install(monkeypatch):
    import builtins

    real = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray":
            raise ImportError("no ray")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    with pytest.raises(FactoryError) as caught:
        RayExecutor(None)
    assert str(caught.value) == (
        "--executor ray needs Ray, which is not installed: pip install 'dexfactory[ray]'"
    )


@pytest.mark.slow
def test_ray_executor_matches_local(write_pipeline, tmp_path):
    pytest.importorskip("ray")
    local = write_pipeline(name="local.yaml")
    run(load(local), Selection(), RunOptions())
    expected = tree_bytes(tmp_path / "out")
    ray_path = write_pipeline(
        (tmp_path / "local.yaml")
        .read_text()
        .replace("{n: 6, size: 3}", "{n: 6, size: 3}\n    resources: {cpus: 1}"),
        name="ray.yaml",
    )
    run(load(ray_path), Selection(force=("source",)), RunOptions(executor="ray"))
    import ray

    assert not ray.is_initialized()
    assert tree_bytes(tmp_path / "out") == expected
