#!/usr/bin/env bash
# The evaluation's shards as a cluster would run them: a small domain sweep in 4 shards through
# GNU parallel, merged, against the same sweep unsharded; the merged section must equal the
# unsharded one (but for its first line, the regenerate comment with the command and the time).
# Usage: tests/eval/shards.sh SIFTSERVO_EVAL PARAMS WORK
set -euo pipefail
eval_bin=$1
params=$2
work=$3
rm -rf "$work"
mkdir -p "$work/whole" "$work/sharded"
common=(--only domain --params "$params" --controllers jacobian,decoupled --jobs 1)
"$eval_bin" "${common[@]}" --out "$work/whole" >"$work/whole.txt" 2>&1
parallel --halt now,fail=1 -j 2 "$eval_bin" "${common[@]}" --shard {}/4 --out "$work/sharded" ::: 0 1 2 3 \
  >"$work/sharded.txt" 2>&1
for i in 0 1 2 3; do
  [[ -s $work/sharded/domain-shard-$i-of-4.csv ]] || { echo "shard $i wrote no domain-shard-$i-of-4.csv" >&2; exit 1; }
done
"$eval_bin" merge --only domain --params "$params" --out "$work/sharded" >"$work/merge.txt" 2>&1
if ! diff <(tail -n +2 "$work/whole/section-domain.md") <(tail -n +2 "$work/sharded/section-domain.md"); then
  echo "the merged report differs from the unsharded run's" >&2
  exit 1
fi
rows=$(grep -c '^| ' "$work/whole/section-domain.md" || true)
echo "merged report of 4 shards equals the unsharded run's ($rows table rows)"
