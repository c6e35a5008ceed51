#!/usr/bin/env bash
# The whole evaluation report on a Slurm cluster: the domain and hemisphere sweeps as an array job
# of shards, the other parts as one job, then the merge as a job that waits for both.
#
#   sbatch eval/slurm/report.sbatch            (from the repository root, after scripts/setup)
#
# This file submits the three jobs and returns; each job runs this same file with a role. The
# results and the report go to $SIFTSERVO_EVAL_OUT (default eval-report), shared by the nodes.
# Shards: $SIFTSERVO_EVAL_SHARDS (default 16). Cores per job: 2 (one renderer per core).
#SBATCH --job-name=siftservo-eval
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=slurm-%x-%j.out
set -euo pipefail
root=${SLURM_SUBMIT_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}
cd "$root"
eval_bin=${SIFTSERVO_EVAL:-$root/build/eval/siftservo-eval}
out=${SIFTSERVO_EVAL_OUT:-eval-report}
shards=${SIFTSERVO_EVAL_SHARDS:-16}
jobs=${SLURM_CPUS_PER_TASK:-2}
role=${1:-submit}
sweeps=domain,hemisphere
others=gamma,scale_depth,trajectories,tilt,occlusion,compute,matching,roll,objects

case "$role" in
  submit)
    mkdir -p "$out"
    array=$(sbatch --parsable --array=0-$((shards - 1)) --job-name=siftservo-eval-shard "$0" shard)
    rest=$(sbatch --parsable --job-name=siftservo-eval-parts "$0" parts)
    merge=$(sbatch --parsable --dependency=afterok:${array}:${rest} --job-name=siftservo-eval-merge "$0" merge)
    echo "submitted: shards $array (0..$((shards - 1))), parts $rest, merge $merge (after both) -> $out/report.md"
    ;;
  shard)
    "$eval_bin" --only "$sweeps" --shard "${SLURM_ARRAY_TASK_ID}/${shards}" --jobs "$jobs" --out "$out"
    ;;
  parts)
    "$eval_bin" --only "$others" --jobs "$jobs" --out "$out"
    ;;
  merge)
    "$eval_bin" merge --out "$out"
    ;;
  *)
    echo "usage: sbatch eval/slurm/report.sbatch [submit|shard|parts|merge]" >&2
    exit 2
    ;;
esac
