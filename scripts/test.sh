#!/usr/bin/env bash
# The README's test command: install dependencies, build, run the whole test suite with ctest.
# Tests that need ../shared/assets report SKIPPED (with the reason) when that folder is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j2 --timeout 900
