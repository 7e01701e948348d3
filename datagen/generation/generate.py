"""`python -m datagen generate --config C --out DIR`: the replica grid of a config into WebDataset
shards (datagen.dataset.format), on a pool of long-lived Ray actors.

Each actor takes one shard group at a time (a seeded random subset of the environments, see
datagen.generation.plan), computes the field of each of its environments once, writes the group's range-block
shards itself straight to DIR (local disk, or a filesystem every node mounts), and returns only
their manifest rows: nothing large goes through the object store. The evaluation sets
(datagen.generation.evalsets) are tasks of the same pool.

Where it runs: with --address or RAY_ADDRESS (set by `ray job submit`) it joins that cluster and
starts one actor per CPU there; otherwise it starts a local Ray with one actor per core.

One job per output: the job holds DIR/.lock (datagen.generation.output_lock) from before it writes anything to
its end; a second job on the same DIR is refused.

Faults and reruns: a shard is written under a temporary name and renamed when complete, and its
row is appended to DIR/manifest/journal.jsonl. An actor that dies is replaced and its task retried
(up to TASK_RETRIES times: a task that kills every actor it runs on fails the job). Rerunning the
same command skips every shard the journal lists whose file still has the recorded size and
sha256, and writes the rest. The Parquet manifest is written at the end.
"""
from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from datagen.common.errors import ConfigError, check_out_dir
from datagen.common.files import TMP_MARK, sha256_file, write_json
from datagen.common.progress import Throttle
from datagen.common.ray_session import check_address, connect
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
from datagen.generation.output_lock import LOCK, OutputLock
from datagen.generation.plan import make_plan
from datagen.generation.replica import replica

TASK_RETRIES = 3


@dataclass(frozen=True)
class Task:
    kind: str  # "train" (index = shard group) or "eval" (index into the evaluation sets)
    index: int
    expected: tuple  # journal rows of this task's shards from an earlier run, if all are there


def write_group(plan, root: Path, group: int, job: str = "") -> list[dict]:
    """Compute every environment of a shard group and write its range-block shards."""
    c = plan.config
    envs = plan.groups[group]
    with contextlib.ExitStack() as stack:
        writers = [stack.enter_context(ShardWriter(root / plan.shard_path(group, b), job)) for b in range(len(plan.blocks))]
        for env in envs:
            mag, norm = replica(c.grid.environment(int(env)), c.freqs_hz, c.source_depths_m, c.ranges_m)
            for b, ((start, stop), w) in enumerate(zip(plan.blocks, writers)):
                members = record_members(mag[:, start:stop], norm[:, start:stop], plan.header(env, b))
                w.add(train_key(int(env), b), members, samples=mag.shape[0] * (stop - start))
    return [{"path": plan.shard_path(group, b), "kind": "train", "group": group, "block": b, "records": w.info.records,
             "samples": w.info.samples, "bytes": w.info.bytes, "sha256": w.info.sha256, "envs": envs.tolist()}
            for b, w in enumerate(writers)]


def intact(root: Path, row: dict) -> bool:
    """The shard of a journal row is on disk with the recorded size and sha256."""
    path = root / row["path"]
    return path.is_file() and path.stat().st_size == row["bytes"] and sha256_file(path) == row["sha256"]


class ShardActor:
    """One per CPU; holds the plan, runs tasks. Made a Ray actor by `generate`."""

    def __init__(self, config, with_eval: bool, root: str, job: str):
        # Re-derived here (it is deterministic) so that the constructor arguments stay small and
        # travel inside the actor's creation task, which is what a restart replays.
        self.plan, self.sets = prepare(config, with_eval)
        self.root, self.job = Path(root), job
        self._warm_up()

    def _warm_up(self):
        """Pay imports and first-call set-up once per actor, not in its first task."""
        c = self.plan.config
        # the full positions, so that every code path (and numba compile) of a task is taken
        replica(c.grid.environment(0), c.freqs_hz, c.source_depths_m, c.ranges_m)

    def pid(self) -> int:
        return os.getpid()

    def run(self, task: Task) -> dict:
        cpu0 = time.process_time()
        if task.expected and all(intact(self.root, row) for row in task.expected):
            rows, reused = list(task.expected), True
        elif task.kind == "train":
            rows, reused = write_group(self.plan, self.root, task.index, self.job), False
        else:
            rows, reused = [write_set(self.sets[task.index], self.plan.config.freqs_hz, self.root, self.job)], False
        envs = len(self.plan.groups[task.index]) if task.kind == "train" else 0
        return {"rows": rows, "reused": reused, "envs": envs, "pid": os.getpid(), "cpu_s": time.process_time() - cpu0}


class Progress:
    """Shards and environments done, rate and ETA, on one line at most every `every_s` seconds."""

    def __init__(self, shards: int, envs: int, out=sys.stderr, every_s: float = 2.0):
        self.total_shards, self.total_envs, self.out = shards, envs, out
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


def check_output(root: Path, plan) -> dict:
    """The dataset.json of this plan, once root is known to be new, empty, or an earlier output of
    this same plan and engine (to resume)."""
    info = json.loads(json.dumps(plan.dataset_info()))  # as it reads back from dataset.json
    if (root / DATASET).is_file():
        old = read_dataset(root, finished=False)
        if old["engine"]["id"] != info["engine"]["id"]:
            raise ConfigError("--out", str(root), f"a dataset of this engine to resume ({info['engine']['id']}); it was "
                                                  f"written by engine {old['engine']['id']}: generate into a new directory")
        same = ("config", "engine")
        if {k: v for k, v in old.items() if k not in same} != {k: v for k, v in info.items() if k not in same}:
            raise ConfigError("--out", str(root), "an empty directory, or one written with this same grid and "
                                                  "generate settings (to resume it)")
    elif root.exists() and (not root.is_dir() or any(p.name != LOCK for p in root.iterdir())):
        raise ConfigError("--out", str(root), "a new or empty directory, or an earlier output of this job")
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


def remove_partial(root: Path):
    """Delete files left half-written by dead writers (their names carry the job id that wrote
    them). Call only while holding the output lock and with no writer of this job alive."""
    for stale in root.glob(f"**/*{TMP_MARK}*"):
        stale.unlink(missing_ok=True)


def generate(config, root, *, address: str | None = None, workers: int | None = None, with_eval: bool = True,
             out=sys.stderr, on_result=None) -> dict:
    """Generate (or complete) the dataset of `config` in `root`; returns a summary.

    Everything that can be refused is refused before any work: the config, --workers, the output
    (another job's lock, another grid or engine). While the job runs the dataset is unfinished: its
    manifest/shards.parquet is written last, and readers refuse a dataset without it.

    on_result(result) is called in the driver after each finished task (result: rows, reused, envs,
    pid of the actor process that ran it, cpu_s it took there)."""
    plan, sets = prepare(config, with_eval)
    if workers is not None and workers < 1:
        raise ConfigError("--workers", workers, "an integer >= 1")
    check_address(address)
    root = check_out_dir("--out", root)  # a file, or a folder under one: mkdir would raise
    created = not root.exists()
    root.mkdir(parents=True, exist_ok=True)
    try:
        with OutputLock(root, out) as lock:
            info = check_output(root, plan)
            write_json(root / DATASET, info)
            (root / SHARDS).unlink(missing_ok=True)
            (root / VERIFIED).unlink(missing_ok=True)
            remove_partial(root)
            return _run(plan, sets, root, lock.job, address, workers, with_eval, out, on_result)
    except ConfigError:
        if created and not any(root.iterdir()):
            root.rmdir()  # refused: leave nothing behind
        raise


def _run(plan, sets, root: Path, job: str, address, workers, with_eval, out, on_result) -> dict:
    config = plan.config
    tasks = make_tasks(plan, sets, read_journal(root))
    import ray
    from ray.util import ActorPool
    t0 = time.monotonic()
    started = connect(address)
    actors = []
    try:
        n_workers = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        actor = ray.remote(ShardActor).options(num_cpus=1, max_restarts=-1, max_task_retries=TASK_RETRIES)
        actors = [actor.remote(config, with_eval, str(root.resolve()), job) for _ in range(min(n_workers, len(tasks)))]
        ray.get([a.pid.remote() for a in actors])  # started: the rate and ETA then count only work
        t_work = time.monotonic()
        progress = Progress(len(plan.groups) * len(plan.blocks) + len(sets), plan.n_envs, out)
        print(f"generate: {len(tasks)} tasks on {len(actors)} actors, output {root}, job {job}", file=out, flush=True)
        done, pids, cpu_s = [], set(), 0.0
        for result in ActorPool(actors).map_unordered(lambda a, t: a.run.remote(t), tasks):
            if not result["reused"]:
                append_journal(root, result["rows"])
            done += result["rows"]
            pids.add(result["pid"])
            cpu_s += result["cpu_s"]
            progress.update(result)
            if on_result is not None:
                on_result(result)
    finally:
        for a in actors:
            ray.kill(a)
        if started:
            ray.shutdown()
    remove_partial(root)
    # a run without evaluation sets keeps those an earlier run wrote
    done += [r for r in read_journal(root).values() if r["kind"] == "eval" and intact(root, r)
             and r["path"] not in {d["path"] for d in done}]
    write_manifest(root, done, plan)
    seconds = time.monotonic() - t_work
    summary = {"shards": len(done), "reused": progress.reused, "environments": plan.n_envs,
               "new_environments": progress.new_envs, "bytes": sum(r["bytes"] for r in done),
               "samples": sum(r["samples"] for r in done if r["kind"] == "train"), "seconds": seconds,
               "startup_seconds": t_work - t0, "actor_cpu_seconds": cpu_s, "workers": len(actors), "pids": sorted(pids),
               "job": job}
    print(f"generate: done, {summary['shards']} shards ({summary['reused']} reused), {summary['bytes'] / 1e6:.1f} MB, "
          f"{summary['samples']:,} training samples in {seconds:.1f} s (+ {t_work - t0:.1f} s starting Ray and actors)",
          file=out, flush=True)
    return summary


