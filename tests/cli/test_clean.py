"""`factory clean`: unreferenced and corrupted shards and leftover tmp go; the rest stays."""

from __future__ import annotations

from toypipes import HERE, TOY, write

PLUGINS = (HERE,)


def test_clean_removes_unreferenced_corrupted_and_tmp(tmp_path, factory_cli):
    path = write(tmp_path)
    assert factory_cli.run("run", str(path), pythonpath=PLUGINS).returncode == 0
    out = tmp_path / "out"
    (out / "old_stage" / "x").mkdir(parents=True)
    (out / ".tmp" / "source.s001.123.abcd").mkdir(parents=True)
    data = out / "plus" / "s002" / "values.json"
    data.write_bytes(data.read_bytes().replace(b"1", b"7", 1))
    smaller = write(tmp_path, TOY.replace("n: 6", "n: 5"))
    assert smaller == path
    dry = factory_cli.run("clean", str(path), "--verify", "-n", pythonpath=PLUGINS)
    assert dry.stdout.splitlines()[-1] == "would remove 3 unreferenced, 1 corrupted, 1 temporary"
    assert (out / "old_stage").exists()
    done = factory_cli.run("clean", str(path), "--verify", pythonpath=PLUGINS)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == [
        "removed unreferenced old_stage/",
        "removed unreferenced plus/s005",
        "removed unreferenced source/s005",
        "removed corrupted plus[s002]",
        "removed 3 unreferenced, 1 corrupted, 1 temporary",
    ]
    assert "warning: plus[s002]: corrupted: file values.json sha256" in done.stderr
    assert sorted(p.name for p in (out / "plus").iterdir()) == ["s000", "s001", "s003", "s004"]
    assert not list((out / ".tmp").iterdir())
    status = factory_cli.run("status", str(path), "--json", pythonpath=PLUGINS)
    assert '"missing": 1' in status.stdout
