"""`factory dag`: text, Mermaid and dot."""

from __future__ import annotations

from toypipes import HERE, write

PLUGINS = (HERE,)


def test_dag_formats(tmp_path, factory_cli):
    path = write(tmp_path)
    text = factory_cli.run("dag", str(path), pythonpath=PLUGINS)
    assert text.stdout.splitlines() == [
        "source (toy_source)",
        "plus (toy_map) <- source",
        "total (toy_sum) <- plus",
    ]
    mermaid = factory_cli.run("dag", str(path), "--format", "mermaid", pythonpath=PLUGINS)
    assert mermaid.stdout.splitlines() == [
        "flowchart LR",
        '  source["source (toy_source)"]',
        '  plus["plus (toy_map)"]',
        '  total["total (toy_sum)"]',
        "  source --> plus",
        "  plus --> total",
    ]
    dot = factory_cli.run("dag", str(path), "--format", "dot", pythonpath=PLUGINS)
    assert dot.stdout.splitlines() == [
        'digraph "toy" {',
        "  rankdir=LR;",
        '  "source" [label="source\\n(toy_source)"];',
        '  "plus" [label="plus\\n(toy_map)"];',
        '  "total" [label="total\\n(toy_sum)"];',
        '  "source" -> "plus";',
        '  "plus" -> "total";',
        "}",
    ]
