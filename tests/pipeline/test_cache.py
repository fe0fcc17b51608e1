"""The store: atomic commit and replace, manifests, integrity checks, keys."""

from __future__ import annotations

import json

import pytest

from factory.errors import FactoryError
from factory.pipeline import keys
from factory.pipeline.cache import Store

INGREDIENTS = {
    "stage": "toy",
    "version": "1",
    "code": {"m": "0"},
    "params": {"a": 1},
    "inputs": {},
    "files": {"x.obj": "abc"},
    "meta": {},
    "packages": {"numpy": "2"},
}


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


def test_key_is_canonical_and_ignores_file_paths():
    key = keys.key_of(INGREDIENTS)
    shuffled = json.loads(json.dumps(dict(reversed(list(INGREDIENTS.items())))))
    assert keys.key_of(shuffled) == key
    moved = dict(INGREDIENTS, files={"elsewhere/x.obj": "abc"})
    assert keys.key_of(moved) == key
    assert keys.key_of(dict(INGREDIENTS, params={"a": 2})) != key


def test_reasons_name_each_changed_ingredient():
    new = dict(
        INGREDIENTS,
        version="2",
        code={"m": "1"},
        params={"a": 1, "nested": {"b": 2}},
        inputs={"up[x]": "k2"},
        files={"x.obj": "def"},
        packages={"numpy": "3"},
    )
    old = dict(INGREDIENTS, params={"a": 1, "nested": {"b": 1}}, inputs={"up[x]": "k1"})
    assert keys.reasons("grasps", old, new) == [
        "version 1 -> 2",
        "code of m changed",
        "param grasps.nested.b changed",
        "input up[x] changed",
        "file x.obj changed",
        "package numpy changed",
    ]
    assert keys.reasons("grasps", {"old": 1}, new) == ["key changed"]


def test_package_versions_do_not_import_packages():
    import sys

    versions = keys.package_versions()
    assert set(versions) == set(keys.RESULT_PACKAGES)
    assert versions["numpy"]
    assert "torch" not in sys.modules or versions["torch"]
