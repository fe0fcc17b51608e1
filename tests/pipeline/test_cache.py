"""The store: atomic commit and replace, manifests, integrity checks, keys."""

from __future__ import annotations

import pytest
from toypipes import INGREDIENTS

from factory.errors import FactoryError
from factory.pipeline.cache import Store


def commit(store: Store, text: str) -> dict:
    tmp = store.new_tmp("s", "a@0.080")
    (tmp / "sub").mkdir()
    (tmp / "sub" / "data.txt").write_text(text)
    return store.commit("s", "a@0.080", tmp, "k" + text, INGREDIENTS, {"wall_s": 1.0})


def test_commit_writes_manifest_and_replaces_atomically(tmp_path):
    store = Store(tmp_path)
    first = commit(store, "one")
    assert first["files"]["sub/data.txt"]["size"] == 3
    assert store.manifest("s", "a@0.080") == first
    second = commit(store, "three")
    assert store.manifest("s", "a@0.080") == second
    assert (tmp_path / "s" / "a@0.080" / "sub" / "data.txt").read_text() == "three"
    assert store.timing("s", "a@0.080") == {"wall_s": 1.0}
    assert store.problem("s", "a@0.080", second, verify=True) is None
    assert list((tmp_path / ".tmp").iterdir()) == []


def test_problems_are_named(tmp_path):
    store = Store(tmp_path)
    manifest = commit(store, "one")
    data = tmp_path / "s" / "a@0.080" / "sub" / "data.txt"
    data.write_text("two")
    assert store.problem("s", "a@0.080", manifest, verify=False) is None
    assert (
        store.problem("s", "a@0.080", manifest, verify=True)
        == "corrupted: file sub/data.txt sha256"
    )
    data.write_text("four")
    assert (
        store.problem("s", "a@0.080", manifest, verify=False) == "corrupted: file sub/data.txt size"
    )
    data.unlink()
    assert (
        store.problem("s", "a@0.080", manifest, verify=False)
        == "corrupted: file sub/data.txt missing"
    )
    (tmp_path / "s" / "a@0.080" / "manifest.json").write_text("[]")
    assert store.manifest("s", "a@0.080") == {}
    assert store.manifest("s", "b@0.080") is None


def test_reserved_names_are_refused(tmp_path):
    store = Store(tmp_path)
    tmp = store.new_tmp("export", "all")
    (tmp / "manifest.json").write_text("{}")
    with pytest.raises(FactoryError) as caught:
        store.commit("export", "all", tmp, "k", INGREDIENTS, {})
    assert str(caught.value) == (
        "export[all]: the stage wrote manifest.json, which the engine reserves"
        " (expected any other name)"
    )
