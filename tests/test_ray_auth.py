"""Ray's token authentication: on in the package's own runs, and a head with it refuses clients
without the token (gRPC and the dashboard's HTTP API alike)."""
import subprocess
import sys
import urllib.error
import urllib.request
from pathlib import Path

import pytest
from conftest import RAY, ray_env

from datagen.dataset.manifest import read_shards

ROOT = Path(__file__).resolve().parent.parent
CONNECT = "import ray; ray.init(address='{gcs}'); print('CPUs', ray.cluster_resources()['CPU'])"


def test_local_generate_keeps_token_auth_on(tmp_path):
    """The real local path, `python -m datagen generate`, with no RAY_AUTH_MODE set: the package
    turns token auth on, so its local Ray makes a token in ~/.ray/auth_token and runs with it."""
    home = tmp_path / "home"
    home.mkdir()
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "datagen", "generate", "--config", "configs/tiny.yaml", "--out",
                        str(out), "--no-eval"], cwd=ROOT, env=ray_env(home), capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    assert len((home / ".ray" / "auth_token").read_text().strip()) >= 32
    assert "Token authentication is disabled" not in r.stderr
    assert read_shards(out).num_rows == 28


def test_head_refuses_clients_without_its_token(ray_head, tmp_path):
    (tmp_path / "client").mkdir()
    no_token = ray_env(tmp_path / "client", RAY_AUTH_MODE="token")
    no_auth = ray_env(tmp_path / "client", RAY_AUTH_MODE="disabled")
    wrong = ray_env(tmp_path / "client", RAY_AUTH_MODE="token", RAY_AUTH_TOKEN="0" * 64)
    code = CONNECT.format(gcs=ray_head.gcs)
    for env in (no_token, no_auth, wrong):
        r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
        assert r.returncode != 0 and "CPUs" not in r.stdout, r.stdout + r.stderr[-2000:]
        assert "auth" in r.stderr.lower() or "token" in r.stderr.lower(), r.stderr[-2000:]
    r = subprocess.run([sys.executable, "-c", code], env=ray_head.env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "CPUs 2.0" in r.stdout, r.stderr[-2000:]

    # the dashboard (job submission API) likewise
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(f"{ray_head.dashboard}/api/jobs/", timeout=10)
    assert refused.value.code in (401, 403)
    ok = urllib.request.Request(f"{ray_head.dashboard}/api/jobs/", headers={"Authorization": f"Bearer {ray_head.token}"})
    assert urllib.request.urlopen(ok, timeout=10).status == 200
    r = subprocess.run([*RAY, "job", "list", "--address", ray_head.dashboard], env=no_token, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode != 0
