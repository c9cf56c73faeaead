#!/usr/bin/env bash
# The README's demo command: install dependencies, build, and run the main job end to end on an example assembly
# that tandem generates itself (and on the Fabrica beam when ../shared/assets is there).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
out="${1:-demo-out}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

echo "== tandem example stool"
build/bin/tandem example stool --out "$work/stool"
echo "== tandem plan (in-process)"
build/bin/tandem plan "$work/stool" --out "$out/stool" --seed 0
echo "== artifacts"
ls -l "$out/stool"

assets="${TANDEM_ASSETS:-../shared/assets}"
if [ -d "$assets/fabrica/beam" ]; then
  echo "== tandem plan on the Fabrica beam"
  build/bin/tandem plan "$assets/fabrica/beam" --out "$out/beam" --seed 0
  ls -l "$out/beam"
fi
