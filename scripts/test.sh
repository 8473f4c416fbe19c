#!/usr/bin/env bash
# The README's second command: install what the tests need on Debian 12, then run them all.
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
# Debian packages the external-solver tests use (LIGGGHTS backend).
PKGS="liggghts libliggghts-dev libopenmpi-dev libclang-dev clang"
missing=""
for p in $PKGS; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing
fi
cargo build --release --all-targets
cargo test --release
./target/release/grit validate dem
