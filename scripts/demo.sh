#!/usr/bin/env bash
# The README's demo command: install dependencies, build, start the tandemd daemon on a temporary data dir, plan an
# example assembly that tandem generates itself through the daemon (client on loopback / shared memory), list the
# artifacts and stop the daemon. Also the Fabrica beam when ../shared/assets is there.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
out="${1:-demo-out}"
work="$(mktemp -d)"
# A domain of its own, so the demo never meets another tandem on this machine.
export TANDEM_DOMAIN="${TANDEM_DOMAIN:-$((100 + $$ % 100))}"
bin="${TANDEM_BIN:-build/bin}"

"$bin/tandemd" --data-dir "$work/data" > "$work/tandemd.log" 2>&1 &
daemon=$!
cleanup() {
  kill -TERM "$daemon" 2>/dev/null && wait "$daemon" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
echo "== tandemd started (pid $daemon, domain $TANDEM_DOMAIN, data dir $work/data)"

echo "== tandem example stool"
"$bin/tandem" example stool --out "$work/stool"
echo "== tandem submit --wait (progress, then the artifacts are fetched and SHA-256 checked)"
"$bin/tandem" submit "$work/stool" --seed 0 --wait --out "$out/stool"
echo "== artifacts in $out/stool"
ls -l "$out/stool"

assets="${TANDEM_ASSETS:-../shared/assets}"
if [ -d "$assets/fabrica/beam" ]; then
  echo "== tandem submit the Fabrica beam"
  "$bin/tandem" submit "$assets/fabrica/beam" --seed 0 --wait --out "$out/beam"
  ls -l "$out/beam"
fi
echo "== tandem list"
"$bin/tandem" list
