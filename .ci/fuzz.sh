#!/usr/bin/env bash
# .ci/fuzz.sh [SECONDS] [TARGET...]
# Builds the libFuzzer targets (CMake preset "fuzz": clang, ASan + UBSan, build/fuzz) and runs each
# for SECONDS (default: $SSME_FUZZ_TIME, else 20) on a scratch copy of its seed corpus
# tests/fuzz/corpus/<target>/ (the committed seeds are never modified). Fails (exit 1) if any
# target crashes, leaks, times out on one input or exceeds the RSS limit; the reproducer is kept in
# $SSME_FUZZ_ARTIFACTS (default build/fuzz/artifacts) and named in the output.
# Environment: SSME_FUZZ_JOBS (build parallelism, default nproc), SSME_FUZZ_PARALLEL (targets run at
# once, default nproc), SSME_FUZZ_NO_BUILD=1 to skip the build (the binaries must exist).
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_PER_TARGET=${1:-${SSME_FUZZ_TIME:-20}}
shift || true
ALL_TARGETS=(fuzz_obj fuzz_ply fuzz_krt fuzz_topology_json fuzz_dataset_json fuzz_ground_truth
  fuzz_adapters)
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=("${ALL_TARGETS[@]}")
BUILD=build/fuzz
ARTIFACTS=${SSME_FUZZ_ARTIFACTS:-$BUILD/artifacts}
JOBS=${SSME_FUZZ_JOBS:-$(nproc)}

if [ "${SSME_FUZZ_NO_BUILD:-0}" != 1 ]; then
  # clang, its libFuzzer/sanitizer runtimes (Debian 12: clang-14, libclang-rt-14-dev) and its OpenMP
  # runtime (libomp-dev: find_package(OpenMP REQUIRED) with clang).
  missing=()
  for p in clang libclang-rt-14-dev libomp-dev; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" -ne 0 ]; then
      echo "fuzz.sh: install ${missing[*]} (apt-get install -y --no-install-recommends ${missing[*]})" >&2
      exit 1
    fi
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
  cmake --preset fuzz -G Ninja >/dev/null
  cmake --build "$BUILD" -j "$JOBS" --target "${TARGETS[@]}"
fi

mkdir -p "$ARTIFACTS"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
# One target per core at a time: each libFuzzer process is single-threaded.
run_target() {
  local target=$1 bin="$BUILD/tests/fuzz/$1" seeds="tests/fuzz/corpus/$1"
  mkdir -p "$WORK/$target"
  echo "[fuzz] $target: ${SECONDS_PER_TARGET} s" >&2
  # New units go to the scratch corpus (first folder); the seeds folder is read only.
  set +e
  "$bin" -max_total_time="$SECONDS_PER_TARGET" -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
    -print_final_stats=1 -artifact_prefix="$ARTIFACTS/$target-" "$WORK/$target" "$seeds" \
    >"$WORK/$target.log" 2>&1
  echo $? >"$WORK/$target.rc"
}
for target in "${TARGETS[@]}"; do
  [ -x "$BUILD/tests/fuzz/$target" ] || { echo "fuzz.sh: $BUILD/tests/fuzz/$target was not built" >&2; exit 1; }
  [ -d "tests/fuzz/corpus/$target" ] || { echo "fuzz.sh: no seed corpus tests/fuzz/corpus/$target" >&2; exit 1; }
done
PARALLEL=${SSME_FUZZ_PARALLEL:-$(nproc)}
for target in "${TARGETS[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$PARALLEL" ]; do wait -n || true; done
  run_target "$target" &
done
wait
failed=()
summary=()
for target in "${TARGETS[@]}"; do
  log="$WORK/$target.log"
  rc=$(cat "$WORK/$target.rc" 2>/dev/null || echo 1)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  summary+=("$target execs=${execs:-?} rc=$rc")
  if [ "$rc" -ne 0 ]; then
    failed+=("$target")
    echo "[fuzz] $target FAILED (exit $rc); log tail:" >&2
    tail -40 "$log" >&2
    grep -h "Test unit written to" "$log" >&2 || true
  fi
done
echo "[fuzz] summary:" >&2
printf '  %s\n' "${summary[@]}" >&2
if [ ${#failed[@]} -ne 0 ]; then
  echo "[fuzz] crashes in: ${failed[*]} (reproducers in $ARTIFACTS)" >&2
  exit 1
fi
