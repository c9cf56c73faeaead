#!/usr/bin/env bash
# Docker does not run on the CI machines, so CI checks the docker files against the tree instead: every script the
# Dockerfile runs exists and is what CI itself runs (scripts/test.sh runs setup.sh and build.sh), and every command
# in the Dockerfile and compose.yaml is a binary and subcommand that the build produced and that accepts --help.
# Usage: docker/check.sh BIN_DIR
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$1"
fail() { echo "docker/check.sh: $*" >&2; exit 1; }

run_line=$(grep -E '^RUN ' "$root/docker/Dockerfile") || fail "Dockerfile has no RUN line"
for script in $(grep -oE 'scripts/[a-z_-]+\.sh' <<<"$run_line"); do
  [ -f "$root/$script" ] || fail "Dockerfile runs $script, which does not exist"
  grep -q "$script" "$root/scripts/test.sh" || fail "Dockerfile runs $script but CI (scripts/test.sh) does not"
done
grep -q '"tandemd", "--data-dir"' "$root/docker/Dockerfile" || fail "Dockerfile ENTRYPOINT is not tandemd --data-dir"
"$bin/tandemd" --help >/dev/null || fail "tandemd --help failed"
"$bin/tandemd" --help | grep -q -- '--data-dir' || fail "tandemd has no --data-dir option"
# Each `tandem SUB` in the compose client command must be a subcommand.
for sub in $(grep -oE 'tandem [a-z]+' "$root/docker/compose.yaml" | awk '{print $2}' | sort -u); do
  "$bin/tandem" "$sub" --help >/dev/null || fail "compose.yaml runs 'tandem $sub', which is not a tandem subcommand"
done
echo "docker files consistent with the tree"
