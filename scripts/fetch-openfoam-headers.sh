#!/usr/bin/env bash
# Fetch the OpenFOAM v1912 sources that match Debian 12's `openfoam`/`libopenfoam`
# (1912.200626-1+b1, a binNMU of 1912.200626-1 with no source change) and keep only the
# header/template trees the grit plugin (openfoam-ext/) compiles against, each with an
# `lnInclude` symlink farm as OpenFOAM's wmakeLnInclude makes it.
#
# Usage: scripts/fetch-openfoam-headers.sh [CACHE_DIR]
#   CACHE_DIR defaults to $GRIT_OPENFOAM_SRC, else ${XDG_CACHE_HOME:-$HOME/.cache}/grit/openfoam-1912.
#   build.rs (feature `openfoam`) looks in the same place.
# Needs: apt-get with a deb-src entry (added here when run as root), bzip2, tar.
set -euo pipefail

VERSION=1912.200626-1
ORIG=openfoam_1912.200626.orig.tar.bz2
CACHE=${1:-${GRIT_OPENFOAM_SRC:-${XDG_CACHE_HOME:-$HOME/.cache}/grit/openfoam-1912}}
STAMP="$CACHE/.grit-headers-$VERSION"

if [[ -f "$STAMP" ]]; then
    echo "OpenFOAM $VERSION headers already in $CACHE"
    exit 0
fi

# Installed libraries must be the same upstream version as the headers (no SONAME in OpenFOAM).
inst=$(dpkg-query -W -f='${Version}' libopenfoam 2>/dev/null || true)
case "$inst" in
    1912.200626-1*) ;;
    "") echo "warning: libopenfoam is not installed (apt-get install openfoam=$VERSION+b1 libopenfoam=$VERSION+b1)" >&2 ;;
    *) echo "error: libopenfoam $inst is installed; these headers are for $VERSION" >&2; exit 1 ;;
esac

command -v bzip2 >/dev/null || { echo "error: bzip2 is needed (apt-get install bzip2)" >&2; exit 1; }

# A deb-src entry mirroring the binary one (deb822 format, as Debian 12 ships it).
if ! grep -rqs '^Types:.*deb-src' /etc/apt/sources.list.d/ && ! grep -qs '^deb-src' /etc/apt/sources.list; then
    if [[ $(id -u) -ne 0 ]]; then
        echo "error: no deb-src entry in apt's sources; add one (as root) or rerun this script as root" >&2
        exit 1
    fi
    src=/etc/apt/sources.list.d/debian.sources
    [[ -f $src ]] || { echo "error: $src not found; add a deb-src line for bookworm main by hand" >&2; exit 1; }
    # First stanza (bookworm main), Types: deb -> deb-src.
    awk 'BEGIN{RS="";ORS="\n\n"} NR==1{sub(/Types: deb/,"Types: deb-src"); print}' "$src" \
        > /etc/apt/sources.list.d/grit-deb-src.sources
    apt-get update -qq
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
( cd "$work" && apt-get source --download-only -qq "openfoam=$VERSION" )
[[ -f "$work/$ORIG" ]] || { echo "error: $ORIG not downloaded" >&2; ls "$work" >&2; exit 1; }

top=$(set +o pipefail; tar -tjf "$work/$ORIG" | head -1 | cut -d/ -f1)
dirs=(src/OpenFOAM src/OSspecific/POSIX src/finiteVolume src/meshTools
      src/transportModels/incompressible src/transportModels/twoPhaseMixture
      src/transportModels/interfaceProperties
      src/transportModels/immiscibleIncompressibleTwoPhaseMixture)
mkdir -p "$CACHE"
tar -xjf "$work/$ORIG" -C "$work" "${dirs[@]/#/$top/}"
for d in "${dirs[@]}"; do
    rm -rf "${CACHE:?}/$d"
    mkdir -p "$CACHE/$(dirname "$d")"
    mv "$work/$top/$d" "$CACHE/$d"
    # wmakeLnInclude: a flat farm of every source/header below the library, pruning
    # lnInclude, Make, config and noLink.
    ln_dir="$CACHE/$d/lnInclude"
    mkdir -p "$ln_dir"
    ( cd "$CACHE/$d" && find . \( -name lnInclude -o -name Make -o -name config -o -name noLink \) -prune -o \
        -type f \( -name '*.C' -o -name '*.H' -o -name '*.c' -o -name '*.h' -o -name '*.cc' \
                   -o -name '*.hh' -o -name '*.cpp' -o -name '*.hpp' -o -name '*.type' \) -print |
      while read -r f; do ln -sf "../${f#./}" "lnInclude/$(basename "$f")"; done )
done
echo "$VERSION" > "$STAMP"
echo "OpenFOAM $VERSION headers in $CACHE"
