#!/usr/bin/env bash
# The README's second command: install what the tests need on Debian 12, then run them all.
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
# Debian packages the external-solver tests use (LIGGGHTS backend).
PKGS="liggghts libliggghts-dev libopenmpi-dev openmpi-bin libclang-dev clang"
missing=""
for p in $PKGS; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing
fi
# The embedded-default build (no external solver) must stay warning-free too.
cargo build --release
# Everything, with the LIGGGHTS backend (its tests run Debian's LIGGGHTS for real) and the
# MPI sweep (its test runs mpirun -np 2 on loopback).
cargo build --release --features liggghts,mpi --all-targets
cargo test --release --features liggghts,mpi
./target/release/grit validate dem
