#!/usr/bin/env bash
# Builds (if needed) and runs the whole test suite with ctest. With PELLETCAL_SANITIZER_STEP=1
# it then runs .ci/sanitize: the unit and cli suites and the fuzz corpus replay once more in an
# AddressSanitizer + UndefinedBehaviorSanitizer build (build-sanitize/).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"

if [ "${PELLETCAL_SANITIZER_STEP:-0}" = 1 ]; then
  # The ASan + UBSan build and its tests are CI's second script, .ci/sanitize.
  .ci/sanitize
fi
