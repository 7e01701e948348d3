"""`python -m datagen generate --config C --out DIR`: the replica grid of a config into WebDataset
shards (datagen.dataset.format), as Ray tasks that the cluster places.

DIR is a Store (datagen.common.storage): a local path, a filesystem every node mounts, or an object
store (s3://BUCKET/PREFIX, gs://BUCKET/PREFIX). Each task takes one shard group (a seeded random
subset of the environments, see datagen.generation.plan), computes the field of each of its
environments once, writes the group's range-block shards itself straight to the store, and returns
only their manifest rows: nothing large goes through the object store. The evaluation sets
(datagen.generation.evalsets) are tasks too.

Where it runs: with --address or RAY_ADDRESS (set by `ray job submit`) it joins that cluster;
otherwise it starts a local Ray with one CPU per core. The pool is the cluster's, not the driver's:
tasks of one CPU each are submitted with the SPREAD strategy, up to --concurrency at once (CONCURRENCY
by default: that many writers at once is what a bucket prefix or an NFS server takes without
throttling; `datagen plan` states the bandwidth they need), so nodes that join the cluster while the
job runs take tasks as soon as they are up, and the tasks still waiting are the demand an autoscaler
scales on.

One job per output: the job holds the output lock (datagen.generation.output_lock) from before it
writes anything to its end; a second job on the same output is refused.

Faults and reruns: a shard is written under a temporary name and renamed when complete, and the rows
of a finished task go into DIR/manifest/journal/. A task whose worker process dies, or that raises
an OSError (an NFS hiccup, an object store's throttle), is retried by Ray (TASK_RETRIES times); a task
Ray gives up on because its worker or its node is gone (a lost spot node) is submitted again by the
driver (up to REQUEUES times), and the job goes on. Rerunning the same command (after a killed driver,
from any host of the cluster) skips every shard the journal lists that is in the store with its
recorded size and no newer than its journal entry, by one listing of the store and reading no shard
(verify checks every sha256), and writes the rest. The
Parquet manifest is written at the end.
"""
from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from collections import Counter, deque
from dataclasses import dataclass

from datagen.common.errors import ConfigError, WorkError, check_out_dir
from datagen.common.progress import Throttle
from datagen.common.ray_session import check_address, connect
from datagen.common.storage import Store
from datagen.dataset.format import record_members, train_key
from datagen.dataset.manifest import (
    DATASET,
    SHARDS,
    VERIFIED,
    append_journal,
    read_dataset,
    read_journal,
    write_manifest,
)
from datagen.dataset.writer import ShardWriter
from datagen.generation.evalsets import eval_sets, write_set
from datagen.generation.output_lock import OutputLock, is_lock_file
from datagen.generation.plan import make_plan
from datagen.generation.replica import replica

TASK_RETRIES = 3  # Ray's own retries of a task (its worker died; it raised an OSError)
REQUEUES = 8  # the driver's resubmissions of a task whose worker or node was lost beyond Ray's retries
CONCURRENCY = 64  # tasks in flight at once, so writers at once (--concurrency)


@dataclass(frozen=True)
class Task:
    kind: str  # "train" (index = shard group) or "eval" (index into the evaluation sets)
    index: int
    expected: tuple  # journal rows of this task's shards from an earlier run, if all are there


def write_group(plan, store: Store, group: int, job: str = "") -> list[dict]:
    """Compute every environment of a shard group and write its range-block shards."""
    c = plan.config
    envs = plan.groups[group]
    with contextlib.ExitStack() as stack:
        writers = [stack.enter_context(ShardWriter(store, plan.shard_path(group, b), job)) for b in range(len(plan.blocks))]
        for env in envs:
            mag, norm = replica(c.grid.environment(int(env)), c.freqs_hz, c.source_depths_m, c.ranges_m)
            for b, ((start, stop), w) in enumerate(zip(plan.blocks, writers)):
                members = record_members(mag[:, start:stop], norm[:, start:stop], plan.header(env, b))
                w.add(train_key(int(env), b), members, samples=mag.shape[0] * (stop - start))
    return [{"path": plan.shard_path(group, b), "kind": "train", "group": group, "block": b, "records": w.info.records,
             "samples": w.info.samples, "bytes": w.info.bytes, "sha256": w.info.sha256, "envs": envs.tolist()}
            for b, w in enumerate(writers)]


def intact(listing: dict, row: dict) -> bool:
    """The shard of a journal row is in the store (`listing`: one listing of it, Store.files) with the
    recorded size and unchanged since its journal entry was written (a shard written over in place is
    newer than its entry). Nothing is read: `verify` checks every sha256."""
    entry = listing.get(row["path"])
    return entry is not None and entry.size == row["bytes"] and entry.mtime_ns <= row["journaled_ns"]


_PREPARED: dict = {}  # in a worker process: the plan and sets of the job it last ran a task of


def run_task(job_input, store: Store, job: str, task: Task) -> dict:
    """One task of the job, in a Ray worker: compute and write its shards; returns their rows."""
    import ray
    cpu0 = time.process_time()
    if job not in _PREPARED:  # re-derived (it is deterministic) once per worker process and job
        _PREPARED.clear()
        _PREPARED[job] = prepare(*job_input)
    plan, sets = _PREPARED[job]
    if task.kind == "train":
        rows, envs = write_group(plan, store, task.index, job), len(plan.groups[task.index])
    else:
        rows, envs = [write_set(sets[task.index], plan.config.freqs_hz, store, job)], 0
    return {"rows": rows, "reused": False, "envs": envs, "pid": os.getpid(),
            "node": ray.get_runtime_context().get_node_id(), "cpu_s": time.process_time() - cpu0}


class Progress:
    """Shards and environments done, rate and ETA, on one line at most every `every_s` seconds."""

    def __init__(self, shards: int, envs: int, out=None, every_s: float = 2.0):
        # sys.stderr looked up now, not bound at import (a redirected stream there may be closed since)
        self.total_shards, self.total_envs, self.out = shards, envs, sys.stderr if out is None else out
        self.shards = self.envs = self.reused = self.new_envs = 0
        self.throttle = Throttle(every_s)
        self.throttle.due()  # the first line after the first task, not at the start

    def update(self, result: dict):
        self.shards += len(result["rows"])
        self.envs += result["envs"]
        self.reused += len(result["rows"]) if result["reused"] else 0
        self.new_envs += 0 if result["reused"] else result["envs"]
        if self.throttle.due(final=self.shards == self.total_shards):
            rate = self.throttle.rate(self.new_envs)
            left = self.total_envs - self.envs
            eta = f"{left / rate:.0f} s" if rate > 0 else "?"
            reused = f", {self.reused} reused" if self.reused else ""
            print(f"generate: shards {self.shards}/{self.total_shards}{reused}, environments {self.envs}/"
                  f"{self.total_envs} ({100 * self.envs / max(self.total_envs, 1):.0f}%), {rate:.1f} env/s, ETA {eta}",
                  file=self.out, flush=True)


def prepare(config, with_eval: bool = True):
    """The plan and the evaluation sets: everything in the config that can fail, with no work done."""
    plan = make_plan(config)
    return plan, eval_sets(config, plan.settings) if with_eval else []


def check_output(store: Store, plan) -> dict:
    """The dataset.json of this plan, once the output is known to be new, empty, or an earlier output of
    this same plan and engine (to resume)."""
    info = json.loads(json.dumps(plan.dataset_info()))  # as it reads back from dataset.json
    if store.is_file(DATASET):
        old = read_dataset(store, finished=False)
        if old["engine"]["id"] != info["engine"]["id"]:
            raise ConfigError("--out", str(store), f"a dataset of this engine to resume ({info['engine']['id']}); it was "
                                                   f"written by engine {old['engine']['id']}: generate into a new directory")
        same = ("config", "engine")
        if {k: v for k, v in old.items() if k not in same} != {k: v for k, v in info.items() if k not in same}:
            raise ConfigError("--out", str(store), "an empty directory, or one written with this same grid and "
                                                   "generate settings (to resume it)")
    elif any(not is_lock_file(rel) for rel in store.files()):
        raise ConfigError("--out", str(store), "a new or empty directory, or an earlier output of this job")
    return info


def make_tasks(plan, sets, journal: dict) -> list[Task]:
    """One task per shard group and per evaluation set, carrying the journal rows of its shards
    from an earlier run when they are all there (for a group: of the same environments)."""
    tasks = []
    for g, envs in enumerate(plan.groups):
        rows = [journal.get(plan.shard_path(g, b)) for b in range(len(plan.blocks))]
        known = all(rows) and all(r["envs"] == envs.tolist() for r in rows)
        tasks.append(Task("train", g, tuple(rows) if known else ()))
    for i, s in enumerate(sets):
        tasks.append(Task("eval", i, (journal[s.path],) if s.path in journal else ()))
    return tasks


def generate(config, root, *, address: str | None = None, concurrency: int | None = None, with_eval: bool = True,
             out=None, on_result=None) -> dict:
    """Generate (or complete) the dataset of `config` in `root` (a Store, or a path or URL); returns a
    summary. Progress goes to `out` (default: sys.stderr as it is at the call).

    Everything that can be refused is refused before any work: the config, --concurrency, --address,
    the output (a URL of an unknown scheme, a bucket that is not there, a store this process cannot
    write, another job's lock, another grid or engine). While the job runs the dataset is unfinished:
    its manifest/shards.parquet is written last, and readers refuse a dataset without it.

    on_result(result) is called in the driver after each finished task (result: rows, reused, envs,
    pid of the worker process that ran it and its node, cpu_s it took there)."""
    plan, sets = prepare(config, with_eval)
    if concurrency is not None and (isinstance(concurrency, bool) or not isinstance(concurrency, int) or concurrency < 1):
        raise ConfigError("--concurrency", concurrency, "an integer >= 1")
    check_address(address)
    out = sys.stderr if out is None else out
    store = Store.at(root, "--out")
    created = False
    if not store.remote:
        check_out_dir("--out", store.root)  # a file, or a folder under one: mkdir would raise
        created = not store.exists()
        try:
            store.makedirs()
        except OSError as e:
            raise ConfigError("--out", str(store), f"a directory this process can create ({e.strerror})") from None
    try:
        store.check("--out", write=True)
        with contextlib.ExitStack() as stack:
            def join_ray():
                if connect(address):
                    import ray
                    stack.callback(ray.shutdown)
            if store.remote:
                join_ray()  # an object store's lock is a named actor of the cluster
            lock = stack.enter_context(OutputLock(store, out))
            info = check_output(store, plan)
            if not store.remote:
                join_ray()  # after every refusal: a refused job starts no Ray
            store.write_json(DATASET, info)
            store.delete(SHARDS)
            store.delete(VERIFIED)
            store.remove_partial()
            return _run(plan, sets, store, lock.job, concurrency or CONCURRENCY, with_eval, out, on_result)
    except ConfigError:
        if created:
            store.delete_dir()  # refused: leave nothing behind
        raise


def _run(plan, sets, store: Store, job: str, concurrency: int, with_eval, out, on_result) -> dict:
    import ray
    t0 = time.monotonic()
    tasks = make_tasks(plan, sets, read_journal(store))
    listing = store.files()  # one listing: what an earlier run left
    progress = Progress(len(plan.groups) * len(plan.blocks) + len(sets), plan.n_envs, out)
    done, pids, nodes, cpu_s = [], set(), set(), 0.0
    queue = deque()
    for t in tasks:
        if t.expected and all(intact(listing, row) for row in t.expected):
            done += t.expected
            progress.update({"rows": t.expected, "reused": True,
                             "envs": len(plan.groups[t.index]) if t.kind == "train" else 0})
        else:
            queue.append(t)
    remote = ray.remote(run_task).options(num_cpus=1, scheduling_strategy="SPREAD", max_retries=TASK_RETRIES,
                                          retry_exceptions=[OSError])
    job_input = ray.put((plan.config, with_eval))
    cpus = int(ray.cluster_resources().get("CPU", 0))
    print(f"generate: {len(queue)} tasks to run ({len(tasks) - len(queue)} done before), at most {concurrency} at "
          f"once, on a cluster of {cpus} CPUs now; output {store}, job {job}", file=out, flush=True)
    t_work = time.monotonic()
    running, requeued = {}, Counter()
    try:
        while queue or running:
            while queue and len(running) < concurrency:
                t = queue.popleft()
                running[remote.remote(job_input, store, job, t)] = t
            (ref,), _ = ray.wait(list(running), num_returns=1)
            t = running.pop(ref)
            try:
                result = ray.get(ref)
            except ray.exceptions.RayTaskError as e:  # the task's own error, after Ray's retries of an OSError
                times = f" {TASK_RETRIES + 1} times" if isinstance(e.cause, OSError) else ""
                raise WorkError(f"generate: {t.kind} task {t.index} failed{times}: {type(e.cause).__name__}: "
                                f"{e.cause}; the shards done are kept: rerun the same command to resume") from None
            except ray.exceptions.RayError as e:  # its worker or node is gone (a lost node, an OOM kill)
                requeued[t.kind, t.index] += 1
                if requeued[t.kind, t.index] > REQUEUES:
                    raise WorkError(f"generate: {t.kind} task {t.index} lost its worker {REQUEUES + 1} times "
                                    f"({type(e).__name__}); rerun the same command to resume") from None
                print(f"generate: {t.kind} task {t.index} lost its worker ({type(e).__name__}): submitted again "
                      f"({requeued[t.kind, t.index]}/{REQUEUES})", file=out, flush=True)
                queue.appendleft(t)
                continue
            append_journal(store, result["rows"])
            done += result["rows"]
            pids.add(result["pid"])
            nodes.add(result["node"])
            cpu_s += result["cpu_s"]
            progress.update(result)
            if on_result is not None:
                on_result(result)
    finally:
        if running:  # the job failed or was interrupted: no task of it writes on once its lock is let go
            for ref in running:
                ray.cancel(ref, force=True)
            ray.wait(list(running), num_returns=len(running), timeout=60)
    store.remove_partial()
    # a run without evaluation sets keeps those an earlier run wrote
    listing = store.files("eval")
    done += [r for r in read_journal(store).values() if r["kind"] == "eval" and intact(listing, r)
             and r["path"] not in {d["path"] for d in done}]
    write_manifest(store, done, plan)
    seconds = time.monotonic() - t_work
    summary = {"shards": len(done), "reused": progress.reused, "environments": plan.n_envs,
               "new_environments": progress.new_envs, "bytes": sum(r["bytes"] for r in done),
               "samples": sum(r["samples"] for r in done if r["kind"] == "train"), "seconds": seconds,
               "startup_seconds": t_work - t0, "worker_cpu_seconds": cpu_s, "workers": len(pids), "pids": sorted(pids),
               "nodes": sorted(nodes), "requeued": sum(requeued.values()), "job": job}
    print(f"generate: done, {summary['shards']} shards ({summary['reused']} reused), {summary['bytes'] / 1e6:.1f} MB, "
          f"{summary['samples']:,} training samples in {seconds:.1f} s on {len(nodes)} node(s), {len(pids)} worker "
          f"process(es)", file=out, flush=True)
    return summary
