#!/usr/bin/env bash
# Renders the Rayshade reference image NAME.png of conformance scenes with
# Rayshade 4.0.6, at 8x8 samples with every pixel supersampled
# (`-S 8 -T 0 0 0`), and records Rayshade's CPU seconds in rayshade-times.txt.
#
# usage: RAYSHADE=path/to/rayshade tests/conformance/make-references.sh [SCENE.ray ...]
#   no scene: every *.ray here. STOCHRAY (default target/release/stochray of this
#   checkout) converts Rayshade's raw output to PNG.
# Rayshade runs its C preprocessor (`/usr/lib/cpp`, Debian package `cpp`) first.
# Nothing in the project needs Rayshade to build or test: only this script does.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
: "${RAYSHADE:?set RAYSHADE to a Rayshade 4.0.6 binary}"
rayshade=$(cd "$(dirname "$RAYSHADE")" && pwd)/$(basename "$RAYSHADE")
stochray=${STOCHRAY:-$root/target/release/stochray}
[ -x "$stochray" ] || { echo "make-references: build stochray first (cargo build --release) or set STOCHRAY"; exit 2; }
cd "$here"
if [ $# -eq 0 ]; then set -- *.ray; fi
times=rayshade-times.txt
touch "$times"
failed=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for scene in "$@"; do
  scene=$(basename "$scene")
  name=${scene%.ray}
  args=(-S 8 -T 0 0 0)
  # A scene may ask for its own sampling (`/* conformance: own-samples ... */`).
  head -5 "$scene" | grep -q 'conformance: own-samples' && args=()
  if ! "$rayshade" "${args[@]}" -O "$tmp/$name.raw" "$scene" >"$tmp/$name.log" 2>&1; then
    echo "make-references: rayshade failed on $scene:"; tail -5 "$tmp/$name.log"; failed=1; continue
  fi
  # Without the Utah Raster Toolkit Rayshade writes "W H\n", then RGB bytes, top row first.
  head1=$(head -1 "$tmp/$name.raw")
  { printf 'P6\n%s\n255\n' "$head1"; tail -c +$(( ${#head1} + 2 )) "$tmp/$name.raw"; } >"$tmp/$name.ppm"
  "$stochray" convert "$tmp/$name.ppm" "$name.png"
  cpu=$(sed -n 's/^Total CPU time (sec):[[:space:]]*\([0-9.]*\).*/\1/p' "$tmp/$name.log")
  grep -v "^$name " "$times" >"$tmp/times" || true
  echo "$name ${cpu:-?}" >>"$tmp/times"
  sort "$tmp/times" >"$times"
  echo "$name.png (rayshade ${cpu:-?} s CPU)"
done
exit $failed
