#!/bin/sh
# Submits a graspsim batch as a Slurm job array, one shard per task, then a merge job that runs
# after every task (docs/batch.md, "Slurm").
#   scripts/slurm/batch_array.sh MANIFEST.yaml OUT_DIR N [extra batch options...]
# Shard I of N runs `graspsim batch MANIFEST --out OUT_DIR/shard_I --shard I/N` (task I of
# `sbatch --array=0-(N-1)`); the merge job (`--dependency=afterok:<array>`) runs
# `graspsim merge OUT_DIR/shard_0 ... --out OUT_DIR/merged`. Prints "<array job id> <merge job id>".
# A task that ends with exit 3 or 4 (negative verdicts, failed items: recorded in its files) counts
# as done for Slurm; exit 1 or 2 fails it, and the merge does not run. A task killed by its time
# limit can be resubmitted as it was: the batch resumes (done items are skipped).
# Environment: GRASPSIM (the binary; default `graspsim` on PATH), SBATCH_ARGS (more sbatch options,
# e.g. "--partition=debug --time=01:00:00 --cpus-per-task=8").
set -eu
if [ $# -lt 3 ]; then
  echo "usage: $0 MANIFEST.yaml OUT_DIR N [extra batch options...]" >&2
  exit 2
fi
manifest=$(realpath "$1"); out=$(realpath -m "$2"); n=$3; shift 3
case $n in '' | *[!0-9]*) echo "$0: N must be a positive integer, got '$n'" >&2; exit 2 ;; esac
[ "$n" -ge 1 ] || { echo "$0: N must be at least 1" >&2; exit 2; }
bin=${GRASPSIM:-graspsim}
case $bin in */*) bin=$(realpath "$bin") ;; esac
mkdir -p "$out/logs"
extra=""
for a in "$@"; do extra="$extra '$(printf %s "$a" | sed "s/'/'\\\\''/g")'"; done
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_ARGS:-} --job-name=graspsim-batch --array=0-$((n - 1)) \
  --output="$out/logs/shard_%a.out" --wrap "
i=\$SLURM_ARRAY_TASK_ID
'$bin' batch '$manifest' --out '$out/shard_'\$i --shard \$i/$n --threads \${SLURM_CPUS_PER_TASK:-\$(nproc)} --quiet $extra
rc=\$?
[ \$rc -eq 0 ] || [ \$rc -eq 3 ] || [ \$rc -eq 4 ] || exit \$rc")
array=${array%%;*}
shards=""
i=0
while [ $i -lt "$n" ]; do shards="$shards '$out/shard_$i'"; i=$((i + 1)); done
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --job-name=graspsim-merge --dependency=afterok:"$array" \
  --output="$out/logs/merge.out" --wrap "
'$bin' merge $shards --out '$out/merged' $(printf %s "$extra" | grep -q -- --no-wall-time && echo --no-wall-time)
rc=\$?
echo \"merge exit \$rc\" > '$out/merged.exit'
[ \$rc -eq 0 ] || [ \$rc -eq 3 ] || [ \$rc -eq 4 ] || exit \$rc")
merge=${merge%%;*}
echo "$array $merge"
