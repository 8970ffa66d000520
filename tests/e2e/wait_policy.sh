#!/usr/bin/env bash
# ssme_eval runs OpenMP with the passive wait policy unless the user chose one
# (core/thread_policy.h). libgomp prints its effective settings with OMP_DISPLAY_ENV=verbose; the
# passive policy is GOMP_SPINCOUNT = '0' (the default spins 300000 times).
set -euo pipefail
exe=$1
# Other OpenMP runtimes (LLVM's libomp under clang) print no settings for a run with no parallel
# region, such as --help: nothing to read here (exit 77: skipped).
libs=$(ldd "$exe")  # not piped into grep -q: its early exit would fail the pipe (pipefail)
if [[ $libs != *libgomp* ]]; then
  echo "skipped: $exe does not use libgomp"
  exit 77
fi
spin() { grep -o "GOMP_SPINCOUNT = '[0-9]*'" | tail -n 1; }
unset OMP_WAIT_POLICY
got=$(OMP_DISPLAY_ENV=verbose "$exe" --help 2>&1 | spin)
[ "$got" = "GOMP_SPINCOUNT = '0'" ] || { echo "default run: expected spin count 0, got: $got"; exit 1; }
got=$(OMP_WAIT_POLICY=active OMP_DISPLAY_ENV=verbose "$exe" --help 2>&1 | spin)
[ "$got" != "GOMP_SPINCOUNT = '0'" ] || { echo "explicit ACTIVE was overridden"; exit 1; }
echo "ok: passive by default, an explicit policy is kept"
