"""`ray job submit` against a real Ray head on loopback generates the tiny grid.

The head is `ray start --head --block` in its own temp dir with its own ports (GCS, dashboard and
dashboard agent, which otherwise defaults to 52365 and would collide with a local Ray already
running). It is stopped by signalling that blocking `ray start`, which takes down exactly the
processes it started, and not with `ray stop`, which would kill every Ray process of the user
(the session's ray_local included). So this test may run in any order with the others.
"""
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import pytest

from datagen.manifest import read_shards
from datagen.verify import verify

ROOT = Path(__file__).resolve().parent.parent
RAY = [sys.executable, "-m", "ray.scripts.scripts"]  # the `ray` CLI of this interpreter


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ray_env() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    return {**env, "RAY_AUTH_MODE": "disabled"}


@pytest.fixture
def ray_head():
    temp = tempfile.mkdtemp(prefix="rayhead-", dir="/tmp")  # short: Ray's socket paths must fit in 107 bytes
    dash = free_port()
    cmd = [*RAY, "start", "--head", "--block", "--node-ip-address=127.0.0.1", f"--port={free_port()}",
           f"--temp-dir={temp}", "--object-store-memory=200000000", "--num-cpus=2", "--include-dashboard=true",
           "--dashboard-host=127.0.0.1", f"--dashboard-port={dash}", f"--dashboard-agent-listen-port={free_port()}",
           "--disable-usage-stats"]
    log = open(Path(temp) / "head.log", "w")
    head = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=ray_env(), start_new_session=True)
    url = f"http://127.0.0.1:{dash}"
    try:
        deadline = time.monotonic() + 90
        while True:
            try:
                urllib.request.urlopen(f"{url}/api/version", timeout=2).read()
                break
            except OSError:
                alive = head.poll() is None and time.monotonic() < deadline
                assert alive, (Path(temp) / "head.log").read_text()[-3000:]
                time.sleep(0.5)
        yield url
    finally:
        head.send_signal(signal.SIGTERM)  # `ray start --block` stops the processes it started
        try:
            head.wait(60)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
        log.close()
        shutil.rmtree(temp, ignore_errors=True)


def test_ray_job_submit_generates_the_tiny_grid(ray_head, tmp_path):
    """The README's command, from the repository root (.rayignore and .gitignore keep the upload small)."""
    out = tmp_path / "out"
    submit = [*RAY, "job", "submit", "--address", ray_head, "--working-dir", ".", "--",
              "python", "-m", "datagen", "generate", "--config", "configs/tiny.yaml", "--out", str(out)]
    deadline = time.monotonic() + 60
    while True:  # the job agent can come up a few seconds after the dashboard answers
        r = subprocess.run(submit, cwd=ROOT, capture_output=True, text=True, env=ray_env(), timeout=300)
        if r.returncode == 0 or "No available agent" not in r.stderr + r.stdout or time.monotonic() > deadline:
            break
        time.sleep(2)
    log = r.stdout + r.stderr
    assert r.returncode == 0, log[-4000:]
    assert "succeeded" in log and "generate: done, 38 shards (0 reused)" in log
    assert "tasks on 2 actors" in log  # one actor per CPU of the cluster it joined
    assert verify(out) == []
    assert sum(r["samples"] for r in read_shards(out).to_pylist() if r["kind"] == "train") == 16 * 30 * 191
