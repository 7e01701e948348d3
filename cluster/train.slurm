#!/bin/bash
# Train the nine paper models on SLURM: N nodes x 8 GPUs, one task per GPU (Lightning reads the
# ranks from SLURM's environment). From the repository root, with the project venv on a filesystem
# every node sees, and the dataset generated and verified there:
#
#   sbatch --nodes=2 cluster/train.slurm                          # all nine, in order
#   MODEL=ResNet50-2-2-R sbatch --nodes=2 cluster/train.slurm     # one of them
#
# Preemption and time limits: SLURM sends SIGUSR1 90 s before it stops the job; Lightning's SLURM
# plugin then writes a checkpoint into the model's run directory and requeues the job, and the
# requeued job resumes each model from its newest checkpoint (train.fit). A job resubmitted by hand
# resumes the same way.
#SBATCH --job-name=oceanloc-train
#SBATCH --ntasks-per-node=8
#SBATCH --gpus-per-node=8
#SBATCH --cpus-per-task=8
#SBATCH --time=48:00:00
#SBATCH --signal=SIGUSR1@90
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=oceanloc-train-%j.log
set -euo pipefail
DATA=${DATA:-/mnt/oceanloc/paper}
OUT=${OUT:-/mnt/oceanloc/runs}
NODES=${SLURM_JOB_NUM_NODES:-1}
# srun does not inherit --cpus-per-task from sbatch on Slurm 22.05-23.02: pass it, or the 6 loader
# workers of a rank share one core. One rank that fails ends the step at once instead of leaving
# the others to wait for the NCCL timeout.
SRUN=(srun --cpus-per-task="${SLURM_CPUS_PER_TASK:-8}" --kill-on-bad-exit=1)
if [ -n "${MODEL:-}" ]; then
  "${SRUN[@]}" .venv/bin/python -m train fit --config configs/train/paper.yaml --model "$MODEL" --data "$DATA" --out "$OUT" --trainer.devices 8 --trainer.num_nodes "$NODES"
else
  "${SRUN[@]}" .venv/bin/python -m train all --config configs/train/paper.yaml --data "$DATA" --out "$OUT" --trainer.devices 8 --trainer.num_nodes "$NODES"
fi
