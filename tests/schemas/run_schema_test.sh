#!/usr/bin/env bash
# Validates every JSON the project reads or writes against schemas/*.schema.json:
#   run_schema_test.sh SSME_SYNTH SSME_EVAL WORKDIR SCHEMAS_DIR REPO_DIR
# Generates the tiny synthetic subset (gt/, pred/) and its topology descriptors, evaluates it
# (results/, leaderboard.json, cache/ with error maps embedded), rebuilds a leaderboard from the
# results (`ssme_eval leaderboard`), compares two entries (`ssme_eval compare --out`) and two runs
# (one of a --sequences selection; the first with --export-maps sidecars), prepares
# the benchmark.json of the tiny Multiface-shaped tree (`ssme_eval prepare`), fails a run on a
# collapsed predicted frame (failures.json), then runs
# validate_schemas.py over all of it and the repo's regions/. The interpreter is $SSME_PYTHON3
# (default: Debian's /usr/bin/python3). Exit 77 (a
# skip) when python3-jsonschema is not installed.
set -euo pipefail

if [[ $# -ne 5 ]]; then
  echo "usage: $0 SSME_SYNTH SSME_EVAL WORKDIR SCHEMAS_DIR REPO_DIR" >&2
  exit 2
fi
synth=$1 eval=$2 work=$3 schemas=$4 repo=$5
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

python=${SSME_PYTHON3:-/usr/bin/python3}
if [[ ! -x $python ]]; then
  python=$(command -v python3 || true)
fi
if [[ -z $python ]]; then
  echo "run_schema_test: skipped: no python3" >&2
  exit 77
fi
if ! "$python" -c 'import jsonschema' 2>/dev/null; then
  echo "run_schema_test: skipped: python3-jsonschema is not installed for $python" >&2
  exit 77
fi

rm -rf "$work"
mkdir -p "$work"
"$synth" --size tiny --out "$work/data"
"$synth" --write-topologies "$work/regions"

heatmaps=()
if "$eval" --help 2>/dev/null | grep -q -- '--heatmaps'; then
  heatmaps=(--heatmaps 0)  # error maps: results/ list them, cache records embed them
fi
exports=()
if "$eval" --help 2>/dev/null | grep -q -- '--export-maps'; then
  exports=(--export-maps png,tiff,flo)  # exports/<entry>/<sequence>_<frame>.json sidecars
fi
"$eval" --gt "$work/data/gt" --pred "$work/data/pred" --out "$work/out" --windows 5 --quiet \
  "${heatmaps[@]}" "${exports[@]}"
"$eval" leaderboard "$work"/out/results/*.json --out "$work/leaderboard_only" --quiet
"$synth" --size tiny --layout multiface --out "$work/multiface"
"$eval" prepare "$work/multiface" --topology synthetic_gt --quiet
if "$eval" --help 2>/dev/null | grep -q 'ssme_eval compare'; then
  results=("$work"/out/results/*.json)
  "$eval" compare "${results[0]}" "${results[1]}" --out "$work/leaderboard_only/comparison.json" \
    > /dev/null
fi
if "$eval" --help 2>/dev/null | grep -q 'compare RUN_A RUN_B'; then
  # Two runs of other options, compared entry by entry, and a run of a --sequences selection.
  "$eval" --gt "$work/data/gt" --pred "$work/data/pred" --out "$work/out_b" --windows 4 \
    --cd-every 0 --sequences '*jaw*' --quiet
  "$eval" compare "$work/out" "$work/out_b" --out "$work/leaderboard_only/run_comparison.json" \
    > /dev/null
fi

# A run with a failed pair (a collapsed predicted frame) writes failures.json (protocol 6.8).
mkdir -p "$work/pred_failed"
cp -r "$work/data/pred/flowface_like" "$work/pred_failed/"
obj=$(ls "$work"/pred_failed/flowface_like/*/meshes/*.obj | head -1)
awk '/^v /{print "v 1 2 3"; next} {print}' "$obj" >"$obj.tmp" && mv "$obj.tmp" "$obj"
rc=0
"$eval" --gt "$work/data/gt" --pred "$work/pred_failed" --out "$work/out_failed" --windows 2 \
  --cd-every 1 --quiet 2>/dev/null || rc=$?
if [[ $rc -ne 3 || ! -f $work/out_failed/failures.json ]]; then
  echo "run_schema_test: a run with a collapsed frame exited $rc without failures.json" >&2
  exit 1
fi

exec "$python" "$here/validate_schemas.py" --schemas "$schemas" --shipped "$repo/regions" \
  --tree "$work/data/gt" --tree "$work/data/pred" --tree "$work/out" \
  --tree "$work/leaderboard_only" --tree "$work/multiface" --tree "$work/regions" \
  $([ -d "$work/out_b" ] && echo --tree "$work/out_b") \
  --tree "$repo/regions" --tree "$work/out_failed"
