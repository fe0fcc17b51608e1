"""The outputs lock: one live run at a time, stale locks taken over."""

from __future__ import annotations

import json
import logging
import os
import socket
import subprocess
import sys

import pytest

from factory.errors import FactoryError
from factory.pipeline.lock import Lock


def test_live_holder_is_named(tmp_path):
    with Lock(tmp_path):
        with pytest.raises(FactoryError) as caught:
            Lock(tmp_path).acquire()
    assert str(caught.value) == (
        f"{tmp_path}: another factory run holds the lock (pid {os.getpid()});"
        f" wait for it to finish, or delete {tmp_path / '.lock'} if it is gone"
    )
    assert not (tmp_path / ".lock").exists()


def test_lock_of_a_dead_pid_is_taken_over(tmp_path, caplog):
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    pid = int(dead.stdout)
    (tmp_path / ".lock").write_text(json.dumps({"pid": pid, "host": socket.gethostname()}))
    with caplog.at_level(logging.WARNING), Lock(tmp_path):
        held = json.loads((tmp_path / ".lock").read_text())
    assert held["pid"] == os.getpid()
    assert caplog.messages == [f"taking over the stale lock of pid {pid} (no longer running)"]


def test_torn_lock_file_is_taken_over(tmp_path):
    (tmp_path / ".lock").write_text('{"pid": 12')
    with Lock(tmp_path):
        assert json.loads((tmp_path / ".lock").read_text())["pid"] == os.getpid()
