#!/usr/bin/env bash
# The README's second command: install what the tests need on Debian 12, then run them all.
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
# Debian packages the external-solver tests use: LIGGGHTS (backend.dem = "liggghts"), MPI
# (sweeps), OpenFOAM v1912 (backend.fluid = "openfoam"; pinned: OpenFOAM has no SONAME and
# the plugin is compiled against the headers of exactly this version).
OPENFOAM_VERSION=1912.200626-1+b1
PKGS="liggghts libliggghts-dev libopenmpi-dev openmpi-bin libclang-dev clang bzip2"
missing=""
for p in $PKGS; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
for p in openfoam libopenfoam; do
  v=$(dpkg-query -W -f='${Version}' "$p" 2>/dev/null || true)
  [ "$v" = "$OPENFOAM_VERSION" ] || missing="$missing $p=$OPENFOAM_VERSION"
done
# The stock tutorials (validate vof runs the damBreak one unmodified; architecture-independent,
# hence no +b1).
v=$(dpkg-query -W -f='${Version}' openfoam-examples 2>/dev/null || true)
[ "$v" = "1912.200626-1" ] || missing="$missing openfoam-examples=1912.200626-1"
if [ -n "$missing" ]; then
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing
fi
# The matching OpenFOAM headers (Debian's source package; cached, ~15 s the first time).
$SUDO bash scripts/fetch-openfoam-headers.sh "${GRIT_OPENFOAM_SRC:-${XDG_CACHE_HOME:-$HOME/.cache}/grit/openfoam-1912}"
# The embedded-default build (no external solver, no OpenFOAM) must stay warning-free too.
cargo build --release
# Everything with all backends: LIGGGHTS (its tests run Debian's LIGGGHTS for real), the MPI
# sweep (its test runs mpirun -np 2 on loopback) and OpenFOAM (build.rs compiles the plugin;
# tests/openfoam_backend.rs runs validation (a)-(d) in reduced form against Debian's interFoam
# and the native solvers).
FEATURES=liggghts,mpi,openfoam
cargo build --release --features "$FEATURES" --all-targets
# every test binary runs and every failure is listed, not only the first binary's
cargo test --release --features "$FEATURES" --no-fail-fast
./target/release/grit validate dem
./target/release/grit validate vof --reduced
# the four DEM x fluid backend pairs and LIGGGHTS on 2 ranks from one perforated sample (about 3 min)
./target/release/grit validate coupled --sample ci --out "$(mktemp -d)"
