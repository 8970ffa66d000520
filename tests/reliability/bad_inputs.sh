#!/usr/bin/env bash
# tests/reliability/bad_inputs.sh SSME_EVAL SSME_SYNTH WORK_DIR
# Runs ssme_eval on a corpus of broken trees built here at run time from the
# synthetic "tiny" subset (GT + the perspective-adapter tracker "flowface_like"). For every case:
#   - the exit code is the documented one (docs/reliability.md): 0, or 3 for invalid input;
#   - never a crash (exit >= 128, a signal) or a hang (timeout 60 s -> exit 124);
#   - a failed run prints exactly one line on stderr (--quiet), naming the offending file, or, when
#     pairs failed during the evaluation, one line per failed pair and a summary line;
#   - a failed run writes no results/*.json and no leaderboard.json;
#   - nothing is written outside --out (the case folder holds only gt/, pred/, out/, stderr.txt).
set -uo pipefail
if [ $# -ne 3 ]; then
  echo "usage: bad_inputs.sh SSME_EVAL SSME_SYNTH WORK_DIR" >&2
  exit 2
fi
EVAL=$1 SYNTH=$2 WORK=$3
rm -rf "$WORK"
mkdir -p "$WORK"
failures=0 cases=0

timeout 600 "$SYNTH" --size tiny --out "$WORK/synth" 2>"$WORK/synth.err" || {
  cat "$WORK/synth.err" >&2
  exit 1
}
mkdir -p "$WORK/base/pred"
mv "$WORK/synth/gt" "$WORK/base/gt"
mv "$WORK/synth/pred/flowface_like" "$WORK/base/pred/flowface_like"
rm -rf "$WORK/synth"
BASE="$WORK/base"
# Names in the base tree (first in sort order).
SUBJECT=$(cd "$BASE/gt" && ls -d */ | head -1 | tr -d /)
SEGMENT=$(cd "$BASE/gt/$SUBJECT/tracked_mesh" && ls | head -1)
BIN=$(cd "$BASE/gt/$SUBJECT/tracked_mesh/$SEGMENT" && ls *.bin | head -1)
SEQ=$(cd "$BASE/pred/flowface_like" && ls -d */ | head -1 | tr -d /)
OBJ=$(cd "$BASE/pred/flowface_like/$SEQ/meshes" && ls *.obj | head -1)
FRAME=${OBJ%.obj}

# new_case NAME: a fresh copy of the base tree; sets C (case folder), G (GT), M (method folder),
# GBIN (a GT .bin frame), POBJ (a predicted .obj frame).
new_case() {
  C="$WORK/cases/$1"
  rm -rf "$C"
  mkdir -p "$C"
  cp -r "$BASE/gt" "$BASE/pred" "$C/"
  G="$C/gt" M="$C/pred/flowface_like"
  GBIN="$G/$SUBJECT/tracked_mesh/$SEGMENT/$BIN"
  POBJ="$M/$SEQ/meshes/$OBJ"
}

fail() {
  echo "FAIL [$CASE] $*" >&2
  failures=$((failures + 1))
}

# expect CODE PATTERN [ssme_eval args...]: runs ssme_eval on the current case and checks it.
# PATTERN (grep -F) must appear in the one-line message of a failed run (the offending file).
expect() {
  local code=$1 pattern=$2
  shift 2
  cases=$((cases + 1))
  local start=$SECONDS
  # Few windows, a coarse grid and CD on every 4th frame (CD_EVERY=k before the call for another
  # step): the cases test input handling, and the suite also runs under ASan in CI.
  timeout 60 "$EVAL" --quiet --gt "$G" --pred "$C/pred" --out "$C/out" --windows 3 --stride 2 \
    --cd-every "${CD_EVERY:-4}" "$@" 2>"$C/stderr.txt"
  local rc=$?
  local took=$((SECONDS - start))
  local message
  message=$(cat "$C/stderr.txt")
  if [ $rc -eq 124 ]; then
    fail "hang: no exit within 60 s"
  elif [ $rc -ge 128 ]; then
    fail "crash: exit $rc (signal $((rc - 128))): $message"
  elif [ $rc -ne "$code" ]; then
    fail "exit $rc, expected $code: $message"
  fi
  if [ $rc -ne 0 ]; then
    # One line; or, when pairs failed during evaluation (protocol 6.8), one line per failed pair
    # and the summary.
    local lines
    lines=$(wc -l <"$C/stderr.txt")
    if tail -1 "$C/stderr.txt" | grep -qE '^ssme_eval: [0-9]+ of [0-9]+ pairs failed \(listed in '; then
      [ "$(grep -c '^ssme_eval: invalid input: entry ' "$C/stderr.txt")" -eq $((lines - 1)) ] ||
        fail "expected one line per failed pair and a summary, got: $message"
      [ -s "$C/out/failures.json" ] || fail "failed pairs but no failures.json"
    else
      [ "$lines" -eq 1 ] || fail "expected a one-line message, got: $message"
    fi
    grep -qF -- "$pattern" "$C/stderr.txt" || fail "message does not name '$pattern': $message"
    if ls "$C/out/results/"*.json >/dev/null 2>&1 || [ -e "$C/out/leaderboard.json" ]; then
      fail "a failed run wrote results/*.json or leaderboard.json"
    fi
  elif ! ls "$C/out/results/"*.json >/dev/null 2>&1 || [ ! -s "$C/out/leaderboard.json" ]; then
    fail "a successful run wrote no results/*.json or leaderboard.json"
  fi
  local stray
  stray=$(cd "$C" && ls -A | grep -vxE 'gt|pred|out|stderr.txt')
  [ -z "$stray" ] || fail "files written outside --out: $stray"
  [ ! -e "$WORK/x" ] && [ ! -e "$WORK/cases/x" ] || fail "files written outside --out: x"
  printf '%-4s [%s] exit %d in %d s: %s\n' "$([ "$failures" -eq "$FAILS_BEFORE" ] && echo ok ||
    echo FAIL)" "$CASE" "$rc" "$took" "$(head -c 300 "$C/stderr.txt")" >&2
}

begin() {
  CASE=$1
  FAILS_BEFORE=$failures
  new_case "$1"
}

# One-line JSON (the generator writes indented JSON) so sed can edit values.
flatten_json() { tr -d '\n' <"$1" >"$1.tmp" && mv "$1.tmp" "$1"; }

begin valid_base
expect 0 ""

# ---- Meshes ----
begin truncated_obj
head -c $(($(stat -c %s "$POBJ") / 2)) "$BASE/pred/flowface_like/$SEQ/meshes/$OBJ" >"$POBJ"
expect 3 "$OBJ"

begin truncated_gt_bin
head -c 1000 "$BASE/gt/$SUBJECT/tracked_mesh/$SEGMENT/$BIN" >"$GBIN"
expect 3 "$BIN"

begin nan_vertex
sed -i '0,/^v /s/^v [^ ]*/v nan/' "$POBJ"
expect 3 "$OBJ"

begin nan_gt_vertex
printf '\x00\x00\xc0\x7f' | dd of="$GBIN" bs=1 seek=12 conv=notrunc status=none
expect 3 "$BIN"

begin face_index_out_of_range
echo "f 1 2 999999" >>"$POBJ"
expect 3 "$OBJ"

begin vertex_count_not_topology
echo "v 0 0 0" >>"$POBJ"
expect 3 "$OBJ"

# ---- Cameras ----
begin krt_missing_line
sed -i 3d "$G/$SUBJECT/KRT"
expect 3 "$SUBJECT/KRT"

begin camera_not_in_krt
flatten_json "$G/benchmark.json"
sed -i -E 's/"camera": *"[^"]*"/"camera": "no_such_camera"/' "$G/benchmark.json"
expect 3 "$SUBJECT/KRT"

# Every camera 1 km in front of the world origin looking the other way: the GT is behind it, no
# pixel sees it. GT not visible at all is invalid input (3), not a row of nulls.
begin camera_behind_mesh
awk 'NR % 9 == 8 { $4 = -1000000 } { print }' "$BASE/gt/$SUBJECT/KRT" >"$G/$SUBJECT/KRT"
expect 3 "benchmark.json"

begin cameras_json_missing
rm "$M/$SEQ/cameras.json"
expect 3 "cameras.json"

# Finite numbers that compose into overflowing flows or an unmeasurable GT (protocol 1.6).
begin krt_focal_1e200
awk 'NR % 9 == 2 { $1 = "1e200" } { print }' "$BASE/gt/$SUBJECT/KRT" >"$G/$SUBJECT/KRT"
expect 3 "$SUBJECT/KRT:2: camera"

begin gt_projected_far_larger_than_image
awk 'NR % 9 == 2 { $1 = 5000000 } NR % 9 == 3 { $2 = 5000000 } { print }' \
  "$BASE/gt/$SUBJECT/KRT" >"$G/$SUBJECT/KRT"
expect 3 "the camera shows the GT mesh"

begin gt_projected_sub_pixel
awk 'NR % 9 == 2 { $1 = 0.0001 } NR % 9 == 3 { $2 = 0.0001 } { print }' \
  "$BASE/gt/$SUBJECT/KRT" >"$G/$SUBJECT/KRT"
expect 3 "the camera shows the GT mesh"

begin cameras_json_focal_1e200
flatten_json "$M/$SEQ/cameras.json"
sed -i -E 's/"K": *\[ *\[ *[-0-9.eE+]+/"K": [[1e200/g' "$M/$SEQ/cameras.json"
expect 3 "cameras.json"

begin temporal_sigma_underflow
flatten_json "$M/method.json"
sed -i -E 's/"options": *\{\}/"options": {"temporal_sigma": 1e-300}/' "$M/method.json"
grep -q "temporal_sigma" "$M/method.json" || fail "could not set temporal_sigma"
expect 3 "options.temporal_sigma = 1e-300"

# ---- Frames ----
begin empty_sequence
flatten_json "$G/benchmark.json"
sed -i -E 's/"frames": *\[[^]]*\]/"frames": []/' "$G/benchmark.json"
expect 3 "benchmark.json"

begin empty_segment_folder
flatten_json "$G/benchmark.json"
sed -i -E 's/, *"frames": *\[[^]]*\]//g; s/"frames": *\[[^]]*\] *,//g' "$G/benchmark.json"
rm -f "$G/$SUBJECT/frame_list.txt" "$G/$SUBJECT/tracked_mesh/$SEGMENT/"*
expect 3 "$SEGMENT"

# ---- Units and head pose (protocol 5.3, 5.5) ----
begin units_not_mm
flatten_json "$G/benchmark.json"
sed -i -E 's/"units": *"mm"/"units": "cm"/' "$G/benchmark.json"
expect 3 'benchmark.json: units: "cm" is not accepted'

# The tiny GT is head-relative with a <frame>_transform.txt per frame, as in Multiface.
begin head_pose_file_missing
rm "${GBIN%.bin}_transform.txt"
expect 3 "have no head pose <frame>_transform.txt in $G/$SUBJECT/tracked_mesh/$SEGMENT"
grep -qF "${BIN%.bin}" "$C/stderr.txt" || fail "the message does not name frame ${BIN%.bin}"

begin head_pose_not_rotation
printf '1 0 0 0\n0 2 0 0\n0 0 1 0\n' >"${GBIN%.bin}_transform.txt"
expect 3 "${BIN%.bin}_transform.txt: R is not a rotation"

begin head_pose_opt_out
flatten_json "$G/benchmark.json"
sed -i -E 's/"units": *"mm"/"units": "mm", "options": {"apply_head_pose": false}/' "$G/benchmark.json"
rm "${GBIN%.bin}_transform.txt"
expect 0 ""
grep -q '"head_pose_applied": false' "$C/out/results/flowface_like.json" ||
  fail "results/flowface_like.json does not say the head pose was not applied"

# A GT frame without a predicted mesh: listed in the results, not an error; --strict: error.
begin gt_frame_not_in_prediction
rm "$POBJ"
expect 0 ""
grep -q "\"$FRAME\"" "$C/out/results/flowface_like.json" ||
  fail "missing frame $FRAME is not listed in results/flowface_like.json"
begin gt_frame_not_in_prediction_strict
rm "$POBJ"
expect 3 "$FRAME" --strict

# A predicted mesh for no GT frame: listed as unmatched, not an error.
begin prediction_frame_not_in_gt
cp "$POBJ" "$M/$SEQ/meshes/987654.obj"
expect 0 ""
grep -q "987654.obj" "$C/out/results/flowface_like.json" ||
  fail "unmatched 987654.obj is not listed in results/flowface_like.json"

# ---- Names ----
begin two_methods_same_name
cp -r "$M" "$C/pred/flowface_copy"
expect 3 "method.json"

begin non_utf8_method_name
sed -i -E 's/"name": *"[^"]*"/"name": "bad\xff\xfename"/' "$M/method.json"
expect 3 "method.json"

begin non_utf8_sequence_id
flatten_json "$G/benchmark.json"
sed -i -E '0,/"id": *"[^"]*"/s//"id": "seq\xc3\x28"/' "$G/benchmark.json"
expect 3 "benchmark.json"

# The folder name is the entry id in results/ and the cache: it must be UTF-8.
begin non_utf8_method_folder
mv "$M" "$C/pred/$(printf 'method\xff')"
expect 3 "the method folder name cannot be used as a file name (it is not valid UTF-8)"

# A stray prediction file with a non-UTF-8 name is unmatched (not an error) and listed in the
# results with U+FFFD replacements, which must stay valid UTF-8 JSON.
begin non_utf8_prediction_file
cp "$POBJ" "$M/$SEQ/meshes/$(printf 'x\xff\xfe').obj"
expect 0 ""
grep -q "meshes/x.*\.obj" "$C/out/results/flowface_like.json" ||
  fail "the unmatched non-UTF-8 file is not listed in results/flowface_like.json"
iconv -f UTF-8 -t UTF-8 "$C/out/results/flowface_like.json" >/dev/null 2>&1 ||
  fail "results/flowface_like.json is not valid UTF-8"

begin long_method_name
sed -i -E "s/\"name\": *\"[^\"]*\"/\"name\": \"$(printf 'n%.0s' $(seq 300))\"/" "$M/method.json"
expect 3 "method.json"

begin long_sequence_id
flatten_json "$G/benchmark.json"
sed -i -E "0,/\"id\": *\"[^\"]*\"/s//\"id\": \"$(printf 's%.0s' $(seq 300))\"/" "$G/benchmark.json"
expect 3 "benchmark.json"

# A 250-byte folder name is a valid directory name, but results/<name>.json would exceed NAME_MAX:
# refused up front like any name longer than 128 bytes.
begin long_method_folder
LONG=$(printf 'm%.0s' $(seq 250))
mv "$M" "$C/pred/$LONG"
expect 3 "the method folder name cannot be used as a file name (it is 250 bytes long"

begin dotdot_sequence_id
flatten_json "$G/benchmark.json"
sed -i -E '0,/"id": *"[^"]*"/s//"id": "..\/..\/x"/' "$G/benchmark.json"
expect 3 "benchmark.json"

begin dotdot_method_name
sed -i -E 's/"name": *"[^"]*"/"name": "..\/..\/x"/' "$M/method.json"
expect 3 "method.json"

# A method name is a display name: <script>alert(1)</script> is accepted and must come out
# escaped in the HTML report.
begin script_method_name
sed -i -E 's/"name": *"[^"]*"/"name": "<script>alert(1)<\/script>"/' "$M/method.json"
expect 0 ""
if [ -f "$C/out/report.html" ]; then
  grep -qF '<script>alert(1)' "$C/out/report.html" && fail "report.html contains the raw <script>"
  grep -qF '&lt;script&gt;alert(1)&lt;/script&gt;' "$C/out/report.html" ||
    fail "report.html does not show the escaped method name"
else
  fail "no report.html written"
fi

# Markup that is a valid name must come out escaped in the HTML report.
begin html_escaping
sed -i -E 's/"name": *"[^"]*"/"name": "<img src=x onerror=alert(1)>"/' "$M/method.json"
flatten_json "$G/benchmark.json"
sed -i -E 's/"name": *"[^"]*"/"name": "<script>alert(1)<\/script>"/' "$G/benchmark.json"
expect 0 ""
if [ -f "$C/out/report.html" ]; then
  grep -qF '<img src=x' "$C/out/report.html" && fail "report.html contains the raw <img> method name"
  grep -qF '<script>alert(1)' "$C/out/report.html" && fail "report.html contains the raw <script>"
  grep -qF '&lt;img src=x onerror=alert(1)&gt;' "$C/out/report.html" ||
    fail "report.html does not show the escaped method name"
  grep -qF '&lt;script&gt;alert(1)&lt;/script&gt;' "$C/out/report.html" ||
    fail "report.html does not show the escaped benchmark name"
else
  fail "no report.html written"
fi

# ---- File system ----
begin symlink_loop_gt_mesh
rm "$GBIN"
ln -s "$BIN" "$GBIN"
expect 3 "$BIN"

begin symlink_loop_prediction_mesh
rm "$POBJ"
ln -s "$OBJ" "$POBJ"
expect 3 "$OBJ"

begin symlink_loop_subject
mv "$G/$SUBJECT" "$G/$SUBJECT.real"
ln -s "$SUBJECT" "$G/$SUBJECT"
expect 3 "$SUBJECT"

# Prediction folders that are there but cannot be read as folders: never "every frame missing".
begin symlink_loop_sequence_folder
rm -r "$M/$SEQ"
ln -s "$SEQ" "$M/$SEQ"
expect 3 "$SEQ: a symbolic-link loop"

begin sequence_folder_is_a_file
rm -r "$M/$SEQ"
echo "not a folder" >"$M/$SEQ"
expect 3 "$SEQ: a regular file, not a folder (expected a sequence folder)"

begin symlink_loop_meshes_folder
rm -r "$M/$SEQ/meshes"
ln -s meshes "$M/$SEQ/meshes"
expect 3 "$SEQ/meshes: a symbolic-link loop"

begin meshes_folder_is_a_file
rm -r "$M/$SEQ/meshes"
echo "not a folder" >"$M/$SEQ/meshes"
expect 3 "$SEQ/meshes: a regular file, not a folder"

begin symlink_loop_method_folder
ln -s loop "$C/pred/loop"
expect 3 "pred/loop: a symbolic-link loop"

begin method_json_is_a_folder
rm "$M/method.json"
mkdir "$M/method.json"
expect 3 "flowface_like/method.json: not a regular file"

# A sequence folder named after its segment: the folder matches no GT sequence and the sequence
# has no frame; both named, with the closest GT id (protocol 5.7); --allow-missing evaluates.
begin sequence_folder_named_after_segment
SEG_OF_SEQ=$(echo "$SEQ" | awk -F-- '{print $2}')
mv "$M/$SEQ" "$M/$SEG_OF_SEQ"
expect 3 "$SEG_OF_SEQ: matches no GT sequence (closest GT id: \"$SEQ\")"
grep -qF "$SEQ: no such folder" "$C/stderr.txt" || fail "the message does not name $SEQ"
begin sequence_folder_named_after_segment_allowed
mv "$M/$SEQ" "$M/$(echo "$SEQ" | awk -F-- '{print $2}')"
expect 0 "" --allow-missing

begin sequence_without_matched_frames
for f in "$M/$SEQ/meshes/"*.obj; do mv "$f" "${f%.obj}_x.obj"; done
expect 3 "$SEQ: 0 of"

begin sparse_2g_gt_bin
rm "$GBIN"
truncate -s 2G "$GBIN"
expect 3 "$BIN"

begin sparse_2g_prediction_obj
rm "$POBJ"
truncate -s 2G "$POBJ"
expect 3 "$OBJ"

begin sparse_2g_krt
truncate -s 2G "$G/$SUBJECT/KRT"
expect 3 "KRT"

begin sparse_2g_benchmark_json
truncate -s 2G "$G/benchmark.json"
expect 3 "benchmark.json"

# ---- Time and memory bounded for any accepted input (protocol 3.6, 6.5) ----
# One predicted vertex 1e30 mm away in every frame: valid (a poor result), and each frame's CD
# costs what a clean one does, whatever the distance (the suite's 60 s timeout fails a radius
# that grows with the bounding box).
begin far_vertex_1e30
for obj in "$M"/*/meshes/*.obj; do
  sed -i '0,/^v /s/^v .*/v 1e30 -1e30 1e30/' "$obj"
done
CD_EVERY=1 expect 0 ""

# 15 MB of empty arrays as cameras.json (under its 16 MiB size limit): a parsed DOM of some 30
# bytes per byte of text would need about 450 MB; refused while it is read.
begin cameras_json_container_bomb
{
  printf '{"frames": ['
  yes '[],' | head -n 5000000 | tr -d '\n'
  printf '[]]}'
} >"$M/$SEQ/cameras.json"
expect 3 "cameras.json"

begin benchmark_json_nul
printf '\0{"bytes": "after a NUL"}' >>"$G/benchmark.json"
expect 3 "benchmark.json"

# ---- Names (protocol 5.7) ----
begin method_name_backslash
sed -i -E 's/"name": *"[^"]*"/"name": "a\\\\b"/' "$M/method.json"
grep -qF '"a\\b"' "$M/method.json" || fail "could not set the name"
expect 3 "method.json"

begin method_name_empty
sed -i -E 's/"name": *"[^"]*"/"name": ""/' "$M/method.json"
expect 3 "method.json"

begin method_name_newline
sed -i -E 's/"name": *"[^"]*"/"name": "two\\nlines\\u001b[31m"/' "$M/method.json"
expect 3 "method.json"

# ---- One bad pair does not sink the run (protocol 6.8) ----
# A collapsed predicted frame: its pair fails (CD cannot align it), the other sequence's pair is
# evaluated; one line for the failed pair naming the frame, a summary, exit 3.
begin collapsed_prediction_frame
awk '/^v /{print "v 1 2 3"; next} {print}' "$POBJ" >"$POBJ.tmp" && mv "$POBJ.tmp" "$POBJ"
CD_EVERY=1 expect 3 "sequence $SEQ: frame $FRAME"
ls "$C/out/cache/flowface_like/"*.json >/dev/null 2>&1 || fail "the other pair was not cached"

echo "bad_inputs: $cases cases, $failures failures" >&2
[ $failures -eq 0 ]
