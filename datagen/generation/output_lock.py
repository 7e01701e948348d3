"""One generation job per output directory: an exclusive lock file, DIR/.lock.

The lock is created atomically (O_CREAT | O_EXCL, which NFS honours too) and holds the job id, host,
pid and start time; while the job runs, a thread touches it every HEARTBEAT_S seconds. A second job
on the same DIR (a user starting twice, a KubeRay retry while the first driver still runs) stops
before any work with one line naming the holder. A lock is stale when its holder is gone: a pid
that no longer runs on this host, or, from any host, a heartbeat older than STALE_S. A stale lock
is reported and taken over. Only the holder touches temporary files: a job deletes the leftovers
of dead jobs once it holds the lock, and its own temporary names carry its job id.
"""
from __future__ import annotations

import json
import os
import socket
import sys
import threading
import time
import uuid
from pathlib import Path

from datagen.common.errors import ConfigError

LOCK = ".lock"
HEARTBEAT_S = 10.0
STALE_S = 120.0


class OutputLock:
    """`with OutputLock(root) as lock:` holds root/.lock for the block; lock.job is the job id."""

    def __init__(self, root, out=sys.stderr):
        self.path = Path(root) / LOCK
        self.job = uuid.uuid4().hex[:12]
        self.out = out
        self._stop = threading.Event()
        self._beat = None

    def __enter__(self) -> "OutputLock":
        mine = {"job": self.job, "host": socket.gethostname(), "pid": os.getpid(), "started": time.time()}
        for attempt in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                holder = self._holder()
                stale = self._stale(holder)
                if stale is None or attempt:
                    raise ConfigError("--out", str(self.path.parent), self._busy(holder)) from None
                print(f"generate: taking over a stale lock ({stale}): {self._describe(holder)}", file=self.out)
                self.path.unlink(missing_ok=True)
                continue
            with os.fdopen(fd, "w") as f:
                json.dump(mine, f)
            break
        self._beat = threading.Thread(target=self._heartbeat, daemon=True)
        self._beat.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._beat.join()
        if self._holder().get("job") == self.job:
            self.path.unlink(missing_ok=True)
        return False

    def _heartbeat(self):
        while not self._stop.wait(HEARTBEAT_S):
            try:
                os.utime(self.path)
            except OSError:
                pass

    def _holder(self) -> dict:
        try:
            holder = json.loads(self.path.read_text())
            holder["age_s"] = time.time() - self.path.stat().st_mtime
            return holder
        except (OSError, ValueError):
            return {}

    @staticmethod
    def _stale(holder: dict) -> str | None:
        """Why the holder is gone, or None if it may be alive."""
        if not holder:
            return "unreadable"
        if holder.get("host") == socket.gethostname():
            try:
                os.kill(int(holder["pid"]), 0)
            except ProcessLookupError:
                return f"pid {holder['pid']} no longer runs on this host"
            except (PermissionError, KeyError, ValueError, TypeError):
                pass
        if holder.get("age_s", 0) > STALE_S:
            return f"no heartbeat for {holder['age_s']:.0f} s"
        return None

    @staticmethod
    def _describe(holder: dict) -> str:
        return f"job {holder.get('job')} on host {holder.get('host')}, pid {holder.get('pid')}"

    def _busy(self, holder: dict) -> str:
        return (f"a directory no other job is writing; {self.path} is held by {self._describe(holder)} "
                f"(heartbeat {holder.get('age_s', 0):.0f} s ago): wait for it, or delete the lock if that job is gone")
