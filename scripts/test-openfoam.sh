#!/usr/bin/env bash
# The OpenFOAM backend's CI: Debian's OpenFOAM v1912, the matching headers, the plugin build
# (feature `openfoam`), the tests and the reduced VOF validation (a few minutes on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
PKGS="openfoam=1912.200626-1+b1 libopenfoam=1912.200626-1+b1 bzip2"
if ! dpkg -s openfoam libopenfoam bzip2 >/dev/null 2>&1; then
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $PKGS
fi
$SUDO bash scripts/fetch-openfoam-headers.sh "${GRIT_OPENFOAM_SRC:-${XDG_CACHE_HOME:-$HOME/.cache}/grit/openfoam-1912}"
cargo test --release --features openfoam --test openfoam_backend --test vof
cargo run --release --features openfoam --example validate_vof -- --reduced
