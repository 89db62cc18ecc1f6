#!/usr/bin/env bash
# The test command: installs dependencies, builds (release preset) and runs the whole suite,
# slow statistical tests included. `WEFT_QUICK=1 bash deploy/test.sh` skips the tests labelled slow.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
cmake --preset release
cmake --build --preset release -j "$(nproc)"
if [ "${WEFT_QUICK:-0}" = "1" ]; then
  ctest --preset quick
else
  ctest --preset all
fi
