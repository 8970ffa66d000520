#!/usr/bin/env bash
# tests/reliability/determinism.sh SSME_EVAL SSME_SYNTH WORK_DIR
# The outputs of ssme_eval do not depend on the thread count or on the work split.
# On the synthetic "tiny" subset (generated here), compares byte for byte every output file
# (results/*.json, leaderboard.json, the reports; not the cache) of
#   --threads 1   vs   --threads 2
#   one run (--threads 2)   vs   --shard 0/3, 1/3, 2/3 (threads 1, 2, 1) + `ssme_eval merge`,
# the shards given other spellings of the same folders (relative, with "./" and "..").
set -uo pipefail
if [ $# -ne 3 ]; then
  echo "usage: determinism.sh SSME_EVAL SSME_SYNTH WORK_DIR" >&2
  exit 2
fi
EVAL=$(realpath "$1") SYNTH=$(realpath "$2") WORK=$(realpath -m "$3")
rm -rf "$WORK"
mkdir -p "$WORK"
fail=0
run() {  # run <label> <args...>: ssme_eval under a 10 min timeout; stops the script on failure
  local label=$1
  shift
  timeout 600 "$EVAL" --quiet "$@" 2>"$WORK/$label.err"
  local rc=$?
  if [ $rc -ne 0 ]; then
    echo "FAIL [$label] ssme_eval exited $rc:" >&2
    cat "$WORK/$label.err" >&2
    exit 1
  fi
}
same_outputs() {  # same_outputs <label> <dir a> <dir b>
  local label=$1 a=$2 b=$3
  local list_a list_b
  list_a=$(cd "$a" && find . -type f ! -path './cache/*' | sort)
  list_b=$(cd "$b" && find . -type f ! -path './cache/*' | sort)
  if [ "$list_a" != "$list_b" ]; then
    echo "FAIL [$label] different output files:" >&2
    diff <(echo "$list_a") <(echo "$list_b") >&2
    fail=1
    return
  fi
  if ! echo "$list_a" | grep -q '^./results/.*\.json$'; then
    echo "FAIL [$label] no results/*.json written" >&2
    fail=1
    return
  fi
  local n=0
  while read -r f; do
    n=$((n + 1))
    if ! cmp -s "$a/$f" "$b/$f"; then
      echo "FAIL [$label] $f differs" >&2
      fail=1
    fi
  done <<<"$list_a"
  echo "ok   [$label] $n files byte-identical" >&2
}

timeout 600 "$SYNTH" --size tiny --out "$WORK/data" 2>"$WORK/synth.err" || {
  cat "$WORK/synth.err" >&2
  exit 1
}
GT="$WORK/data/gt" PRED="$WORK/data/pred"
# A mesh file no GT frame matches: the results list it, relative to --pred (protocol 5.15).
first_meshes=$(ls -d "$PRED"/*/*/meshes | head -1)
cp "$(ls "$first_meshes"/* | head -1)" "$first_meshes/999999.obj"
# Fewer windows than the default 30 keep the suite short under ASan; the reductions are the same.
OPTS=(--windows 8 --cd-every 2 --heatmaps 0,5)
run threads1 --gt "$GT" --pred "$PRED" --out "$WORK/t1" --threads 1 "${OPTS[@]}"
run threads2 --gt "$GT" --pred "$PRED" --out "$WORK/t2" --threads 2 "${OPTS[@]}"
same_outputs "threads 1 vs 2" "$WORK/t1" "$WORK/t2"

threads=(1 2 1)
gts=("$GT" data/gt ./data/../data/gt)
preds=("$PRED" ./data/pred data/gt/../pred/)
for i in 0 1 2; do
  (cd "$WORK" && run "shard$i" --gt "${gts[$i]}" --pred "${preds[$i]}" --out "$WORK/shard$i" \
    --threads "${threads[$i]}" "${OPTS[@]}" --shard "$i/3") || exit 1
  if ls "$WORK/shard$i"/results/*.json >/dev/null 2>&1 || [ -e "$WORK/shard$i/leaderboard.json" ]; then
    echo "FAIL [shard $i/3] a shard run wrote results (only the merge may)" >&2
    fail=1
  fi
done
run merge merge "$WORK/shard0" "$WORK/shard1" "$WORK/shard2" --out "$WORK/merged"
same_outputs "1 shard vs 3 shards merged" "$WORK/t2" "$WORK/merged"
grep -qF '"unmatched_files": [' "$WORK/t2"/results/*.json &&
  grep -rqF '/meshes/999999.obj"' "$WORK/t2"/results/ || {
  echo "FAIL the unmatched mesh is not listed in the results" >&2
  fail=1
}
if grep -rqF "$WORK" "$WORK/t2"/results/ "$WORK/t2"/leaderboard.json; then
  echo "FAIL the results name the work folder: they depend on how --gt / --pred were typed" >&2
  fail=1
fi
exit $fail
