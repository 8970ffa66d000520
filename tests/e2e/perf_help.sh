#!/usr/bin/env bash
# tests/e2e/perf_help.sh BENCH_PROGRAM...: each perf program answers --help and -h with its usage
# (exit 0, "Usage:" and its options on stdout, nothing on stderr) instead of running the benchmark:
# after the description line, every line is the usage, a section title or an indented option, so
# that a line of the run's own output (figures) fails.
set -uo pipefail
failures=0
for program in "$@"; do
  name=$(basename "$program")
  for flag in --help -h; do
    out=$(timeout 60 "$program" "$flag" 2>/tmp/perf_help_err.$$)
    rc=$?
    err=$(cat /tmp/perf_help_err.$$)
    if [ $rc -ne 0 ]; then
      echo "FAIL $name $flag: exit $rc" >&2
      failures=$((failures + 1))
    elif ! grep -q "^Usage: " <<<"$out" || ! grep -q -- "-h,--help" <<<"$out"; then
      echo "FAIL $name $flag: no usage on stdout: $out" >&2
      failures=$((failures + 1))
    elif tail -n +2 <<<"$out" | grep -qvE '^(Usage: |Positionals:|Options:| |$)' || [ -n "$err" ]; then
      echo "FAIL $name $flag: it ran: $out $err" >&2
      failures=$((failures + 1))
    else
      echo "ok   $name $flag: $(head -1 <<<"$out")" >&2
    fi
  done
done
rm -f /tmp/perf_help_err.$$
[ $failures -eq 0 ]
