#!/usr/bin/env bash
# Runs one fuzz target for a while with sane limits and prints how many
# inputs it tried. Usage: scripts/fuzz.sh TARGET SECONDS [extra libFuzzer args]
# Needs the nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`).
# Targets: preprocess parse build_scene heightfield image_pnm image_rle
# image_png image_jpeg image_exr image_hdr mesh_ply mesh_obj. See docs/FUZZING.md.
set -euo pipefail

if [ $# -lt 2 ]; then
    echo "usage: $0 TARGET SECONDS [libFuzzer args...]" >&2
    exit 2
fi
target=$1
seconds=$2
shift 2

root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root/fuzz"
corpus="corpus/$target"
mkdir -p "$corpus" artifacts/"$target"
log=$(mktemp)
trap 'rm -f "$log"' EXIT

# -O: optimised build (with debug assertions), as the campaigns are run.
# Scene targets see text: a dictionary of the language's words helps them.
dict=()
case $target in
    preprocess | parse | build_scene) dict=(-dict="$root/fuzz/rayshade.dict") ;;
esac

status=0
nice -n 19 cargo +nightly fuzz run -O "$target" "$corpus" -- \
    -rss_limit_mb=2048 -timeout=60 -max_total_time="$seconds" -max_len=8192 \
    -print_final_stats=1 "${dict[@]}" "$@" 2>&1 | tee "$log" || status=$?

execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
echo "target $target: ${execs:-?} executions in $seconds s (exit status $status)"
exit "$status"
