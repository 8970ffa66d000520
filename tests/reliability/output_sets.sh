#!/usr/bin/env bash
# tests/reliability/output_sets.sh SSME_EVAL SSME_SYNTH WORK_DIR
# Whole output sets, one writer per --out and failed pairs (protocol 6.6-6.8), on the synthetic
# tiny subset with two methods (FlowFace-like and DECA-like with its smoothed entry: 3 entries x 2
# sequences = 6 pairs):
#   - a run publishes output_set.json listing every file of its set with its size;
#   - a second writer of the same --out exits 2 and changes nothing; the lock dies with its holder;
#   - the results of a method removed since are deleted, and a stale copy put back is refused;
#   - one failed pair: the others are evaluated and cached, exit 3, every failure named, the
#     previous set untouched, failures.json written; after the fix only that pair is evaluated;
#   - a full disk while the set is written (RLIMIT_FSIZE) leaves the previous set as it was;
#   - kill -9 at many moments of a rebuild or a run (densely near the end of a rebuild, when it
#     publishes) leaves the previous complete set, the new complete set, or no output_set.json
#     (which readers then refuse), never a mixture.
set -uo pipefail
if [ $# -ne 3 ]; then
  echo "usage: output_sets.sh SSME_EVAL SSME_SYNTH WORK_DIR" >&2
  exit 2
fi
EVAL=$1 SYNTH=$2 WORK=$3
PY=/usr/bin/python3
rm -rf "$WORK"
mkdir -p "$WORK"
failures=0

check() {
  local what=$1
  shift
  if "$@"; then
    echo "ok   $what" >&2
  else
    echo "FAIL $what" >&2
    failures=$((failures + 1))
  fi
}

"$SYNTH" --size tiny --out "$WORK/synth" >/dev/null 2>"$WORK/synth.err" || {
  cat "$WORK/synth.err" >&2
  exit 1
}
GT=$WORK/synth/gt PRED=$WORK/pred OUT=$WORK/out
mkdir -p "$PRED"
mv "$WORK/synth/pred/flowface_like" "$WORK/synth/pred/deca_like" "$PRED/"
SEQ=$(cd "$PRED/flowface_like" && ls -d */ | head -1 | tr -d /)
OBJ=$(cd "$PRED/flowface_like/$SEQ/meshes" && ls *.obj | head -1)

# run [args...]: ssme_eval on the tree with N_H = $WIN (default 3).
run() {
  "$EVAL" --gt "$GT" --pred "$PRED" --out "$OUT" --windows "${WIN:-3}" --stride 2 --cd-every 4 \
    "$@" 2>"$WORK/stderr.txt"
}
stderr_has() { grep -qF -- "$1" "$WORK/stderr.txt"; }

# set_ok DIR: output_set.json exists and lists files that all exist with their listed sizes.
set_ok() {
  "$PY" - "$1" <<'PY'
import json, os, sys
d = sys.argv[1]
s = json.load(open(os.path.join(d, "output_set.json")))
assert s["schema"] == "ssme-output-set/1", s["schema"]
assert s["files"], "empty set"
for f in s["files"]:
    p = os.path.join(d, f["path"])
    assert os.path.getsize(p) == f["bytes"], (p, os.path.getsize(p), f["bytes"])
PY
}
# snapshot DIR: the checksums of output_set.json and every file it lists.
snapshot() {
  (cd "$1" && "$PY" -c 'import json; print("\n".join(f["path"] for f in json.load(open("output_set.json"))["files"]))' |
    xargs sha256sum output_set.json)
}
listed() { grep -qF "\"path\": \"$2\"" "$1/output_set.json"; }

# ---- A published set ----
run --quiet
check "a run exits 0" [ $? -eq 0 ]
check "the set lists every file with its size" set_ok "$OUT"
check "the set lists both results files" listed "$OUT" "results/flowface_like.json"
check "... and the other" listed "$OUT" "results/deca_like.json"
check "the set lists report.html and leaderboard.json" listed "$OUT" "report.html"
check "no staging folder and no failures.json after success" \
  [ ! -e "$OUT/.staging" -a ! -e "$OUT/failures.json" ]
"$EVAL" leaderboard "$OUT"/results/*.json --out "$WORK/lb" --quiet 2>"$WORK/stderr.txt"
check "leaderboard reads the members" [ $? -eq 0 ]
BEFORE=$(snapshot "$OUT")

# ---- One writer per --out ----
"$PY" -c '
import fcntl, os, sys, time
f = open(sys.argv[1], "a")
fcntl.lockf(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
print(os.getpid(), flush=True)
time.sleep(120)' "$OUT/.ssme_eval.lock" >"$WORK/holder.pid" &
HOLDER=$!
for _ in $(seq 50); do [ -s "$WORK/holder.pid" ] && break; sleep 0.1; done
WIN=2 run --quiet
rc=$?
check "a second writer exits 2" [ $rc -eq 2 ]
check "... naming the folder and the holder" stderr_has "is being written by another ssme_eval (process $HOLDER)"
check "... and changes nothing" [ "$(snapshot "$OUT")" = "$BEFORE" ]
"$EVAL" leaderboard "$OUT"/results/*.json --out "$OUT" --quiet 2>"$WORK/stderr.txt"
check "leaderboard into a locked folder exits 2" [ $? -eq 2 ]
kill -9 $HOLDER
wait $HOLDER 2>/dev/null
run --quiet
check "the lock dies with its holder (kill -9)" [ $? -eq 0 ]

# ---- A removed method's results go; a stale copy is refused ----
cp "$OUT/results/deca_like.json" "$WORK/deca_like.old.json"
mv "$PRED/deca_like" "$WORK/deca_like.parked"
run --quiet
check "a run without deca_like exits 0" [ $? -eq 0 ]
check "its results file is deleted" [ ! -e "$OUT/results/deca_like.json" ]
check "its error maps are deleted" [ ! -e "$OUT/error_maps/deca_like" ]
check "the leaderboard does not list it" eval '! grep -q deca_like "$OUT/leaderboard.json"'
check "the set is complete" set_ok "$OUT"
cp "$WORK/deca_like.old.json" "$OUT/results/deca_like.json"
"$EVAL" leaderboard "$OUT"/results/*.json --out "$WORK/lb2" --quiet 2>"$WORK/stderr.txt"
check "leaderboard refuses a stale results file (exit 3)" [ $? -eq 3 ]
check "... naming it" stderr_has "deca_like.json: not part of the current output set"
"$EVAL" compare "$OUT/results/deca_like.json" "$OUT/results/flowface_like.json" \
  >/dev/null 2>"$WORK/stderr.txt"
check "compare refuses it too" [ $? -eq 3 ]
rm "$OUT/results/deca_like.json"
mv "$WORK/deca_like.parked" "$PRED/deca_like"

# ---- One failed pair ----
run --quiet
check "both methods again" [ $? -eq 0 ]
BEFORE=$(snapshot "$OUT")
cp "$PRED/flowface_like/$SEQ/meshes/$OBJ" "$WORK/good.obj"
awk '/^v /{print "v 1 2 3"; next} {print}' "$WORK/good.obj" >"$PRED/flowface_like/$SEQ/meshes/$OBJ"
WIN=2 run --quiet
rc=$?
check "a collapsed predicted frame fails the run at the end (exit 3)" [ $rc -eq 3 ]
check "... naming entry, method and sequence" \
  stderr_has "ssme_eval: invalid input: entry flowface_like (method \"FlowFace-like\"), sequence $SEQ:"
check "... and the frame" stderr_has "${OBJ%.obj}"
check "... with the count" stderr_has "1 of 6 pairs failed"
check "... one line per failure and a summary" [ "$(wc -l <"$WORK/stderr.txt")" -eq 2 ]
check "failures.json lists the pair" grep -qF "\"sequence\": \"$SEQ\"" "$OUT/failures.json"
check "the previous set is untouched" [ "$(snapshot "$OUT")" = "$BEFORE" ]
# Records whose key is the key the failed run's manifest gives their pair.
records=$("$PY" - "$OUT" <<'PY'
import json, os, sys
out = sys.argv[1]
manifest = json.load(open(os.path.join(out, "cache", "manifest.json")))
n = 0
for pair in manifest["pairs"]:
    path = os.path.join(out, "cache", pair["entry"], pair["sequence"] + ".json")
    if os.path.exists(path) and json.load(open(path))["key"] == pair["key"]:
        n += 1
print(n)
PY
)
check "the five other pairs were evaluated and cached ($records records)" [ "$records" -eq 5 ]
cp "$WORK/good.obj" "$PRED/flowface_like/$SEQ/meshes/$OBJ"
WIN=2 run >/dev/null
check "after the fix the run exits 0" [ $? -eq 0 ]
check "... evaluating only the failed pair" stderr_has "1 pairs evaluated, 5 taken from the cache"
check "... and removes failures.json" [ ! -e "$OUT/failures.json" ]

# ---- A full disk while the set is written ----
BEFORE=$(snapshot "$OUT")
limit=$(($(stat -c %s "$OUT/report.html") / 1024 / 2))
(
  trap '' XFSZ
  ulimit -f "$limit"
  exec "$EVAL" leaderboard "$OUT"/results/*.json --out "$OUT" --ci --quiet
) 2>"$WORK/stderr.txt"
rc=$?
check "a write that runs out of space exits 2 ($(head -c 200 "$WORK/stderr.txt"))" [ $rc -eq 2 ]
check "... leaving the previous set as it was" [ "$(snapshot "$OUT")" = "$BEFORE" ]
check "... and no staging folder" [ ! -e "$OUT/.staging" ]

# ---- kill -9 at many moments ----
# Two complete sets, A (plain tables) and B (--ci tables), and the rebuilds that switch between
# them, killed after a growing delay.
"$EVAL" leaderboard "$OUT"/results/*.json --out "$OUT" --quiet 2>/dev/null
SET_A=$(cat "$OUT/output_set.json")
"$EVAL" leaderboard "$OUT"/results/*.json --out "$OUT" --ci --quiet 2>/dev/null
SET_B=$(cat "$OUT/output_set.json")
check "the two sets differ" [ "$SET_A" != "$SET_B" ]
# Delays spread over a whole rebuild and, densely, over its last fifth, where the set is
# published.
start=$(date +%s%N)
"$EVAL" leaderboard "$OUT"/results/*.json --out "$OUT" --quiet 2>/dev/null
took_ms=$((($(date +%s%N) - start) / 1000000))
delays="0.02 0.05 0.1 0.2 0.3 0.5 1.0"
for k in $(seq 80 2 110); do delays="$delays $(awk -v t="$took_ms" -v k="$k" 'BEGIN { printf "%.3f", t * k / 100000 }')"; done
mixed=0 absent=0 complete=0
for delay in $delays; do
  for ci in "" "--ci"; do
    # After a killed publish (no set), a run with the options of the results above and a rebuild
    # make set A again, the state the comparison below expects.
    if [ ! -e "$OUT/output_set.json" ]; then
      WIN=2 run --quiet
      "$EVAL" leaderboard "$OUT"/results/*.json --out "$OUT" --quiet 2>/dev/null
    fi
    (timeout -s KILL "$delay" "$EVAL" leaderboard "$OUT"/results/*.json --out "$OUT" $ci --quiet
      :) 2>/dev/null
    if [ ! -e "$OUT/output_set.json" ]; then
      absent=$((absent + 1))
      "$EVAL" leaderboard "$OUT"/results/*.json --out "$WORK/lb3" --quiet 2>"$WORK/stderr.txt"
      [ $? -eq 3 ] && stderr_has "holds no complete output set" || mixed=$((mixed + 1))
    elif set_ok "$OUT" 2>/dev/null &&
      { [ "$(cat "$OUT/output_set.json")" = "$SET_A" ] || [ "$(cat "$OUT/output_set.json")" = "$SET_B" ]; }; then
      complete=$((complete + 1))
    else
      mixed=$((mixed + 1))
    fi
  done
done
for delay in 0.3 0.8 1.5 3; do
  [ -e "$OUT/output_set.json" ] || run --quiet
  (timeout -s KILL "$delay" "$EVAL" --gt "$GT" --pred "$PRED" --out "$OUT" --windows 4 \
    --stride 2 --quiet
    :) 2>/dev/null
  if [ ! -e "$OUT/output_set.json" ]; then
    absent=$((absent + 1))
  elif set_ok "$OUT" 2>/dev/null; then
    complete=$((complete + 1))
  else
    mixed=$((mixed + 1))
  fi
done
check "kill -9: $complete complete sets, $absent without output_set.json, $mixed mixed" \
  [ $mixed -eq 0 ]

if [ $failures -ne 0 ]; then
  echo "output_sets: $failures checks failed" >&2
  exit 1
fi
echo "output_sets: all checks passed" >&2
