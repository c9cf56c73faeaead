#!/usr/bin/env bash
# Configures and builds tandem into build/ (Release, two jobs: CI machines have two cores).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"${TANDEM_JOBS:-2}"
