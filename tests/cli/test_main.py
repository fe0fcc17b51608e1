"""The dispatcher: exit codes and one-line summaries, in process."""

from __future__ import annotations

from toypipes import TOY, write

from factory import cli, pipeline


def test_unexpected_error_is_one_line(tmp_path, monkeypatch, capsys):
    path = write(tmp_path)

    def broken(*args, **kwargs):
        raise RuntimeError("kaboom\nsecond line")

    monkeypatch.setattr(pipeline, "run", broken)
    assert cli.main(["run", str(path)]) == 1
    assert capsys.readouterr().err == (
        "unexpected error: RuntimeError: kaboom (run with -v for the traceback)\n"
    )
    assert cli.main(["run", str(path), "-v"]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and err.endswith("for the traceback)\n")


def test_interrupt_exits_130(tmp_path, monkeypatch, capsys):
    path = write(tmp_path)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "run", interrupted)
    assert cli.main(["run", str(path)]) == 130
    assert capsys.readouterr().err == "interrupted\n"


def test_a_stage_whose_plan_breaks_is_named(tmp_path, capsys):
    text = TOY.replace("needs: [source]", "needs: [source, more]") + (
        "  - id: more\n    uses: toy_source\n"
    )
    path = write(tmp_path, text)
    assert cli.main(["run", str(path), "-n"]) == 1
    assert capsys.readouterr().err == (
        "plus: plan failed (ValueError: too many values to unpack (expected 1))\n"
    )
