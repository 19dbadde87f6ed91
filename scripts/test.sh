#!/usr/bin/env bash
# Builds (if needed) and runs the whole test suite with ctest. With PELLETCAL_SANITIZER_STEP=1
# (opt-in) it then runs the unit and cli suites and the fuzz corpus replay once more in
# an AddressSanitizer + UndefinedBehaviorSanitizer build (build-sanitize/).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"

if [ "${PELLETCAL_SANITIZER_STEP:-0}" = 1 ]; then
  cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPELLETCAL_SANITIZE=ON \
    -DPELLETCAL_BUILD_BENCHMARKS=OFF ${CMAKE_EXTRA_ARGS:-} >/dev/null
  cmake --build build-sanitize -j "$(nproc)"
  # Any report fails the test that triggered it (halt_on_error); leaks of the MPI and HDF5
  # libraries' global state are suppressed, the program's own are not.
  ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_string_checks=1" \
  LSAN_OPTIONS="suppressions=$PWD/tests/cli/lsan.supp:print_suppressions=0" \
  UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1" \
    ctest --test-dir build-sanitize --output-on-failure -j "$(nproc)" -L 'unit|cli|fuzz' -LE slow
fi
