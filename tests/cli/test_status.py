"""`factory status`: the per-stage table and its JSON."""

from __future__ import annotations

import json

from toypipes import HERE, write

PLUGINS = (HERE,)


def test_status_table_and_json(tmp_path, factory_cli):
    path = write(tmp_path)
    before = factory_cli.run("status", str(path), pythonpath=PLUGINS)
    assert before.returncode == 0, before.stderr
    assert before.stdout.splitlines()[1:5] == [
        "stage   uses        shards  cached  stale  missing  failed  wall_s",
        "source  toy_source       6       0      0        6       0     0.0",
        "plus    toy_map          6       0      0        6       0     0.0",
        "total   toy_sum          1       0      0        1       0     0.0",
    ]
    assert not (tmp_path / "out").exists()
    assert factory_cli.run("run", str(path), "--until", "plus", pythonpath=PLUGINS).returncode == 0
    done = factory_cli.run("status", str(path), "--json", pythonpath=PLUGINS)
    data = json.loads(done.stdout)
    assert [s["counts"] for s in data["stages"]] == [
        {"cached": 6, "stale": 0, "missing": 0, "failed": 0},
        {"cached": 6, "stale": 0, "missing": 0, "failed": 0},
        {"cached": 0, "stale": 0, "missing": 1, "failed": 0},
    ]
    assert data["stages"][2]["shards"] == [
        {
            "name": "all",
            "state": "missing",
            "reasons": ["not built"],
            "key": data["stages"][2]["shards"][0]["key"],
        }
    ]
