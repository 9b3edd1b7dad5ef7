#!/usr/bin/env bash
# Merges the parts written by the shard array (shard.sbatch) into the files
# the unsharded command writes. Submit it after the array:
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID --kill-on-invalid-dep=yes deploy/slurm/merge.sbatch
#
# Environment:
#   GEAROPT          gearopt binary (default: gearopt on PATH)
#   GEAROPT_PARTS    folder of the parts (required)
#   GEAROPT_SHARDS   N: merges PARTS/part-*-of-N.jsonl, so parts of an
#                    earlier split of the same folder are not picked up
#                    (default: every PARTS/part-*.jsonl)
#   GEAROPT_OUT      folder of the merged output (required)
#   GEAROPT_MERGE_ARGS  options of gearopt merge (default: --json --quiet)
#   GEAROPT_STDOUT   file in GEAROPT_OUT that receives merge's standard
#                    output, the unsharded command's stdout (default: stdout.json)
#SBATCH --job-name=gearopt-merge
#SBATCH --ntasks=1
set -euo pipefail

: "${GEAROPT_PARTS:?set GEAROPT_PARTS to the folder of the parts}"
: "${GEAROPT_OUT:?set GEAROPT_OUT to the folder of the merged output}"
gearopt=${GEAROPT:-gearopt}
if [ -z "${GEAROPT_MERGE_ARGS+set}" ]; then
  GEAROPT_MERGE_ARGS="--json --quiet"
fi
# A list of options, split at whitespace.
read -r -a merge_args <<<"$GEAROPT_MERGE_ARGS"

shopt -s nullglob
parts=("$GEAROPT_PARTS"/part-*-of-"${GEAROPT_SHARDS:-*}".jsonl)
if [ "${#parts[@]}" -eq 0 ]; then
  echo "gearopt merge: no part-*-of-${GEAROPT_SHARDS:-*}.jsonl in $GEAROPT_PARTS" >&2
  exit 2
fi

mkdir -p "$GEAROPT_OUT"
echo "gearopt merge of ${#parts[@]} parts from $GEAROPT_PARTS into $GEAROPT_OUT on $(hostname)" >&2
exec "$gearopt" merge "${parts[@]}" --out "$GEAROPT_OUT" "${merge_args[@]}" >"$GEAROPT_OUT/${GEAROPT_STDOUT:-stdout.json}"
