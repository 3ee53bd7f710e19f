#!/usr/bin/env bash
# Benchmarks for BENCHMARKS.md: wall time (median of RUNS), peak RSS and rays/s
# for the seed scenes, and the peer scene side by side with Mitsuba 3 and
# POV-Ray 3.7 when they are installed (see examples/peers/README.md).
#
#   scripts/bench.sh [RUNS]        (default 3; run from the repository root)
#
# Peers: apt-get install povray libllvm19 time; pip install mitsuba
# Mitsuba's llvm variant needs LLVM 19 (with LLVM 14 or 15 its JIT stops with
# "Cannot select: fmaximum"); where Dr.Jit does not find it by itself, point
# DRJIT_LIBLLVM_PATH at the library (e.g. .../libLLVM-19.so.1).
# SKIP_POVRAY=1 skips POV-Ray (about 90 s a run).
set -euo pipefail
RUNS=${1:-3}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PEERS=${PEERS:-$ROOT/examples/peers}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
cd "$ROOT"
cargo build --release -q
BIN=$ROOT/target/release/stochray

# median of the arguments
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

# run_timed NAME CMD... : prints "NAME wall_s rss_MB" (medians over RUNS) and keeps
# the last stderr in $OUT/NAME.err
run_timed() {
  local name=$1; shift
  local walls=() rsss=()
  for _ in $(seq "$RUNS"); do
    /usr/bin/time -f '%e %M' -o "$OUT/time" "$@" >"$OUT/$name.out" 2>"$OUT/$name.err"
    read -r wall rss <"$OUT/time"
    walls+=("$wall"); rsss+=("$rss")
  done
  printf '%s %s %s\n' "$name" "$(median "${walls[@]}")" "$(( $(median "${rsss[@]}") / 1024 ))"
}

echo "# stochray $(git -C "$ROOT" rev-parse --short HEAD), $(nproc) cores, $RUNS runs each, $(date -u +%F)"
echo "| scene | wall s (median) | peak RSS MB | rays | rays/s |"
echo "|---|---|---|---|---|"
for scene in examples/seed/*.ray "$PEERS/chrome.ray"; do
  name=$(basename "$scene" .ray)
  read -r _ wall rss < <(run_timed "$name" "$BIN" render "$scene" -o "$OUT/$name.png")
  # the summary line: "... 12.3Mrays (7.1Mrays/s) -> ..."
  rays=$(grep -o '[0-9.]*[kMG]\?rays (' "$OUT/$name.err" | head -1 | sed 's/rays (//')
  rate=$(grep -o '[0-9.]*[kMG]\?rays/s' "$OUT/$name.err" | head -1 | sed 's|rays/s||')
  echo "| $name | $wall | $rss | $rays | $rate |"
  cp "$OUT/$name.png" "$ROOT/target/bench-$name.png" 2>/dev/null || true
done

echo
echo "## Side by side: chrome spheres, 512×512, 64 spp"
echo "| renderer | wall s (median) | peak RSS MB | stochray time ÷ this time |"
echo "|---|---|---|---|"
read -r _ base base_rss < <(run_timed stochray "$BIN" render "$PEERS/chrome.ray" -o "$OUT/chrome.png")
echo "| stochray | $base | $base_rss | 1.00 |"
if python3 -c 'import mitsuba' 2>/dev/null; then
  (cd "$PEERS" && read -r _ w r < <(run_timed mitsuba mitsuba -m llvm_ad_rgb -Dspp=64 -o "$OUT/chrome_mi.exr" chrome.xml) &&
    echo "| Mitsuba 3 llvm_ad_rgb direct | $w | $r | $(awk -v a="$w" -v b="$base" 'BEGIN{printf "%.2f", b/a}') |") ||
    echo "Mitsuba 3 did not render (its llvm variant needs libllvm19; see DRJIT_LIBLLVM_PATH above): $(tail -1 "$OUT/mitsuba.err" 2>/dev/null)" >&2
fi
if [ -z "${SKIP_POVRAY:-}" ] && command -v povray >/dev/null; then
  (cd "$PEERS" && read -r _ w r < <(RUNS=1 run_timed povray povray +Ichrome.pov +O"$OUT/chrome_pov.png" +FN +W512 +H512 +A0.0 +AM1 +R8 +J1.0 +WT2 -D -V File_Gamma=sRGB) &&
    echo "| POV-Ray 3.7, 2 threads | $w | $r | $(awk -v a="$w" -v b="$base" 'BEGIN{printf "%.2f", b/a}') |")
fi
