"""cluster/: the Ray cluster-launcher config and the KubeRay RayJob load, what they run exists, and
they name the Ray and Python of requirements.lock (a cluster needs the same on driver, head and workers)."""
import argparse
import re
import shlex
from pathlib import Path

import yaml

from datagen.cli import COMMANDS

ROOT = Path(__file__).resolve().parent.parent
CLUSTER = ROOT / "cluster"


def locked() -> tuple[str, str]:
    """(Ray version, Python as 'py311') of requirements.lock."""
    text = (ROOT / "requirements.lock").read_text()
    ray_version = re.search(r"^ray==(\S+)$", text, re.M).group(1)
    major, minor = re.search(r"^# python (\d+)\.(\d+)$", text, re.M).groups()
    return ray_version, f"py{major}{minor}"


RAY_VERSION, PYTHON = locked()
IMAGE = f"rayproject/ray:{RAY_VERSION}-{PYTHON}-cpu"


def parse_datagen(command: str, home: str) -> tuple[str, argparse.Namespace]:
    """Parse `python -m datagen CMD ...` with the command's own arguments; home maps to the repo."""
    words = shlex.split(command.replace(home, str(ROOT)))
    i = words.index("datagen")
    assert words[i - 2:i] == ["python", "-m"], command
    name, args = words[i + 1], words[i + 2:]
    p = argparse.ArgumentParser(prog=name, exit_on_error=False)
    COMMANDS[name][0].add_arguments(p)
    return name, p.parse_args(args)


def test_cluster_launcher_config_is_valid_and_runs_the_package():
    from ray.autoscaler._private.util import validate_config
    cfg = yaml.safe_load((CLUSTER / "ray-cluster.yaml").read_text())
    validate_config(cfg)  # Ray's own schema check, as `ray up` does
    assert cfg["docker"]["image"] == IMAGE
    assert (ROOT / cfg["file_mounts"]["~/oceanloc"] / "pyproject.toml").is_file()
    commands = [c for c in cfg["setup_commands"] if "-m datagen" in c]
    assert commands and "pip install -c ~/oceanloc/requirements.lock -e ~/oceanloc" in cfg["setup_commands"]
    for c in commands:
        name, args = parse_datagen(c, "~/oceanloc")
        assert Path(args.config).is_file()
    # the submit command in the header runs generate on the shared mount
    header = (CLUSTER / "ray-cluster.yaml").read_text()
    submit = re.search(r"python -m datagen generate[^\n]*", header).group(0)
    name, args = parse_datagen(submit, "~/oceanloc")
    assert name == "generate" and (ROOT / args.config).is_file() and args.out.startswith("/mnt/oceanloc/")
    assert "/mnt/oceanloc" in cfg["initialization_commands"][2]
    assert any("/mnt/oceanloc" in o for o in cfg["docker"]["run_options"])  # the mount, inside the container


def test_rayjob_manifest_runs_generate_on_the_shared_volume():
    docs = list(yaml.safe_load_all((CLUSTER / "rayjob.yaml").read_text()))
    pvc, job = docs
    assert pvc["kind"] == "PersistentVolumeClaim" and pvc["spec"]["accessModes"] == ["ReadWriteMany"]
    assert job["apiVersion"] == "ray.io/v1" and job["kind"] == "RayJob"
    spec = job["spec"]
    assert spec["rayClusterSpec"]["rayVersion"] == RAY_VERSION
    name, args = parse_datagen(spec["entrypoint"], "/home/ray/oceanloc")
    assert name == "generate" and Path(args.config).is_file()
    groups = [spec["rayClusterSpec"]["headGroupSpec"]] + spec["rayClusterSpec"]["workerGroupSpecs"]
    for g in groups:
        pod = g["template"]["spec"]
        (container,) = pod["containers"]
        mounts = {m["name"]: m["mountPath"] for m in container["volumeMounts"]}
        claims = {v["name"]: v["persistentVolumeClaim"]["claimName"] for v in pod["volumes"]}
        assert any(args.out.startswith(mounts[n] + "/") and claims[n] == pvc["metadata"]["name"] for n in mounts)
        assert container["image"].endswith(f"oceanloc:{RAY_VERSION}")
    # the image the manifest names is built from cluster/Dockerfile, which installs this repository
    docker = (CLUSTER / "Dockerfile").read_text()
    assert f"FROM {IMAGE}\n" in docker and "pip install --no-cache-dir -c /home/ray/oceanloc/requirements.lock" in docker
    copied = [s for src in re.findall(r"^COPY \S+ (.+) /home/ray/oceanloc/?\S*$", docker, re.M) for s in src.split()]
    assert {"pyproject.toml", "requirements.lock", "datagen", "configs", "train", "oceanloc"} <= set(copied) and all((ROOT / s).exists() for s in copied)


def test_slurm_script_runs_the_train_commands_with_their_own_arguments():
    """cluster/train.slurm: each srun line parses with the train command's own parser, names the paper
    config, and asks Lightning for the GPUs SLURM gives (8 per node, N nodes)."""
    from train.cli import COMMANDS as TRAIN
    text = (CLUSTER / "train.slurm").read_text()
    assert "#SBATCH --ntasks-per-node=8" in text and "#SBATCH --gpus-per-node=8" in text
    # requeue before the time limit (Lightning's SLURM plugin acts on SIGUSR1), CPUs for the loader
    # workers on the step itself, and one failed rank ends the step
    assert "#SBATCH --signal=SIGUSR1@90" in text and "#SBATCH --requeue" in text
    (srun,) = [line for line in text.splitlines() if line.startswith("SRUN=(")]
    assert shlex.split(srun[len("SRUN=("):-1]) == ["srun", '--cpus-per-task=${SLURM_CPUS_PER_TASK:-8}',
                                                  "--kill-on-bad-exit=1"]
    lines = [line.strip() for line in text.splitlines() if line.strip().startswith('"${SRUN[@]}" ')]
    assert len(lines) == 2
    for line in lines:
        words = shlex.split(line.replace('"$MODEL"', "ResNet50-2-2-R").replace('"$DATA"', "/d")
                            .replace('"$OUT"', "/o").replace('"$NODES"', "2"))
        i = words.index("train")
        assert words[i - 2:i] == [".venv/bin/python", "-m"]
        name, rest = words[i + 1], words[i + 2:]
        p = argparse.ArgumentParser(prog=name, exit_on_error=False)
        TRAIN[name][0].add_arguments(p)
        args = p.parse_args(rest)
        assert (ROOT / args.config).is_file() and args.trainer_devices == "8" and args.trainer_num_nodes == "2"
