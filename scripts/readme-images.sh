#!/usr/bin/env bash
# Renders the README's pictures (docs/images/*.png) again with the current build,
# so they show what this version of stochray draws. Usage: scripts/readme-images.sh
# (builds the release binary first; about a minute on two cores).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
cargo build --release --quiet --bin stochray
bin=target/release/stochray
out=docs/images

# Each scene at its own settings (size, samples), default seed.
for scene in model1-spec30 model1-spec10 model2-frosted model2-frosted-heavy; do
    "$bin" render -q "examples/seed/$scene.ray" -o "$out/$scene.png"
done
"$bin" render -q examples/first.ray -o "$out/first.png"
"$bin" render -q examples/tour.ray -o "$out/tour.png"
echo "rendered: $(ls "$out"/*.png | wc -l) images in $out (stochray $(git rev-parse --short HEAD))"
