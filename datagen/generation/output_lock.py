"""One generation job per output: a lock held from before the job writes anything to its end.

Which lock depends on the store (datagen.common.storage), since an object store has no exclusive create
that pyarrow reaches:

- **A local path, or a filesystem every node mounts** (NFS, EFS, a ReadWriteMany volume): the file
  DIR/.lock, created atomically (O_CREAT | O_EXCL, which NFS honours too), holding the job id, host,
  pid and start time; while the job runs, a thread touches it every HEARTBEAT_S seconds. A lock is
  stale when its holder is gone: a pid that no longer runs on this host, or, from any host, a
  heartbeat older than STALE_S by the file server's clock (the lock's mtime against that of a probe
  file written now beside it, so a skewed client clock cannot age a live lock). A stale lock is
  taken over by one job only: the taker must first create DIR/.lock.takeover-<holder's job> (again
  O_EXCL), so of two jobs that both find the same stale lock, one takes it and the other is refused.
- **An object store** (s3://, gs://): a named Ray actor, `output-lock:<URL>` in the namespace
  `oceanloc`, which the job's driver creates and owns. Ray refuses a second actor of that name on the
  cluster, and kills the actor when its owner dies (a driver killed, its node lost), so the lock
  fate-shares with the job and a second driver can resume without waiting out a heartbeat. The actor
  lives on the driver's node, so a lost worker node does not take it. It excludes jobs of one Ray
  cluster: two clusters (or two local Rays) writing one prefix are not excluded.

A second job stops before any work with one line naming the holder. Only the holder touches
temporary files: a job deletes the leftovers of dead jobs once it holds the lock, and its own
temporary names carry its job id.
"""
from __future__ import annotations

import json
import os
import socket
import sys
import threading
import time
import uuid

from datagen.common.errors import ConfigError
from datagen.common.storage import Store

LOCK = ".lock"
TAKEOVER = ".lock.takeover-"
HEARTBEAT_S = 10.0
STALE_S = 120.0
NAMESPACE = "oceanloc"
#: how long a job waits for the actor lock of a driver that has just died to be released by Ray
ACTOR_WAIT_S = 15.0


class OutputLock:
    """`with OutputLock(store) as lock:` holds the output for the block; lock.job is the job id. An
    object store's lock needs this process to have joined (or started) Ray."""

    def __init__(self, store, out=None):
        self.store = Store.at(store)
        self.job = uuid.uuid4().hex[:12]
        self.out = sys.stderr if out is None else out  # looked up now: a stream bound at import may be closed
        self.mine = {"job": self.job, "host": socket.gethostname(), "pid": os.getpid(), "started": time.time()}
        self._stop = threading.Event()
        self._beat = None
        self._actor = None
        self._takeover = None

    def __enter__(self) -> "OutputLock":
        if self.store.remote:
            self._hold_actor()
        else:
            self._hold_file()
        return self

    def __exit__(self, *exc):
        if self._actor is not None:
            import ray
            ray.kill(self._actor)
            return False
        self._stop.set()
        self._beat.join()
        if self._holder().get("job") == self.job:
            self.path.unlink(missing_ok=True)
        if self._takeover is not None:
            self._takeover.unlink(missing_ok=True)
        return False

    # ---- an object store: a named actor --------------------------------------------------------

    def _hold_actor(self):
        import ray
        from ray.exceptions import RayActorError
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy
        name = f"output-lock:{self.store.url}"
        # on the driver's own node: a lost worker node must not take the lock of a living driver with it
        here = NodeAffinitySchedulingStrategy(ray.get_runtime_context().get_node_id(), soft=False)
        holder_cls = ray.remote(Holder).options(name=name, namespace=NAMESPACE, num_cpus=0, max_restarts=0,
                                                scheduling_strategy=here)
        deadline = time.monotonic() + ACTOR_WAIT_S
        while True:
            try:
                actor = holder_cls.remote(self.mine)
                ray.get(actor.who.remote())
                self._actor = actor
                return
            except ValueError:  # the name is taken
                pass
            try:
                holder = ray.get(ray.get_actor(name, namespace=NAMESPACE).who.remote(), timeout=10)
            except (ValueError, RayActorError, ray.exceptions.GetTimeoutError):
                holder = {"job": "(one whose driver has just gone)"}  # gone between the two calls, or dying
            if time.monotonic() > deadline:
                raise ConfigError("--out", self.store.url, f"an output no other job of this Ray cluster is writing; "
                                                           f"it is held by {describe(holder)} (lock actor {name!r} in "
                                                           f"namespace {NAMESPACE!r}): wait for that job, or stop it")
            time.sleep(0.5)

    # ---- a POSIX filesystem: a lock file -------------------------------------------------------

    @property
    def path(self):
        return self.store.local_path(LOCK)

    def _hold_file(self):
        where = str(self.path.parent)
        try:
            if not self._create():
                holder = self._holder()
                stale = self._stale(holder) if holder else None
                if holder and (stale is None or not self._take_over(holder)):
                    raise ConfigError("--out", where, self._busy(self._holder() or holder))
                if holder:
                    print(f"generate: taking over a stale lock ({stale}): {describe(holder)}", file=self.out)
                if not self._create():  # a new job took the free lock between the unlink and here
                    raise ConfigError("--out", where, self._busy(self._holder()))
        except OSError as e:  # the folder cannot be written or read (a probe, the lock): never a takeover
            raise ConfigError("--out", where, f"a directory this job can lock ({e})") from None
        self._beat = threading.Thread(target=self._heartbeat, daemon=True)
        self._beat.start()

    def _create(self) -> bool:
        """Make the lock, whole: written under a name of this job's, then linked to LOCK (link(2) fails
        where LOCK exists, on NFS too), so no other job ever reads a lock that is created but empty."""
        tmp = self.store.local_path(f"{LOCK}.new-{self.job}")
        tmp.write_text(json.dumps(self.mine))
        try:
            os.link(tmp, self.path)
            return True
        except FileExistsError:
            return False
        finally:
            tmp.unlink(missing_ok=True)

    def _take_over(self, holder: dict) -> bool:
        """Remove the stale lock of `holder`, if this job is the one that may: the first to create
        its takeover marker. The marker stays while this job holds the lock, so a slower taker of the
        same stale lock cannot remove this job's new one."""
        marker = self.store.local_path(TAKEOVER + str(holder.get("job") or "unreadable"))
        try:
            os.close(os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644))
        except FileExistsError:
            return False
        if self._holder().get("job") != holder.get("job"):  # not the lock this job found stale any more
            marker.unlink(missing_ok=True)
            return False
        self._takeover = marker
        self.path.unlink(missing_ok=True)
        return True

    def _heartbeat(self):
        while not self._stop.wait(HEARTBEAT_S):
            try:
                os.utime(self.path)
            except OSError:
                pass

    def _holder(self) -> dict:
        """The lock's holder and its heartbeat's age; {} where there is no lock; an unreadable lock
        (a damaged file) is {"unreadable": True} with its age. A probe that fails raises OSError."""
        try:
            text, mtime = self.path.read_text(), self.path.stat().st_mtime
        except FileNotFoundError:
            return {}
        try:
            holder = json.loads(text)
            holder = holder if isinstance(holder, dict) else {"unreadable": True}
        except ValueError:
            holder = {"unreadable": True}
        return {**holder, "age_s": self._server_now() - mtime}

    def _server_now(self) -> float:
        """Now by the clock of the filesystem the lock is on: the mtime of a probe file made now."""
        probe = self.store.local_path(f"{LOCK}.clock-{self.job}")
        try:
            probe.touch()
            return probe.stat().st_mtime
        finally:
            probe.unlink(missing_ok=True)

    @staticmethod
    def _stale(holder: dict) -> str | None:
        """Why the holder is gone, or None if it may be alive."""
        if holder.get("unreadable"):
            return f"unreadable, and unchanged for {holder['age_s']:.0f} s" if holder["age_s"] > STALE_S else None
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

    def _busy(self, holder: dict) -> str:
        return (f"a directory no other job is writing; {self.path} is held by {describe(holder)} "
                f"(heartbeat {holder.get('age_s', 0):.0f} s ago): wait for it, or delete the lock if that job is gone")


class Holder:
    """The actor whose name is an object store's output lock; it only says who holds it."""

    def __init__(self, holder: dict):
        self.holder = holder

    def who(self) -> dict:
        return self.holder


def describe(holder: dict) -> str:
    return f"job {holder.get('job')} on host {holder.get('host')}, pid {holder.get('pid')}"


def is_lock_file(name: str) -> bool:
    """A file of the output lock (the lock, a takeover marker), not of the dataset."""
    return name == LOCK or name.startswith(TAKEOVER)
