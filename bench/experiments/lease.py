"""Claim leases: a sweep process's owner id and the thread that keeps its claims alive."""

from __future__ import annotations

import os
import socket
import sqlite3
import threading
import time
import uuid
from pathlib import Path

from instances.errors import InputError


def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this host (a zombie counts as gone)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, another user's
        return True
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return True


def dead_owner(owner: str) -> bool:
    """Whether a claim owner (``host:pid:uuid``) is a process of this host that is gone."""
    host, _, rest = owner.partition(":")
    pid = rest.partition(":")[0]
    return (
        host == socket.gethostname() and pid.isascii() and pid.isdigit() and not pid_alive(int(pid))
    )


class Lease:
    """This process's claim owner: a unique id, and a daemon thread that renews all of its
    claims every ``lease_s / 3`` s through its own connection. A process that dies stops
    renewing, so its claims expire ``lease_s`` s later and other sweeps take its runs over;
    leaving the ``with`` block releases the claims still held (runs not finished)."""

    def __init__(self, path: str | Path, lease_s: float):
        if not lease_s > 0 or lease_s == float("inf"):
            raise InputError(
                f"lease must be a positive number of seconds, got {lease_s}", "--lease"
            )
        self.path = Path(path)
        self.lease_s = float(lease_s)
        self.owner = f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:8]}"
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._renew, name="agvbench-lease", daemon=True)

    def _renew(self) -> None:
        conn = sqlite3.connect(self.path, timeout=30.0)
        try:
            while not self._stop.wait(self.lease_s / 3):
                try:
                    with conn:
                        conn.execute(
                            "UPDATE claims SET expires=? WHERE owner=?",
                            (time.time() + self.lease_s, self.owner),
                        )
                except sqlite3.Error:  # busy or locked for 30 s: the next tick tries again
                    pass
        finally:
            conn.close()

    def __enter__(self) -> Lease:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        conn = sqlite3.connect(self.path, timeout=30.0)
        try:
            with conn:
                conn.execute("DELETE FROM claims WHERE owner=?", (self.owner,))
        finally:
            conn.close()
