#!/usr/bin/env bash
# exe/demo.sh <build-dir> [extra ssme_eval args]
# Evaluates the simulated trackers on the synthetic Multiface-style demo subset (synthetic/README.md):
# generates it into <build-dir>/demo_data when missing or made by another ssme_synth build, then runs
#   <build-dir>/bin/ssme_eval --gt <build-dir>/demo_data/gt --pred <build-dir>/demo_data/pred
#                                   --out ssme_out [extra args]
# Unless the extra args set --cd-every, CD runs on every 10th frame (6 frames per sequence): CD
# with ICP costs about 4x the SSME per frame, and the demo must stay under 2 minutes on 2 cores.
# Unless they set --heatmaps or --heatmap-max, the report shows the error maps of frames 0 and 30
# on one scale, 0-8 px (the paper's Fig. 5).
# Environment: SSME_DEMO_OUT (default ssme_out), SSME_DEMO_SEED (default 1).
set -euo pipefail

if [ $# -lt 1 ]; then
  echo "usage: exe/demo.sh <build-dir> [extra ssme_eval args]" >&2
  exit 2
fi
BUILD=$1
shift
OUT=${SSME_DEMO_OUT:-ssme_out}
SEED=${SSME_DEMO_SEED:-1}
SYNTH="$BUILD/bin/ssme_synth"
EVAL="$BUILD/bin/ssme_eval"
DATA="$BUILD/demo_data"

for tool in "$SYNTH" "$EVAL"; do
  if [ ! -x "$tool" ]; then
    echo "demo.sh: $tool does not exist: build it first (./run build, or" >&2
    echo "         cmake --build $BUILD --target $(basename "$tool"))" >&2
    exit 1
  fi
done

# The stamp ties the data to the generator binary and the seed, so a rebuilt generator regenerates.
STAMP="seed=$SEED synth=$(sha256sum "$SYNTH" | cut -d' ' -f1)"
if [ ! -f "$DATA/.stamp" ] || [ "$(cat "$DATA/.stamp")" != "$STAMP" ]; then
  echo "[demo] generating the synthetic demo subset into $DATA" >&2
  rm -rf "$DATA.tmp"
  "$SYNTH" --size demo --seed "$SEED" --out "$DATA.tmp"
  echo "$STAMP" > "$DATA.tmp/.stamp"
  rm -rf "$DATA"
  mv "$DATA.tmp" "$DATA"
else
  echo "[demo] using the synthetic demo subset in $DATA" >&2
fi

CD_DEFAULT=(--cd-every 10)
# Error maps of frames 0 and 30 on one colour scale, so the report's Fig. 5 compares the trackers.
MAP_DEFAULT=(--heatmaps 0,30 --heatmap-max 8)
for arg in "$@"; do
  case "$arg" in
    --cd-every|--cd-every=*) CD_DEFAULT=() ;;
    --heatmaps|--heatmaps=*|--heatmap-max|--heatmap-max=*) MAP_DEFAULT=() ;;
  esac
done
DEFAULTS=("${CD_DEFAULT[@]}" "${MAP_DEFAULT[@]}")

start=$(date +%s)
"$EVAL" --gt "$DATA/gt" --pred "$DATA/pred" --out "$OUT" "${DEFAULTS[@]}" "$@"
end=$(date +%s)
echo "[demo] ssme_eval took $((end - start)) s" >&2
echo "[demo] report: $OUT/ (leaderboard.json, results/*.json and the reports beside them)" >&2
for f in "$OUT/report.html" "$OUT/leaderboard.md"; do
  [ -f "$f" ] && echo "[demo]   $f" >&2
done
exit 0
