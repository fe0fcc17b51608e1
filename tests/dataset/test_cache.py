"""Decoded cache: built once, memory-mapped, exact, keyed by file hashes, skips damage."""

from __future__ import annotations

import numpy as np

from factory import dataset


def test_cache_holds_the_recorded_arrays_memory_mapped(dataset_dir, recorded, tmp_path):
    cache = dataset.open(dataset_dir).cache(tmp_path / "c")
    assert list(cache.episodes) == [0, 1, 2, 3]
    assert cache.offsets[-1] == sum(len(e["t"]) for e in recorded)
    assert isinstance(cache.arrays["qpos"], np.memmap)
    for index, expected in enumerate(recorded):
        steps = cache.steps(index)
        for key, value in expected.items():
            assert steps[key].dtype == value.dtype and np.array_equal(steps[key], value), key


def test_cache_is_built_on_first_open_only(dataset_dir, tmp_path):
    ds = dataset.open(dataset_dir)
    first = ds.cache(tmp_path / "c")
    stamp = (first.folder / "index.json").stat().st_mtime_ns
    again = dataset.open(dataset_dir).cache(tmp_path / "c")
    assert again.folder == first.folder
    assert (again.folder / "index.json").stat().st_mtime_ns == stamp
    assert len(list((tmp_path / "c").iterdir())) == 1


def test_changed_file_gives_a_new_cache_without_it(dataset_copy, tmp_path, caplog):
    ds = dataset.open(dataset_copy)
    intact = ds.cache(tmp_path / "c")
    path = dataset_copy / "episodes-0002.mcap"
    path.write_bytes(path.read_bytes()[:-100])
    damaged = dataset.open(dataset_copy).cache(tmp_path / "c")
    assert damaged.folder != intact.folder
    assert list(damaged.episodes) == [0, 1, 3]
    assert damaged.skipped == {"episodes-0002.mcap": "sha256 differs from the manifest"}
    assert "decoded cache: leaving out episodes-0002.mcap" in caplog.text
    np.testing.assert_array_equal(damaged.steps(3)["qpos"], intact.steps(3)["qpos"])
