#!/usr/bin/env bash
# All tests on a fresh machine: installs the packages, builds, and runs every unit and integration test with
# CTest. Tests that read ../shared/data skip with a message when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" --timeout 600
