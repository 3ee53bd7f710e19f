#!/usr/bin/env bash
# The Rayshade conformance table: every scene of tests/conformance rendered by
# stochray at 8x8 samples (or at its own samples if it says `own-samples`),
# compared with Rayshade 4.0.6's committed reference image.
#
# usage: scripts/conformance.sh [SCENE-NAME-PATTERN]
#   THREADS (default 2): stochray's worker threads.
#   ADAPTIVE=1: stochray renders with -T 0 0 0, the refinement Rayshade does at
#   the -T 0 0 0 its references are made with (it leaves flat pixels at one
#   sample), so both do the same work; the images are the same to 0.02 dB.
#   RAYSHADE (optional): a Rayshade 4.0.6 binary; when set, Rayshade renders each
#   scene again here (one thread: it has no other) and its CPU time is measured
#   in the same run; else its time is the committed one in
#   tests/conformance/rayshade-times.txt.
# Prints: scene, PSNR (dB) and SSIM against Rayshade, stochray's wall and CPU
# seconds, Rayshade's CPU seconds, and the speed ratio (Rayshade CPU / stochray wall).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
dir=$root/tests/conformance
bin=${STOCHRAY:-$root/target/release/stochray}
[ -x "$bin" ] || (cd "$root" && cargo build --release -q)
threads=${THREADS:-2}
pattern=${1:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '%-28s %8s %7s %9s %9s %9s %7s\n' scene PSNR SSIM st-wall st-cpu rs-cpu speed
below=0; total=0
cd "$dir"
for scene in *.ray; do
  name=${scene%.ray}
  [ -n "$pattern" ] && [[ $name != *$pattern* ]] && continue
  args=(-S 8)
  [ "${ADAPTIVE:-0}" = 1 ] && args+=(-T 0 0 0)
  head -5 "$scene" | grep -q 'conformance: own-samples' && args=()
  floor=$(head -5 "$scene" | sed -n 's/.*conformance: min-psnr \([0-9.]*\).*/\1/p')
  floor=${floor:-35}
  t0=$(date +%s.%N)
  TIMEFORMAT='%U %S'
  cpu=$( { time "$bin" render -q "${args[@]}" --threads "$threads" -o "$tmp/$name.png" "$scene" >/dev/null 2>"$tmp/err" || echo "fail fail"; } 2>&1 | tail -1)
  t1=$(date +%s.%N)
  total=$((total + 1))
  if [ "${cpu%% *}" = fail ]; then
    printf '%-28s %8s\n' "$name" "render-failed"; below=$((below + 1)); continue
  fi
  st_cpu=$(echo "$cpu" | awk '{print $1 + $2}')
  st_wall=$(echo "$t1 - $t0" | bc -l)
  report=$("$bin" diff "$tmp/$name.png" "$name.png")
  psnr=$(echo "$report" | sed -n 's/^PSNR \([^ ]*\) dB/\1/p')
  ssim=$(echo "$report" | sed -n 's/^SSIM //p')
  if [ -n "${RAYSHADE:-}" ]; then
    rs_args=(-S 8 -T 0 0 0); [ ${#args[@]} -eq 0 ] && rs_args=()
    rs=$("$RAYSHADE" "${rs_args[@]}" -O "$tmp/$name.raw" "$scene" 2>&1 | sed -n 's/^Total CPU time (sec):[[:space:]]*\([0-9.]*\).*/\1/p')
  else
    rs=$(awk -v n="$name" '$1 == n {print $2}' rayshade-times.txt)
  fi
  speed=$(echo "$rs $st_wall" | awk '{ if ($2 > 0 && $1 != "") printf "%.1fx", $1 / $2; else print "-" }')
  mark=""
  if awk -v p="$psnr" -v f="$floor" 'BEGIN { exit !(p < f) }'; then mark=" < $floor"; below=$((below + 1)); fi
  printf '%-28s %8.2f %7s %9.2f %9.2f %9s %7s%s\n' "$name" "$psnr" "$ssim" "$st_wall" "$st_cpu" "${rs:--}" "$speed" "$mark"
done
echo "conformance: $((total - below)) of $total scenes at or above their floor"
