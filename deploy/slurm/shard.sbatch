#!/usr/bin/env bash
# One shard of a gearopt study per task of a Slurm job array.
#
#   sbatch --array=0-$((N - 1)) deploy/slurm/shard.sbatch sweep --omega1 0.5:1.0:0.02 ...
#
# Task K of the array runs `gearopt ARGS... --shard auto --resume --out PARTS`,
# which writes PARTS/part-K-of-N.jsonl (gearopt reads K and N from
# SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT).
# deploy/slurm/submit submits this array and the merge job (merge.sbatch);
# docs/cluster.md describes the workflow.
#
# Environment (sbatch passes the submitting shell's environment on):
#   GEAROPT              gearopt binary (default: gearopt on PATH)
#   GEAROPT_PARTS        folder of the parts (required, shared by all nodes)
#   GEAROPT_SHARD_TOTAL  N, only when re-submitting some indices of an array
#                        (--array=3,7): the tasks then run --shard K/N with
#                        K = SLURM_ARRAY_TASK_ID, since --shard auto would
#                        count only the re-submitted tasks
#
# --requeue: a pre-empted or failed-node task is queued again under the same
# job id, and --resume makes it continue its part instead of starting over.
#SBATCH --job-name=gearopt-shard
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail

: "${GEAROPT_PARTS:?set GEAROPT_PARTS to the folder of the parts}"
: "${SLURM_ARRAY_TASK_ID:?run this script as a job array: sbatch --array=0-(N-1)}"
gearopt=${GEAROPT:-gearopt}

if [ -n "${GEAROPT_SHARD_TOTAL:-}" ]; then
  shard="$SLURM_ARRAY_TASK_ID/$GEAROPT_SHARD_TOTAL"
else
  shard=auto
fi

# gearopt's thread pool (rayon) would otherwise use every CPU of the node,
# not the ones Slurm gave this task (SLURM_JOB_CPUS_PER_NODE: "4" or "4(x2)").
cpus=${SLURM_CPUS_PER_TASK:-${SLURM_JOB_CPUS_PER_NODE:-}}
cpus=${cpus%%(*}
if [ -z "${RAYON_NUM_THREADS:-}" ] && [ -n "$cpus" ]; then
  export RAYON_NUM_THREADS="$cpus"
fi

mkdir -p "$GEAROPT_PARTS"
echo "gearopt shard $shard (array task $SLURM_ARRAY_TASK_ID of job ${SLURM_ARRAY_JOB_ID:-?}) on $(hostname), ${RAYON_NUM_THREADS:-all} threads" >&2
exec "$gearopt" "$@" --shard "$shard" --resume --out "$GEAROPT_PARTS"
