"""The main job's screen (oceanloc.console): known third-party noise kept off it, every line kept in
the log, for this process and the processes it starts; the progress lines' rate."""
import subprocess
import sys
from pathlib import Path

import pytest

from oceanloc.console import is_noise

ROOT = Path(__file__).resolve().parent.parent

NOISE_SEEN = [  # lines as `make run` printed them before the filter
    "💡 Tip: For seamless cloud logging and experiment tracking, try installing [litlogger](https://pypi.org/project/litlogger/)",
    "/x/lightning/pytorch/utilities/_pytree.py:21: `isinstance(treespec, LeafSpec)` is deprecated, use ...",
    "/x/lightning/pytorch/utilities/data.py:123: Your `IterableDataset` has `__len__` defined. In combination ...",
    "/x/lightning/pytorch/callbacks/model_checkpoint.py:881: Checkpoint directory /o/runs/ResNet50-1 exists and is not empty.",
    "GPU available: False, used: False",
    "TPU available: False, using: 0 TPU cores",
    "Using bfloat16 Automatic Mixed Precision (AMP)",
    "[2026-12-16 15:44:07,325 I 2634 2634] authentication_token_loader.cc:421: Generated new authentication token and saved to /root/.ray/auth_token",
    "/x/lightning/pytorch/callbacks/throughput_monitor.py:140: When using the `ThroughputMonitor`, you need to define a "
    "`flops_per_batch` attribute or property in Classifier to compute the FLOPs.",
]
OURS = [
    "fit ResNet50-1: step 61/240 (25%), 4,191 samples/s, ETA 16 s, val_loss 0.8542",
    "generate: done, 38 shards (0 reused), 28.6 MB, 91,680 training samples in 2.2 s",
    "error: --focalize: got -1; allowed: an integer >= 0 (pulses)",
    "fit ResNet50-1: 240 steps on cpu x 1, precision bf16-mixed",
    "BAD train/b0/00000.tar: truncated: GPU available",
]


def test_noise_is_known_and_the_project_lines_are_not():
    assert all(is_noise(line) for line in NOISE_SEEN)
    assert not any(is_noise(line) for line in OURS)


def test_console_filters_this_process_and_its_children_and_logs_everything(tmp_path):
    log = tmp_path / "job.log"
    code = f"""
import subprocess, sys
from oceanloc.console import Console
with Console({str(log)!r}, header="test") as c:
    print("ours on stdout")
    print("GPU available: False, used: False", file=sys.stderr)
    subprocess.run([sys.executable, "-c", "import sys; print('child TPU available: no'); print('TPU available: False', file=sys.stderr); print('child line', file=sys.stderr)"])
    print("ours on stderr", file=sys.stderr)
print(f"hidden {{c.hidden}}")
"""
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == ["ours on stdout", "child TPU available: no", "hidden 2"]
    assert r.stderr.splitlines() == ["child line", "ours on stderr"]
    text = log.read_text()
    assert text.startswith("==> ") and "test" in text.splitlines()[0]
    for line in ("ours on stdout", "GPU available: False, used: False", "child TPU available: no",
                 "TPU available: False", "child line", "ours on stderr"):
        assert line in text.splitlines()


def test_the_progress_rate_is_the_recent_pace_not_the_average_since_the_start(monkeypatch):
    from types import SimpleNamespace

    from datagen.common import progress
    clock = [0.0]
    monkeypatch.setattr(progress, "time", SimpleNamespace(monotonic=lambda: clock[0]))
    t, count = progress.Throttle(5.0, start=100), 100  # a resumed count: the pace of what is done here

    def run(seconds, per_s):
        nonlocal count
        for _ in range(int(seconds / 5)):
            clock[0] += 5
            count += 5 * per_s
            rate = t.rate(count)
        return rate
    assert run(300, 10) == pytest.approx(10)
    clock[0] += 600  # the job stopped for 10 minutes (a suspended job, a node lost)
    assert t.rate(count) == pytest.approx(0)
    # then twice as fast: the rate is the new pace within the window, where the average since the
    # start would say 7.5 and an ETA 2.7 times too long
    assert run(300, 20) == pytest.approx(20)
    assert (count - 100) / clock[0] == pytest.approx(7.5)


def test_generation_progress_goes_to_stderr_as_it_is_at_the_call(monkeypatch):
    """Progress and the output lock print to sys.stderr looked up when they are made, not the stream
    of the moment their module was imported: a module first imported under a redirected stderr (a
    test's capture, a notebook cell's) printed later into that stream, closed by then."""
    import io

    from datagen.generation.generate import Progress
    from datagen.generation.output_lock import OutputLock
    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    p = Progress(1, 4)
    p.update({"rows": [0], "envs": 4, "reused": False})
    assert "generate: shards 1/1, environments 4/4" in err.getvalue()
    assert OutputLock("/nonexistent-store-for-the-test").out is err
