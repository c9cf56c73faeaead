#!/usr/bin/env bash
# Trains the shipped generalist, learn/policies/generalist/: PPO (the reference's settings, 2000 epochs as its
# generalist script, at 256 environments) on the insertion steps of the five shared Fabrica assemblies, planned here
# on the default workcell. The same command, run again, resumes from learn/policies/generalist/checkpoint.pt; extra
# arguments go to `tandem train` (for instance `--pause-after 7200 --workers 1` trains two hours of one session and
# leaves a checkpoint small enough to commit).
set -euo pipefail
cd "$(dirname "$0")/.."
assets="${TANDEM_ASSETS:-../shared/assets}/fabrica"
plans=build/generalist-plans
names=(beam plumbers_block car gamepad cooling_manifold)
folders=()
for name in "${names[@]}"; do
  if [ ! -f "$plans/$name/motion.json" ]; then
    build/bin/tandem plan "$assets/$name" --out "$plans/$name" --stages motion --seed 0
  fi
  folders+=("$plans/$name")
done
exec build/bin/tandem train "${folders[@]}" --out learn/policies/generalist --name generalist \
  --steps 16384000 --envs 256 --seed 42 --socket predecessor --checkpoint-seconds 600 "$@"
