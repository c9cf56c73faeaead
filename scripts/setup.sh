#!/usr/bin/env bash
# Installs every Debian 12 package tandem needs. Idempotent: does nothing when all are present; otherwise runs
# `apt-get update` once and installs the missing ones without prompts. Works as root or through sudo.
set -euo pipefail

PACKAGES=(
  cmake g++ make pkg-config git
  libeigen3-dev libfcl-dev libompl-dev libboost-filesystem-dev libcgal-dev libgmp-dev libmpfr-dev
  libassimp-dev libceres-dev libsimbody-dev liburdfdom-dev libtbb-dev libsqlite3-dev
  libocct-foundation-dev libocct-modeling-data-dev libocct-modeling-algorithms-dev libocct-ocaf-dev
  libocct-visualization-dev libocct-data-exchange-dev
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools cyclonedds-dev cyclonedds-tools
  nlohmann-json3-dev libcli11-dev libspdlog-dev libssl-dev openssl
  libgtest-dev libgmock-dev libbenchmark-dev
  # three.js, compiled into the pages of `tandem view`; the headless browser of the viewer test (tests/test_viewer)
  libjs-three chromium
  # the stage-time chart of bench/paper_tables (README "Paper comparison")
  gnuplot-nox
  # tandem::learn: PPO and TorchScript policies; the pthread OpenBLAS (the default alternatives are 3x slower)
  libtorch-dev libopenblas0-pthread
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: not root and no sudo; install as root: ${missing[*]}" >&2; exit 1; }
  SUDO="sudo"
fi
echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
