"""One run per outputs folder: a lock file holding the owner's pid and host.

A lock left by a process that no longer exists (killed, crashed) on this host is taken
over with a warning; a live owner makes the second run fail with one line naming it.
"""

from __future__ import annotations

import json
import logging
import os
import socket
from pathlib import Path

from factory.errors import FactoryError

logger = logging.getLogger(__name__)

LOCK = ".lock"


def _alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class Lock:
    """Exclusive lock on an outputs folder, usable as a context manager.

    Attributes:
        path: the lock file.
    """

    def __init__(self, outputs: Path):
        self.path = Path(outputs) / LOCK
        self._held = False

    def acquire(self) -> None:
        """Take the lock, taking over a stale one.

        Raises:
            FactoryError: another live process holds it.
        """
        self.path.parent.mkdir(parents=True, exist_ok=True)
        record = json.dumps({"pid": os.getpid(), "host": socket.gethostname()})
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                owner = self._owner()
                if owner is None:
                    continue
                pid, host = owner
                if host != socket.gethostname() or _alive(pid):
                    where = f"pid {pid}" if host == socket.gethostname() else f"pid {pid} on {host}"
                    raise FactoryError(
                        f"{self.path.parent}: another factory run holds the lock ({where});"
                        f" wait for it to finish, or delete {self.path} if it is gone"
                    ) from None
                logger.warning("taking over the stale lock of pid %d (no longer running)", pid)
                self.path.unlink(missing_ok=True)
                continue
            with os.fdopen(fd, "w") as f:
                f.write(record)
            self._held = True
            return
        raise FactoryError(f"{self.path.parent}: cannot take the lock {self.path}")

    def _owner(self) -> tuple[int, str] | None:
        try:
            data = json.loads(self.path.read_text())
            return int(data["pid"]), str(data["host"])
        except FileNotFoundError:
            return None
        except (ValueError, KeyError, TypeError):
            # An unreadable lock was cut short by a crash while being written.
            return (-1, socket.gethostname())

    def release(self) -> None:
        """Drop the lock if this process holds it."""
        if self._held:
            self.path.unlink(missing_ok=True)
            self._held = False

    def __enter__(self) -> Lock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()
