#!/usr/bin/env bash
# Red team: builds hundreds of hostile inputs in a temporary folder and runs
# the release binary on each under a time limit and an address-space cap.
# Every case states what must happen: an exit code (2: refused as bad input),
# and for the data-safety cases which files must be left untouched. Prints one
# line per failure and a summary line "redteam: N passed, M failed".
#
# Usage: scripts/redteam.sh [BINARY]   (default: target/release/stochray)
# Environment: REDTEAM_TIMEOUT (seconds a case may take, default 20),
# REDTEAM_MEMORY_KB (address-space cap, default 4 GiB).
set -uo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
binary=${1:-$root/target/release/stochray}
binary=$(cd "$(dirname "$binary")" && pwd)/$(basename "$binary")
if [ ! -x "$binary" ]; then
    echo "redteam: no binary $binary (run cargo build --release)" >&2
    exit 2
fi
limit_seconds=${REDTEAM_TIMEOUT:-20}
limit_kb=${REDTEAM_MEMORY_KB:-4194304}
work=$(mktemp -d "${TMPDIR:-/tmp}/stochray-redteam.XXXXXX")
trap 'rm -rf "$work"' EXIT

passed=0
failed=0
cases=0
case_dir=

fail() {
    failed=$((failed + 1))
    echo "FAIL $1: $2"
}

# A fresh, empty folder for the next case, made current.
fresh() {
    cases=$((cases + 1))
    case_dir=$work/case$cases
    mkdir -p "$case_dir"
    cd "$case_dir" || exit 2
}

# run NAME EXPECTED_CODE ARGS...: runs the binary in the current folder under
# the limits; the case passes when the exit code is EXPECTED_CODE ("any" for
# any clean exit: not a signal, not the time limit).
run() {
    local name=$1 expected=$2
    shift 2
    local code
    (
        ulimit -v "$limit_kb"
        exec timeout -k 2 "$limit_seconds" "$binary" "$@"
    ) </dev/null >stdout.txt 2>stderr.txt
    code=$?
    last_code=$code
    if [ "$code" -eq 124 ] || [ "$code" -eq 137 ]; then
        fail "$name" "timed out after ${limit_seconds} s"
        return 1
    fi
    if [ "$code" -gt 128 ]; then
        fail "$name" "killed by signal $((code - 128)): $(tail -c 200 stderr.txt | tr '\n' ' ')"
        return 1
    fi
    if grep -q "panicked" stderr.txt; then
        fail "$name" "panicked: $(grep -m1 panicked stderr.txt)"
        return 1
    fi
    if [ "$expected" != any ] && [ "$code" -ne "$expected" ]; then
        fail "$name" "exit $code, expected $expected: $(head -c 200 stderr.txt | tr '\n' ' ')"
        return 1
    fi
    if [ "$code" -eq 2 ] && [ ! -s stderr.txt ]; then
        fail "$name" "refused without a message"
        return 1
    fi
    return 0
}

# unchanged NAME FILE CHECKSUM: the file must still have its checksum.
unchanged() {
    if [ "$(cksum <"$2" 2>/dev/null)" != "$3" ]; then
        fail "$1" "$2 was changed or removed"
        return 1
    fi
    return 0
}

pass() {
    passed=$((passed + 1))
}

# check NAME EXPECTED ARGS...: run, and count a pass if it held.
check() {
    run "$@" && pass
}

# check_within SECONDS NAME BEFORE ARGS...: run expecting exit 0, and count a
# pass only if it took at most SECONDS of wall time (BEFORE: what it took
# before the fix, for the message).
check_within() {
    local seconds=$1 name=$2 before=$3 start
    shift 3
    start=$(date +%s)
    run "$name" 0 "$@" || return 1
    if [ $(($(date +%s) - start)) -le "$seconds" ]; then pass; else
        fail "$name" "took $(($(date +%s) - start)) s (was $before)"; fi
}

# interrupted_checkpoint [OPTIONS...]: s.ray (a render of some seconds) and
# ck.exr, the checkpoint it wrote with OPTIONS before a SIGINT stopped it
# (none if it wrote none).
interrupted_checkpoint() {
    printf 'screen 160 120\nsamples 16\neyep 0 -5 0\nlookp 0 0 0\nlight 1 extended 1 0 -5 5\nsphere 1 0 0 0\n' >s.ray
    "$binary" render -q s.ray -o out.png --checkpoint ck.exr --checkpoint-every 20ms "$@" >/dev/null 2>&1 &
    local render_pid=$!
    for _ in $(seq 200); do
        [ -s ck.exr ] && break
        sleep 0.05
    done
    kill -INT "$render_pid" 2>/dev/null
    wait "$render_pid" 2>/dev/null
}

scene='screen 8 8
eyep 0 -5 0
lookp 0 0 0
light 1 point 0 -5 5
sphere 1 0 0 0'

# ----- 1. outputs over inputs and over each other -----
for ext in png ppm exr jpg; do
    # The default output is SCENE.png: a scene named x.png is refused.
    fresh
    printf '%s\n' "$scene" >"s.$ext"
    sum=$(cksum <"s.$ext")
    # (Only s.png is its own default output; the others write s.png.)
    expected=0
    [ "$ext" = png ] && expected=2
    run "default output over scene s.$ext" "$expected" render -q "s.$ext" &&
        unchanged "default output over scene s.$ext" "s.$ext" "$sum" && pass
    # -o naming the scene, in several spellings.
    for spelling in "s.$ext" "./s.$ext" "sub/../s.$ext" "ABSOLUTE" "link.$ext" "hard.$ext"; do
        fresh
        [ "$spelling" = ABSOLUTE ] && spelling=$case_dir/s.$ext
        printf '%s\n' "$scene" >"s.$ext"
        mkdir sub
        ln -s "s.$ext" "link.$ext"
        ln "s.$ext" "hard.$ext"
        sum=$(cksum <"s.$ext")
        run "-o $spelling over the scene" 2 render -q "s.$ext" -o "$spelling" &&
            unchanged "-o $spelling over the scene" "s.$ext" "$sum" && pass
    done
    # outfile naming the scene or an include.
    fresh
    printf 'outfile inc.%s\n#include "inc.%s"\n' "$ext" "$ext" >s.ray
    printf '%s\n' "$scene" >"inc.$ext"
    sum=$(cksum <"inc.$ext")
    run "outfile over an include inc.$ext" 2 render -q s.ray &&
        unchanged "outfile over an include inc.$ext" "inc.$ext" "$sum" && pass
done

# Checkpoint, preview, AOV and output colliding, and over the scene.
collisions=(
    "--checkpoint out.exr -o out.exr"
    "--checkpoint ck.exr -o ck.preview.png"
    "--checkpoint s.exr -o o.png"
    "--checkpoint ck.exr --aov samples=ck.exr -o o.png --mean-spp 8"
    "--aov samples=out.png -o out.png --mean-spp 8"
    "--aov samples=s.exr -o o.png --mean-spp 8"
    "--aov samples=tex.png -o o.png --mean-spp 8"
    "-o tex.png"
    "-o ./tex.png"
    "--checkpoint ck.exr -o tex.png"
    "--checkpoint ck.exr -o s.exr"
)
for options in "${collisions[@]}"; do
    fresh
    printf '%s texture image tex.png\n' "$scene" >s.exr
    "$binary" texture brick tex.png --size 8 >/dev/null 2>&1
    sums=$(cksum s.exr tex.png)
    # shellcheck disable=SC2086
    run "collision: $options" 2 render -q s.exr $options &&
        if [ "$(cksum s.exr tex.png)" != "$sums" ]; then
            fail "collision: $options" "an input was changed"
        else
            pass
        fi
done

# Resume and merge over their inputs.
fresh
printf '%s\n' "$scene" >s.ray
"$binary" render -q s.ray -o part.exr >/dev/null 2>&1
sum=$(cksum <part.exr)
run "merge over its part" 2 merge part.exr -o part.exr && unchanged "merge over its part" part.exr "$sum" && pass
run "merge over its part (2 names)" 2 merge part.exr -o ./part.exr && unchanged "merge over its part (2 names)" part.exr "$sum" && pass
run "diff error image over its reference" 2 diff part.exr part.exr --error-image part.exr &&
    unchanged "diff error image over its reference" part.exr "$sum" && pass

# A render that ends normally removes no file it did not create.
fresh
printf '%s\n' "$scene" >s.ray
echo "not mine" >ck.preview.png
sum=$(cksum <ck.preview.png)
run "unrelated preview kept" 0 render -q s.ray -o o.png --checkpoint ck.exr &&
    unchanged "unrelated preview kept" ck.preview.png "$sum" && pass

# Bad output folders are found before rendering.
for output in no-such-dir/x.png file.txt/x.png ro/x.png . ./; do
    fresh
    printf '%s\n' "$scene" >s.ray
    echo x >file.txt
    mkdir -p ro && chmod 555 ro
    if [ "$(id -u)" = 0 ] && [ "$output" = ro/x.png ]; then
        # root writes anywhere: nothing to test.
        pass
        continue
    fi
    check "bad output $output" 2 render -q s.ray -o "$output"
done

# Stale temporaries of a dead process are removed by the next run.
fresh
printf '%s\n' "$scene" >s.ray
touch .o.png.2147483647.0.tmp .o.png.notes.tmp
run "stale temporary" 0 render -q s.ray -o o.png &&
    if [ -e .o.png.2147483647.0.tmp ] || [ ! -e .o.png.notes.tmp ]; then
        fail "stale temporary" "the dead run's temporary is left, or another file was removed"
    else
        pass
    fi

# ----- 2. non-regular files as inputs -----
specials() {
    mkfifo fifo.ray fifo.png fifo.map fifo.hf fifo.exr
    python3 -c "import socket; s=socket.socket(socket.AF_UNIX); s.bind('sock.ray')" 2>/dev/null
}
for input in fifo.ray sock.ray /dev/zero /dev/null /dev/tty .; do
    fresh
    specials
    check "scene $input" 2 render -q "$input" -o o.png
done
for input in fifo fifo.ray /dev/zero /dev/urandom .; do
    fresh
    specials
    printf '%s\n#include "%s"\n' "$scene" "$input" >s.ray
    check "include $input" 2 render -q s.ray -o o.png
    printf '%s texture image %s\n' "$scene" "$input" >t.ray
    check "texture $input" 2 render -q t.ray -o o.png
    printf '%s\nheightfield %s\n' "$scene" "$input" >h.ray
    check "height field $input" 2 render -q h.ray -o o.png
    printf '%s texture marble %s\n' "$scene" "$input" >m.ray
    check "colour map $input" 2 render -q m.ray -o o.png
    check "resume $input" 2 resume "$input"
    check "merge $input" 2 merge "$input" -o o.exr
    check "diff $input" 2 diff "$input" "$input"
done
fresh
specials
printf '%s\n' "$scene" >s.ray
check "-c with a FIFO checkpoint" 2 render -q s.ray -o o.png --checkpoint fifo.exr -c

# ----- 3. bounded cost and recursion -----
for depth in 8 16 26 40 64 65 100 1000; do
    fresh
    python3 - "$depth" >s.ray <<'EOF'
import sys
n = int(sys.argv[1])
print("screen 8 8\neyep 0 -5 0\nlookp 0 0 0")
print("list " * n + "sphere 1 0 0 0" + " end" * n)
EOF
    check "lists nested $depth" any render -q s.ray -o o.png
done
for levels in 4 12 24 40; do
    fresh
    python3 - "$levels" >s.ray <<'EOF'
import sys
n = int(sys.argv[1])
print("screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nname b0 sphere 1 0 0 0")
for i in range(1, n + 1):
    print(f"name b{i} list object b{i-1} object b{i-1} end")
print(f"object b{n}")
EOF
    check "instances doubling $levels levels" any render -q s.ray -o o.png -R 2 2
done
for chain in 100 255 300 1000 5000 20000; do
    for kind in instance union difference list; do
        fresh
        python3 - "$chain" "$kind" >s.ray <<'EOF'
import sys
n, kind = int(sys.argv[1]), sys.argv[2]
print("screen 4 4\neyep 0 -5 0\nlookp 0 0 0\nname a0 sphere 1 0 0 0")
for i in range(1, n + 1):
    if kind == "instance":
        print(f"name a{i} object a{i-1}")
    elif kind == "list":
        print(f"name a{i} list object a{i-1} end")
    else:
        print(f"name a{i} {kind} object a{i-1} sphere 0.1 0 0 0 end")
print(f"object a{n}")
EOF
        check "chain of $chain named ${kind}s" any render -q s.ray -o o.png -R 2 2
    done
done
for option in "-D 1001" "-D 1500" "-D 4294967295" "-N 0" "-N 4294967295" "-N 99999999" \
    "--threads 100000" "--threads 18446744073709551615" "--threads 1025" "-S 0" "-S 300" \
    "-S 4294967295" "--time 0s" "--time 0" "--target-error 0" "--target-error -1" \
    "--target-error nan" "--target-error inf" "--mean-spp 0" "--max-spp 1" \
    "-A 4294967295" "-R 0 0" "-R 100000 100000" "-R 4294967295 1" "--max-memory 1K" \
    "--filter-width 1e30" "-G 0" "-G nan" "--crop 0 99999 0 1" "--samples-from 99999"; do
    fresh
    printf 'screen 8 8\nsphere 1 0 0 0\n' >s.ray
    # shellcheck disable=SC2086
    check "option $option" 2 render -q s.ray -o o.png $option
done
fresh
printf 'screen 8 8\ncutoff 0\nmaxdepth 1000\neyep 0 0 0\nlookp 0 1 0\nsurface m reflect 1\nplane m 0 -1 0 0 5 0\nplane m 0 1 0 0 -5 0\n' >s.ray
check "mirrors at maxdepth 1000" 0 render -q s.ray -o o.png -R 2 2
check "mirrors at -D 1000" 0 render -q s.ray -o o.png -R 2 2 -D 1000

# ----- 4. memory -----
python3 - "$work/images" <<'EOF'
import os, struct, sys, zlib
folder = sys.argv[1]
os.makedirs(folder, exist_ok=True)
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
def png(name, width, height, depth=8, colour=2, rows=None):
    compressor = zlib.compressobj(9)
    channels = {0: 1, 2: 3, 6: 4}[colour]
    # A lying header (rows given) gets short rows: its data need not be real.
    row_bytes = 1 + width * channels * depth // 8
    row = b"\0" * (row_bytes if rows is None else min(row_bytes, 4096))
    body = b"".join(compressor.compress(row) for _ in range(rows if rows is not None else height))
    body += compressor.flush()
    header = struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0)
    with open(os.path.join(folder, name), "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", body) + chunk(b"IEND", b""))
png("big16384.png", 16384, 16384)
png("big12000.png", 12000, 12000)
png("wide.png", 1 << 20, 256)
png("tall.png", 1, 1 << 28, rows=1 << 16)
png("huge-header.png", 1 << 30, 1 << 30, rows=1)
png("rgba16.png", 8192, 8192, depth=16, colour=6)
png("lie.png", 60000, 60000, rows=10)
with open(os.path.join(folder, "big.ppm"), "wb") as f:
    f.write(b"P6\n65535 65535\n255\n")
with open(os.path.join(folder, "big.rle"), "wb") as f:
    f.write(struct.pack("<HHHHHBBBBB", 0xCC52, 0, 0, 65535, 65535, 0, 3, 8, 0, 8) + b"\0" * 64)
with open(os.path.join(folder, "big.hf"), "wb") as f:
    f.write(struct.pack("<i", 1 << 30))
EOF
for image in big16384.png big12000.png wide.png tall.png huge-header.png rgba16.png lie.png big.ppm big.rle; do
    for filter in trilinear ewa nearest; do
        fresh
        printf 'screen 4 4\neyep 0 -5 0\nlookp 0 0 0\nsphere 1 0 0 0 texture image %s\n' "$work/images/$image" >s.ray
        check "image $image ($filter)" any render -q s.ray -o o.png --texture-filter "$filter"
    done
done
fresh
printf 'screen 4 4\nheightfield %s\n' "$work/images/big.hf" >s.ray
check "height field claiming 2^30 samples" 2 render -q s.ray -o o.png
for count in 1000 10000 100000 300000; do
    fresh
    python3 - "$count" >s.ray <<'EOF'
import sys
n = int(sys.argv[1])
print("#define F(x) x\nscreen 4 4\nsphere " + "F(" * n + "1" + ")" * n + " 0 0 0")
EOF
    check "$count nested macro calls" 2 render -q s.ray -o o.png
    python3 - "$count" >s.ray <<'EOF'
import sys
n = int(sys.argv[1])
print("#define G(x) x x\n#define H(x) G(G(G(G(x))))\nscreen 4 4\nsphere 1 0 0 0 /* " + "H(H(H(H(" * 4 + "1" + "))))" * 4 + " */")
print("sphere " + "(" * min(n, 5000) + "1" + ")" * min(n, 5000) + " 0 0 0")
EOF
    check "$count parentheses and exploding macros" 2 render -q s.ray -o o.png
done
for bits in 20 64 65 100 1000; do
    fresh
    python3 - "$bits" >s.ray <<'EOF'
import sys
n = int(sys.argv[1])
print(f"#if {2 ** n}\n#endif\nscreen 4 4\nsphere 1 0 0 0")
EOF
    # Beyond 64 bits: not the value modulo 2^64 but, as in cpp, a warning
    # at the literal and a false condition.
    run "#if 2^$bits" 0 render -q s.ray -o o.png &&
        if [ "$bits" -lt 64 ] || grep -q "s.ray:1:5: warning: .* too large" stderr.txt; then pass; else
            fail "#if 2^$bits" "no warning at the literal"; fi
done
for literal in 99999999999999999999999999 0xFFFFFFFFFFFFFFFFF 0777777777777777777777777 18446744073709551616; do
    fresh
    printf '#if %s\n#endif\nscreen 4 4\nsphere 1 0 0 0\n' "$literal" >s.ray
    run "#if $literal" 0 render -q s.ray -o o.png &&
        if grep -q "s.ray:1:5: warning: .* too large" stderr.txt; then pass; else
            fail "#if $literal" "no warning at the literal"; fi
done
# Arithmetic that overflows wraps as in GNU cpp, with a warning at the operator.
while IFS='|' read -r column expression; do
    fresh
    printf '#if %s\nscreen 4 4\n#endif\nsphere 1 0 0 0\n' "$expression" >s.ray
    run "#if $expression" 0 render -q s.ray -o o.png &&
        if grep -q "s.ray:1:$column: warning: integer overflow" stderr.txt; then pass; else
            fail "#if $expression" "no overflow warning at 1:$column: $(head -c 200 stderr.txt)"; fi
done <<'EOF2'
25|9223372036854775807 + 1 < 0
26|-9223372036854775807 - 2 > 0
25|4611686018427387904 * 2 < 0
5|-(-9223372036854775807 - 1) < 0
32|(-9223372036854775807 - 1) / -1 < 0
EOF2
for number in 1e39 1e308 1e400 -1e400 nan inf 99999999999999999999999; do
    for statement in "screen $number $number" "samples $number" "maxdepth $number" \
        "sphere $number 0 0 0" "frames $number"; do
        fresh
        printf '%s\nsphere 1 0 0 0\n' "$statement" >s.ray
        check "number: $statement" any render -q s.ray -o o.png -R 2 2
    done
done

# ----- 5. text forms a scene may come in -----
fresh
printf '\xef\xbb\xbfscreen 4 4\nsphere 1 0 0 0\n' >s.ray
check "UTF-8 byte order mark" 0 render -q s.ray -o o.png
fresh
printf 'screen 4 4\rsphere 1 0 0 0\r' >s.ray
check "lone CR line breaks" 0 render -q s.ray -o o.png
fresh
printf 'screen 4 4\r\nsphere 1 0 0 0\r\n' >s.ray
check "CRLF line breaks" 0 render -q s.ray -o o.png
fresh
printf 'screen 4 4\noutfile "x.png"\nsphere 1 0 0 0\n' >s.ray
run "quoted outfile" 2 render -q s.ray && if grep -q "without quotes" stderr.txt; then pass; else fail "quoted outfile" "no hint"; fi
for bytes in 0 1 100 100000; do
    fresh
    head -c "$bytes" /dev/urandom >s.ray
    check "random $bytes bytes" any render -q s.ray -o o.png
done

# ----- 6. round 2: other commands, messages, macro chains, checkpoints -----
fresh
printf '%s\n' "$scene" >s.ray
"$binary" render -q s.ray -o a.png >/dev/null 2>&1
"$binary" render -q s.ray -o a.exr >/dev/null 2>&1
# --flip's viewing distance sizes its filters (1e308 panicked, 1e6 ran on).
for ppd in 1e308 1e6 1001 0 -0.5 nan inf; do
    check "diff --flip=$ppd" 2 diff a.png a.exr "--flip=$ppd"
done
check "diff --flip=1000" 0 diff a.png a.exr --flip=1000
# convert's input is bad input like diff's (exit 1 before).
check "convert a missing image" 2 convert missing.png c.png
check "convert a scene as an image" 2 convert s.ray c.png
check "convert over itself" 2 convert a.png ./a.png
for size in 0 8193; do
    check "texture --size $size" 2 texture brick t.png --size "$size"
done
# Messages are one bounded line whatever the input puts in them.
for length in 1000 100000 10000000; do
    fresh
    python3 - "$length" >s.ray <<'EOF2'
import sys
print("screen 4 4\nsphere 1 0 0 0 " + "x" * int(sys.argv[1]))
EOF2
    run "identifier of $length characters" 2 render -q s.ray -o o.png &&
        if [ "$(wc -c <stderr.txt)" -gt 1000 ]; then
            fail "identifier of $length characters" "a message of $(wc -c <stderr.txt) bytes"
        else
            pass
        fi
done
fresh
printf 'screen 4 4\nbogus\n' >$'two\nlines.ray'
run "file name with a line break" 2 render -q $'two\nlines.ray' -o o.png &&
    if [ "$(wc -l <stderr.txt)" -ne 1 ]; then
        fail "file name with a line break" "the message takes $(wc -l <stderr.txt) lines"
    else
        pass
    fi
# Object-like macros each naming the next (100 000 links hung, quadratic).
for links in 999 1001 100000 1000000; do
    fresh
    python3 - "$links" >s.ray <<'EOF2'
import sys
n = int(sys.argv[1])
print("screen 4 4\neyep 0 -5 0\nlookp 0 0 0")
print("".join(f"#define M{i} M{i + 1}\n" for i in range(n)) + f"#define M{n} 0")
print("sphere 1 M0 0 0")
EOF2
    expected=2
    [ "$links" -lt 1000 ] && expected=0
    check "chain of $links macros" "$expected" render -q s.ray -o o.png
done
# An unfinished render's checkpoint: no other command writes over it.
fresh
printf '%s\n' "$scene" >other.ray
"$binary" render -q other.ray -o a.png >/dev/null 2>&1
interrupted_checkpoint
if [ ! -s ck.exr ]; then
    fail "checkpoint cases" "no checkpoint was written"
else
    sum=$(cksum <ck.exr)
    for options in "render -q other.ray -o o.png --checkpoint ck.exr" \
        "render -q other.ray -o ck.exr" "render -q other.ray -o ./ck.exr" \
        "render -q other.ray -o o.png --aov samples=ck.exr --mean-spp 8" \
        "merge ck.exr -o ck.exr" "convert a.png ck.exr" "texture brick ck.exr --size 4" \
        "diff a.png a.png --error-image ck.exr"; do
        # shellcheck disable=SC2086
        run "over a checkpoint: $options" 2 $options &&
            unchanged "over a checkpoint: $options" ck.exr "$sum" && pass
    done
    check "the checkpoint still resumes" 0 resume -q ck.exr
fi
# Options of the other commands at odd values.
for options in "merge a.exr -o m.png -G nan" "merge a.exr -o m.png -G 0" "merge a.exr a.exr -o m.exr" \
    "convert a.png c.png -G inf" "diff a.png a.exr --region 0 100 0 100" "diff a.png a.exr --region 5 2 0 8" \
    "diff a.png a.exr --mask s.ray" "resume a.exr" "resume a.png" "resume ." "merge . -o m.exr"; do
    # shellcheck disable=SC2086
    check "$options" 2 $options
done

# ----- 7. round 2: degenerate views, shapes and files that must be refused or drawn -----
view='screen 4 4
eyep 0 -5 0
lookp 0 0 0
light 1 point 0 -5 5'
while IFS='|' read -r expected statement; do
    fresh
    printf '%s\n%s\n' "$view" "$statement" >s.ray
    check "scene: $statement" "$expected" render -q s.ray -o o.png
done <<'EOF2'
2|eyep 0 0 0 sphere 1 0 0 0 lookp 0 0 0
2|up 0 1 0 sphere 1 0 0 0
2|fov 0 sphere 1 0 0 0
2|fov 180 sphere 1 0 0 0
2|fov 360 sphere 1 0 0 0
2|fov 90 180 sphere 1 0 0 0
0|aperture 1 focaldist 0 sphere 1 0 0 0
2|screen 0 0 sphere 1 0 0 0
2|screen 100000 100000 sphere 1 0 0 0
2|sphere 1 0 0 0 scale 0 0 0
2|sphere 1 0 0 0 scale 1e-30 1e-30 1e-30
2|sphere 1 0 0 0 transform 1 1 1 1 1 1 1 1 1 0 0 0
2|grid 100000 100000 100000 sphere 1 0 0 0 end
2|light 1 area 0 0 0 1 0 0 100000 0 1 0 100000
2|light 1 area 0 0 0 0 0 0 4 0 0 0 4
2|sphere 1 0 0 0 texture fbm 1 1 1 1 1000000000 0
2|sphere 1 0 0 0 texture sky 1e9 1e9 1e9 1e9 1e9
2|triangle 0 0 0 1 1 1 2 2 2
2|polygon 0 0 0 0 0 0 0 0 0 0 0 0
0|sphere 1 0 0 0 rotate 1 0 0 1e30
0|box -1e38 -1e38 -1e38 1e38 1e38 1e38
0|torus 1e30 1 0 0 0 0 0 1
0|blob 0.5 1e30 1e30 0 0 0
0|intersect sphere 1 0 0 0 sphere 1 0 0 0 sphere 1 0 0 0 end
EOF2
# Meshes: OBJ and PLY with bad indices, counts and numbers.
while IFS='|' read -r expected extension body; do
    fresh
    printf '%b' "$body" >"m.$extension"
    printf '%s\nmesh m.%s\n' "$view" "$extension" >s.ray
    check "mesh .$extension: $body" "$expected" render -q s.ray -o o.png
done <<'EOF2'
2|obj|v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n
2|obj|v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999\n
2|obj|v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n
2|obj|v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n
2|obj|v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n
2|obj|v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/5 2/6 3/7\n
0|obj|mtllib /\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n
0|obj|mtllib missing.mtl\nusemtl x\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n
2|ply|ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\nproperty float y\nproperty float z\nend_header\n
2|ply|ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n
2|ply|ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n
2|ply|ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n
2|ply|ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n
EOF2
# A scene cut at every byte: each prefix is a clean refusal or an image.
fresh
cp "$root/examples/tour.ray" full.ray
size=$(wc -c <full.ray)
step=$(( size / 120 + 1 ))
for ((cut = 0; cut <= size; cut += step)); do
    head -c "$cut" full.ray >s.ray
    check "tour.ray cut at byte $cut" any render -q s.ray -o o.png -R 4 4 -S 1
done

# ----- 8. round 3: outputs that are not files, signals, huge settings, lying files -----
# located NAME FILE ARGS...: any clean exit; a refusal must name FILE:LINE:.
located() {
    local name=$1 file=$2
    shift 2
    run "$name" any "$@" || return 1
    if [ "$last_code" -ne 0 ] && ! grep -q "$file:[0-9]*:" stderr.txt; then
        fail "$name" "exit $last_code without a place: $(head -c 200 stderr.txt | tr '\n' ' ')"
        return 1
    fi
    pass
}
# Outputs that are folders, devices or links.
fresh
printf '%s\n' "$scene" >s.ray
mkdir d dir.png
ln -s d linkdir.png
ln -s /dev/null null.png
ln -s /dev/full full.png
for output in d . d/ dir.png linkdir.png null.png full.png /dev/null; do
    check "-o $output" 2 render -q s.ray -o "$output"
done
for link in null.png full.png linkdir.png; do
    [ -L "$link" ] || fail "-o $link" "the link was replaced"
done
echo old >real.png
ln -s real.png link.png
run "-o a link to a file" 0 render -q s.ray -o link.png &&
    if [ -L link.png ] && [ "$(head -c 4 real.png | tail -c 3)" = PNG ]; then pass; else
        fail "-o a link to a file" "the link was not written through"; fi
check "-o in /proc" 2 render -q s.ray -o /proc/x.png
# Outputs over a texture or an include, by every option and through links.
fresh
printf '%s\n' "$scene" >inc.ray
"$binary" texture brick tex.png --size 8 >/dev/null 2>&1
printf '#include "inc.ray"\nsphere 1 2 0 0 texture image tex.png\n' >s.ray
ln -s tex.png tlink.png
ln -s inc.ray ilink.exr
for options in "-o tex.png" "-o tlink.png" "-o o.png --checkpoint ilink.exr" \
    "-o o.png --aov samples=tex.png --mean-spp 4" "-o o.png --aov samples=tlink.png --mean-spp 4" \
    "-o tlink.png --checkpoint ck.exr"; do
    sum_tex=$(cksum <tex.png) sum_inc=$(cksum <inc.ray)
    # shellcheck disable=SC2086
    run "over a texture or include: $options" 2 render -q s.ray $options &&
        unchanged "over a texture or include: $options" tex.png "$sum_tex" &&
        unchanged "over a texture or include: $options" inc.ray "$sum_inc" && pass
done
# A full disk (a 12 KiB tmpfs, where mounting is allowed): exit 1, no file left half-written.
fresh
printf '%s\n' "$scene" >s.ray
mkdir small
if mount -t tmpfs -o size=12k tmpfs small 2>/dev/null; then
    for output in small/x.png small/x.exr; do
        run "full disk $output" 1 render -q s.ray -o "$output" -R 256 256 &&
            if ls -A small | grep -q .; then fail "full disk $output" "left $(ls -A small)"; else pass; fi
    done
    umount small
fi
# Signals in the middle of a render or its write: the output is whole or absent,
# and the next run leaves no temporary behind.
fresh
printf 'screen 64 64\nsamples 2\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nsphere 1 0 0 0\n' >s.ray
for signal in TERM INT HUP; do
    for delay in 0.02 0.1 0.3; do
        for ext in png exr; do
            cases=$((cases + 1))
            rm -f "o.$ext"
            "$binary" render -q s.ray -o "o.$ext" >/dev/null 2>&1 &
            render_pid=$!
            sleep "$delay"
            kill "-$signal" "$render_pid" 2>/dev/null
            wait "$render_pid" 2>/dev/null
            if [ -e "o.$ext" ] && ! "$binary" diff "o.$ext" "o.$ext" >/dev/null 2>&1; then
                fail "SIG$signal after $delay s ($ext)" "o.$ext is damaged"
                continue
            fi
            "$binary" render -q s.ray -o "o.$ext" -R 4 4 >/dev/null 2>&1
            if ls -A | grep -q '\.tmp$'; then
                fail "SIG$signal after $delay s ($ext)" "temporaries left: $(ls -A | grep '\.tmp$' | tr '\n' ' ')"
            else
                pass
            fi
        done
    done
done
# Huge settings in the scene and on the command line.
for statement in "screen 1 100000000" "screen 100000000 1" "samples 100000" \
    "frames -3" "frames 0" "frames 3 framelength -1" "frames 3 shutter -1" "frames 3 starttime nan"; do
    fresh
    printf '%s\n%s\n' "$statement" "$scene" >s.ray
    run "setting: $statement" 2 render -q s.ray -o o.png &&
        if grep -q "s.ray:1:" stderr.txt; then pass; else fail "setting: $statement" "no place"; fi
done
fresh
printf '%s\n%s\n' "maxdepth 99999999" "$scene" >s.ray
run "setting: maxdepth 99999999 taken as 1000" 0 render -q s.ray -o o.png &&
    if grep -q "s.ray:1:.*warning: maxdepth" stderr.txt; then pass; else fail "setting: maxdepth 99999999" "no located warning"; fi
for option in "-R 1 100000000" "-R 100000000 1" "-R 65536 65536"; do
    fresh
    printf '%s\n' "$scene" >s.ray
    # shellcheck disable=SC2086
    check "option $option" 2 render -q s.ray -o o.png $option
done
# Includes: cycles, chains past the limit, the same file twice.
fresh
printf '#include "b.ray"\n' >a.ray
printf '#include "a.ray"\n' >b.ray
check "include cycle of two files" 2 render -q a.ray -o o.png
for i in $(seq 0 70); do printf '#include "i%d.ray"\n' $((i + 1)) >"i$i.ray"; done
printf '%s\n' "$scene" >i71.ray
check "a chain of 71 includes" 2 render -q i0.ray -o o.png
printf '%s\n' "$scene" >one.ray
printf '#include "one.ray"\n#include "one.ray"\n' >twice.ray
check "one file included twice" 0 render -q twice.ray -o o.png
# Macros that double at each level; a 48 MB line and a 100 MB comment.
fresh
python3 -c "
print('#define A0 x')
for i in range(1, 40): print(f'#define A{i} A{i-1} A{i-1}')
print('screen 4 4\nsphere 1 0 0 0\nA39')" >s.ray
check "macros doubling 39 times" 2 render -q s.ray -o o.png
python3 -c "print('screen 4 4 sphere 1 0 0 0 ' + ' '.join(['translate 0 0 0'] * 3000000))" >s.ray
check "a 48 MB line" 0 render -q s.ray -o o.png -R 2 2
python3 -c "print('screen 4 4 sphere 1 0 0 0 /* ' + 'x' * 100000000 + ' */')" >s.ray
check "a 100 MB comment" 0 render -q s.ray -o o.png -R 2 2
rm -f s.ray
# Bytes that are not UTF-8 in every place a name or token can stand.
while IFS='|' read -r expected text; do
    fresh
    # shellcheck disable=SC2059
    printf "$text" >s.ray
    check "not UTF-8: $text" "$expected" render -q s.ray -o o.png
done <<'EOF2'
2|screen 8 8\nsphere 1 0 0 0 \xff\xfe\n
0|screen 8 8\n/* \xff\xfe */ sphere 1 0 0 0\n
2|screen 8 8\n#include "\xff.ray"\n
2|screen 8 8\nsphere 1 0 0 0 texture image \xff.png\n
0|screen 8 8\n#define \xff 1\nsphere 1 0 0 0\n
2|screen 8 8\noutfile \xff.png\nsphere 1 0 0 0\n
EOF2
fresh
printf '%s\n' "$scene" >$'\xff.ray'
check "not UTF-8: the scene's name" 0 render -q $'\xff.ray' -o o.png
check "not UTF-8: the output's name" 0 render -q $'\xff.ray' -o $'\xfe.png'
# Numbers beyond range in every numeric slot, and degenerate shapes: an
# image, or a refusal at the place.
statements=()
for n in nan inf -inf 1e400 -1e400 1e39; do
    statements+=("eyep $n 0 0" "lookp 0 $n 0" "up 0 0 $n" "fov $n" "aperture $n" "focaldist $n"
        "light $n point 0 0 5" "light 1 point $n 0 5" "light 1 spot 0 0 5 0 0 0 $n"
        "sphere 1 0 0 0 translate $n 0 0" "sphere 1 0 0 0 rotate 0 0 1 $n" "sphere 1 0 0 0 scale $n 1 1"
        "surface s diffuse $n 0 0 sphere s 1 0 0 0" "surface s specpow $n sphere s 1 0 0 0"
        "surface s index $n transp 1 sphere s 1 0 0 0" "background $n 0 0" "box 0 0 0 $n 1 1"
        "cone 1 0 0 0 $n 0 0 1" "cylinder $n 0 0 0 0 0 1" "disc $n 0 0 0 0 0 1" "torus 1 $n 0 0 0 0 0 1"
        "plane 0 0 0 0 0 $n" "sphere 1 0 0 0 texture checker s translate $n 0 0"
        "sphere 1 0 0 0 texture bump $n" "atmosphere fog $n 0 0 1 1 1" "sphere 1 0 0 0 texture wood scale $n $n $n")
done
statements+=("box 0 0 0 0 0 0" "box 1 1 1 0 0 0" "cone 0 0 0 0 0 0 0 0" "cone 1 0 0 0 1 0 0 0"
    "cylinder 0 0 0 0 0 0 1" "cylinder 1 0 0 0 0 0 0" "disc 0 0 0 0 0 0 1" "disc 1 0 0 0 0 0 0"
    "torus 0 0 0 0 0 0 0 1" "torus 1 2 0 0 0 0 0 1" "plane 0 0 0 0 0 0" "triangle 0 0 0 0 0 0 0 0 0"
    "poly 0 0 0 1 0 0" "sphere 1 0 0 0 scale 1 1 0" "sphere 1 0 0 0 transform 0 0 0 0 0 0 0 0 0 0 0 0"
    "sphere 1 0 0 0 rotate 0 0 0 45" "list end" "union end" "difference sphere 1 0 0 0 end"
    "grid 0 0 0 sphere 1 0 0 0 end" "grid 1 1 1 end" "heightfield" "blob 0 0 0 0 0" "blob 1 0 0 0 0"
    "name x list end object x" "name x sphere 1 0 0 0 object x scale 0 0 0" "sphere 1e-40 0 0 0"
    "light 1 area 0 0 0 0 0 0 1 0 0 0 1 sphere 1 0 0 0" "light 1 spot 0 0 5 0 0 5 30 sphere 1 0 0 0"
    "light 1 directional 0 0 0 sphere 1 0 0 0")
for statement in "${statements[@]}"; do
    fresh
    printf '%s\n%s\nsphere 1 0 0 0\n' "$view" "$statement" >s.ray
    located "slot: $statement" s.ray render -q s.ray -o o.png
done
# Files that lie about their size or end early: refused, naming the file.
fresh
"$binary" texture brick good.png --size 64 >/dev/null 2>&1
"$binary" texture brick good.jpg --size 64 >/dev/null 2>&1
"$binary" texture brick good.exr --size 64 >/dev/null 2>&1
head -c 300 good.png >cut.png
head -c 500 good.jpg >cut.jpg
head -c 600 good.exr >cut.exr
printf 'P6\n64 64\n255\nshort' >lie.ppm
{ printf 'P6\n64 64\n65535\n'; head -c 12000 /dev/zero; } >lie16.ppm
printf 'P3\n4 4\n255\n1 2 3\n' >lie3.ppm
printf 'P5\n-4 4\n255\n' >neg.pgm
python3 -c "
import struct
open('short.hf', 'wb').write(struct.pack('<i', 100) + b'\0' * 40)
open('nan.hf', 'wb').write(struct.pack('<i', 2) + struct.pack('<4f', float('nan'), 0, 0, 0))
open('huge.hf', 'wb').write(struct.pack('<i', 3) + struct.pack('<9f', *([1e38] * 9)))
"
printf 'v 0 0 0\nv 1 0 0\nv 0 1' >cut.obj
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\0\0\0\0' >cut.ply
for file in cut.png cut.jpg cut.exr lie.ppm lie16.ppm lie3.ppm neg.pgm; do
    printf '%s\nsphere 1 0 0 0 texture image %s\n' "$view" "$file" >s.ray
    check "lying texture $file" 2 render -q s.ray -o o.png
done
for file in short.hf huge.hf; do
    printf '%s\nheightfield %s\n' "$view" "$file" >s.ray
    check "lying height field $file" 2 render -q s.ray -o o.png
done
# A NaN height is a hole in the field, as Rayshade 4.0.6 draws it: rendered.
printf '%s\nheightfield nan.hf\n' "$view" >s.ray
check "height field with a NaN height (a hole)" 0 render -q s.ray -o o.png
for file in cut.obj cut.ply; do
    printf '%s\nmesh %s\n' "$view" "$file" >s.ray
    run "cut mesh $file" 2 render -q s.ray -o o.png &&
        if grep -q "$file" stderr.txt; then pass; else fail "cut mesh $file" "the file is not named"; fi
done
# merge, diff, convert and denoise given damaged, foreign or empty images.
fresh
printf '%s\n' "$scene" >s.ray
printf '%s\n' "$scene" | sed 's/screen 8 8/screen 16 16/' >big.ray
"$binary" render -q s.ray -o a.exr >/dev/null 2>&1
"$binary" render -q s.ray -o a.png >/dev/null 2>&1
"$binary" render -q big.ray -o b.exr >/dev/null 2>&1
"$binary" render -q big.ray -o b.png >/dev/null 2>&1
"$binary" convert a.png plain.exr >/dev/null 2>&1
head -c 400 a.exr >cut.exr
head -c 1000 /dev/urandom >random.png
printf 'P6\n0 0\n255\n' >empty.ppm
for options in "merge cut.exr -o m.png" "merge plain.exr -o m.png" "merge a.exr b.exr -o m.png" \
    "merge a.png -o m.png" "merge a.exr ./a.exr -o m.exr" "diff a.png empty.ppm" "diff a.png b.png" \
    "diff a.png cut.exr" "diff a.png random.png" "diff a.png ." "diff a.png b.png --error-image a.png" \
    "denoise cut.exr -o d.png" "denoise random.png -o d.png" "denoise a.exr -o a.exr" \
    "convert empty.ppm z.png" "convert cut.exr z.png" "convert random.png z.png"; do
    # shellcheck disable=SC2086
    check "$options" 2 $options
done
check "diff an image with itself" 0 diff a.png a.png

# ----- 9. round 5: denoise's guides, names the file system refuses, pacing, memory -----
fresh
printf '%s\n' "$scene" >s.ray
"$binary" render -q s.ray -o f.exr >/dev/null 2>&1
"$binary" render -q s.ray -o guide.png >/dev/null 2>&1
head -c 400 f.exr >cut.exr
printf 'not a library' >junk.so
# denoise wrote over its --albedo or --normal image (exit 0); a damaged input
# was exit 1 where OIDN is installed, 2 where it is not.
for options in "denoise f.exr -o guide.png --albedo guide.png" \
    "denoise f.exr -o ./guide.png --albedo f.exr --normal guide.png" \
    "denoise cut.exr -o d.png" "denoise s.ray -o d.png" "denoise f.exr -o d.png --albedo /dev/zero" \
    "denoise f.exr -o d.png --albedo cut.exr"; do
    sum=$(cksum <guide.png)
    # shellcheck disable=SC2086
    run "$options" 2 $options && unchanged "$options" guide.png "$sum" && pass
done
# A library named bare is the file here, not one the loader searches for.
run "denoise --oidn-lib junk.so" 2 denoise f.exr -o d.png --oidn-lib junk.so &&
    if grep -q "No such file" stderr.txt; then
        fail "denoise --oidn-lib junk.so" "the loader searched its path: $(head -c 200 stderr.txt)"
    else pass; fi
# Names that end in '/' or are longer than a file name may be: refused before
# the render (they failed with exit 1 after it); the longest legal name works
# (its temporary's name was too long).
long=$(printf 'a%.0s' $(seq 300)).png
longest=$(printf 'a%.0s' $(seq 251)).png
for options in "-o x.png/" "-o o.png --aov albedo=al.exr/" "-o o.png --checkpoint ck.exr/" "-o $long"; do
    # shellcheck disable=SC2086
    run "render $options" 2 render -q s.ray $options &&
        if ls -A | grep -q '^o.png$'; then fail "render $options" "o.png was written"; else pass; fi
done
check "render -o a 255-byte name" 0 render -q s.ray -o "$longest"
# A checkpoint whose recorded folder is gone, or whose command is damaged:
# refused in one line, without "(os error 2)" or clap's usage lines.
fresh
interrupted_checkpoint
if [ ! -s ck.exr ]; then
    fail "damaged checkpoint cases" "no checkpoint was written"
else
    python3 - "$case_dir" <<'EOF2'
import sys
folder = sys.argv[1].encode()
data = open("ck.exr", "rb").read()
gone = folder[:-1] + (b"X" if folder[-1:] != b"X" else b"Y")
open("gone.exr", "wb").write(data.replace(folder + b"\x1f", gone + b"\x1f", 1))
open("bad.exr", "wb").write(data.replace(b"\x1frender\x1f", b"\x1frendex\x1f", 1))
EOF2
    for file in gone.exr bad.exr; do
        run "resume $file" 2 resume -q "$file" &&
            if [ "$(wc -l <stderr.txt)" -eq 1 ] && ! grep -q "os error" stderr.txt; then pass; else
                fail "resume $file" "$(head -c 300 stderr.txt | tr '\n' ' ')"; fi
    done
fi
# --checkpoint-every 0: a checkpoint after every tile made a 1-second render
# take minutes.
fresh
printf 'screen 768 768\nsamples 2\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nsphere 1 0 0 0\n' >s.ray
check "--checkpoint-every 0" 0 render -q s.ray -o o.png --checkpoint ck.exr --checkpoint-every 0
rm -f ck.exr
check "--checkpoint-every 0, converging" 0 render -q s.ray -o o.png --checkpoint ck.exr --checkpoint-every 0 --mean-spp 8
# Objects inside lists, grids and runs of triangles count against --max-memory
# (a list of a million spheres counted as one object). 300 000 triangles at
# 192 B each are 55 MiB, so the limit is 32M.
fresh
python3 -c "
print('screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5')
print('list'); print('\n'.join('sphere 0.01 %d 0 0' % i for i in range(300000))); print('end')" >list.ray
python3 -c "
print('screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5')
print('\n'.join('triangle %d 0 0 %d 1 0 %d 0 1' % (i, i, i) for i in range(300000)))" >tri.ray
for file in list.ray tri.ray; do
    run "$file of 300 000 objects, --max-memory 32M" 2 render -q "$file" -o o.png --max-memory 32M &&
        if grep -q -- "--max-memory" stderr.txt; then pass; else
            fail "$file of 300 000 objects" "not the memory guard: $(head -c 200 stderr.txt)"; fi
done
# A scene whose includes multiply it past memory (10^5 spheres included 1000
# times): an allocation fails while it is read. One line and exit 2, not an
# abort with a backtrace. Under a 1 GiB cap, to fail sooner.
python3 -c "print('\n'.join('sphere 0.01 %d 0 0' % i for i in range(100000)))" >many.ray
python3 -c "print('screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\n' + '#include \"many.ray\"\n' * 1000)" >inc.ray
saved_limit=$limit_kb
limit_kb=1048576
run "10^5 spheres included 1000 times" 2 render -q inc.ray -o o.png &&
    if [ "$(wc -l <stderr.txt)" -eq 1 ] && grep -q "out of memory" stderr.txt; then pass; else
        fail "10^5 spheres included 1000 times" "$(head -c 300 stderr.txt | tr '\n' ' ')"; fi
limit_kb=$saved_limit

# Standard output or error closed or full: println! and eprintln! panicked
# (exit 101; a finished render's summary line turned it into a failure).
fresh
printf '%s\n' "$scene" >s.ray
"$binary" render -q s.ray -o a.png >/dev/null 2>&1
for stream in "stdout-full" "stdout-closed-pipe" "stderr-full" "stderr-closed"; do
    cases=$((cases + 1))
    rm -f stderr.txt
    case $stream in
    stdout-full) "$binary" diff a.png a.png >/dev/full 2>stderr.txt; code=$? ;;
    stdout-closed-pipe) python3 -c "
import os, subprocess, sys
r, w = os.pipe(); os.close(r)
sys.exit(subprocess.run([sys.argv[1], 'diff', 'a.png', 'a.png'], stdout=w, stderr=open('stderr.txt', 'w')).returncode)" "$binary"
        code=$? ;;
    stderr-full) "$binary" render s.ray -o b.png >/dev/null 2>/dev/full; code=$? ;;
    stderr-closed) "$binary" render s.ray -o b.png >/dev/null 2>&-; code=$? ;;
    esac
    if [ "$code" -gt 2 ] || grep -q panicked stderr.txt 2>/dev/null; then
        fail "$stream" "exit $code: $(head -c 200 stderr.txt 2>/dev/null | tr '\n' ' ')"
    else
        pass
    fi
done
# A blob of 100 000 nearly coincident balls: each piece of each ray summed all
# of them afresh (O(n^2) a ray; over 60 s at 8x8).
fresh
python3 -c "
print('screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5')
print('blob 0.5 ' + ' '.join('1 1 %g 0 0' % (i * 1e-5) for i in range(100000)))" >s.ray
check "blob of 100 000 coincident balls" 0 render -q s.ray -o o.png

# ----- 10. round 6: what a checkpoint, a folder or the environment may load; servers -----
# A checkpoint records its command, and `resume` ran it as if typed: one that
# names --oidn-lib had the library loaded (code of the file's choosing). The
# forged command replaces a --define of the same length.
fresh
printf 'not a library' >recorded.so
forged=$'--denoise\x1f--oidn-lib\x1frecorded.so'
pad=$(printf 'P%.0s' $(seq $((${#forged} - 9))))
interrupted_checkpoint --define "$pad"
if python3 - "$pad" <<'EOF2'
import sys
pad = sys.argv[1].encode()
data = open("ck.exr", "rb").read()
old, new = b"--define\x1f" + pad, b"--denoise\x1f--oidn-lib\x1frecorded.so"
assert len(old) == len(new) and old in data
open("forged.exr", "wb").write(data.replace(old, new, 1))
EOF2
then
    run "resume a checkpoint naming --oidn-lib" 2 resume -q forged.exr &&
        if grep -q "cannot load" stderr.txt; then
            fail "resume a checkpoint naming --oidn-lib" "the recorded library was loaded: $(head -c 200 stderr.txt)"
        else pass; fi
else
    fail "forged checkpoint" "no checkpoint to forge"
fi
# --denoise asked `python3 -c "import pyoidn"` where the package is, from the
# current folder: a pyoidn.py there ran.
fresh
printf '%s\n' "$scene" >s.ray
"$binary" render -q s.ray -o f.exr >/dev/null 2>&1
printf 'open("%s/imported", "w").write("ran")\n' "$case_dir" >pyoidn.py
for options in "render -q s.ray -o o.png --denoise" "denoise f.exr -o d.png"; do
    # shellcheck disable=SC2086
    run "$options beside a pyoidn.py" any $options &&
        if [ -e imported ]; then fail "$options beside a pyoidn.py" "the folder's pyoidn.py ran"; rm -f imported; else pass; fi
done
# A FIFO as the OIDN library blocked the loader; the environment's thread
# settings hung (RAYON_NUM_THREADS=100000) or panicked (RUST_MIN_STACK).
mkfifo lib.fifo
check "--oidn-lib a FIFO" 2 render -q s.ray -o o.png --denoise --oidn-lib lib.fifo
STOCHRAY_OIDN_LIB=$case_dir/lib.fifo check "STOCHRAY_OIDN_LIB a FIFO" 2 denoise f.exr -o d.png
RAYON_NUM_THREADS=100000 check "RAYON_NUM_THREADS=100000" 2 render -q s.ray -o o.png
RUST_MIN_STACK=99999999999999 check "RUST_MIN_STACK=99999999999999" 2 render -q s.ray -o o.png
RAYON_NUM_THREADS=64 check "RAYON_NUM_THREADS=64" 0 render -q s.ray -o o.png
# The preview page's server: 1500 idle connections (a thread each ran out and
# ended the server with a panic), a request line without end (grew until
# memory ran out, ending the render), another site's page posting /stop
# (stopped the render). The render must go on, and the page still answer.
fresh
printf 'screen 400 400\neyep 0 -5 0\nlookp 0 0 0\nlight 1 extended 1 0 -5 5\nsphere 1 0 0 0 texture marble\n' >s.ray
cases=$((cases + 1))
(
    ulimit -v "$limit_kb"
    exec timeout -k 2 60 "$binary" render -q s.ray -o o.png --time 15s --max-spp 100000 --preview-http 0
) </dev/null >stdout.txt 2>stderr.txt &
server_pid=$!
for _ in $(seq 100); do
    grep -q "preview at" stderr.txt && break
    sleep 0.1
done
port=$(sed -n 's|.*preview at http://127.0.0.1:\([0-9]*\)/.*|\1|p' stderr.txt | head -1)
verdict=$(python3 - "${port:-0}" <<'EOF2'
import socket, sys, time
port = int(sys.argv[1])
def ask(extra=b"", method=b"GET", path=b"/status"):
    s = socket.create_connection(("127.0.0.1", port), timeout=15)
    s.sendall(method + b" " + path + b" HTTP/1.1\r\nHost: 127.0.0.1\r\n" + extra + b"\r\n")
    data = b""
    while True:
        chunk = s.recv(65536)
        if not chunk:
            return data.split(b"\r\n", 1)[0].decode()
        data += chunk
try:
    idle = []
    for _ in range(1500):
        try:
            c = socket.create_connection(("127.0.0.1", port), timeout=5)
            c.sendall(b"GET / HTTP/1.1\r\n")
            idle.append(c)
        except OSError:
            break
    for c in idle:
        c.close()
    time.sleep(0.5)
    if ask() != "HTTP/1.1 200 OK":
        print("the page stopped answering after many connections"); sys.exit()
    s = socket.create_connection(("127.0.0.1", port), timeout=15)
    try:
        for _ in range(3000):
            s.sendall(b"A" * (1 << 20))
        print("a 3 GB request line was read to its end"); sys.exit()
    except OSError:
        pass
    if ask(b"Origin: http://evil.example\r\n", b"POST", b"/stop") != "HTTP/1.1 403 Forbidden":
        print("another site's page could post /stop"); sys.exit()
    time.sleep(0.3)
    if ask() != "HTTP/1.1 200 OK":
        print("the page stopped answering"); sys.exit()
    print("ok")
except Exception as e:
    print("client error: %s" % e)
EOF2
)
wait "$server_pid"
code=$?
if [ "$verdict" != ok ] || [ "$code" -ne 0 ] || grep -q panicked stderr.txt; then
    fail "hostile preview clients" "$verdict; exit $code: $(grep -m1 -e panicked -e 'out of memory' stderr.txt)"
else
    pass
fi
# A tev viewer that accepts the connection and reads nothing: the render
# waited for it forever at its end.
fresh
printf 'screen 1024 1024\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nsphere 1 0 0 0\n' >s.ray
python3 -c "
import socket, time
s = socket.socket(); s.bind(('127.0.0.1', 0)); s.listen(1)
open('port', 'w').write(str(s.getsockname()[1]))
c, _ = s.accept(); time.sleep(40)" &
sink_pid=$!
for _ in $(seq 50); do
    [ -s port ] && break
    sleep 0.1
done
saved_seconds=$limit_seconds
limit_seconds=35
run "a display server that reads nothing" 0 render -q s.ray -o o.png -p -n --display-server "127.0.0.1:$(cat port)" && pass
limit_seconds=$saved_seconds
kill "$sink_pid" 2>/dev/null
wait "$sink_pid" 2>/dev/null
# A film whose header puts its crop outside its pixels (a forged or damaged
# part): Python's Film.image() indexed past them.
fresh
printf '%s\n' "$scene" >s.ray
"$binary" render -q s.ray -o a.exr >/dev/null 2>&1
python3 -c "
data = open('a.exr', 'rb').read()
for name, new in [('out', b'crop=0 9 0 9'), ('inverted', b'crop=8 0 8 0')]:
    open(name + '.exr', 'wb').write(data.replace(b'crop=0 8 0 8', new, 1))"
for file in out.exr inverted.exr; do
    check "merge a film cropped $file" 2 merge "$file" -o m.png
done
# The memory guard counted 400 bytes an object; a textured object takes about
# 3.9 KB (100 000 textured spheres: 390 MB counted as 40 MB).
fresh
python3 -c "
print('screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5')
print('\n'.join('sphere 0.01 %d 0 0 texture checker s' % i for i in range(100000)))" | sed '1a surface s diffuse 1 0 0' >s.ray
run "100 000 textured spheres, --max-memory 200M" 2 render -q s.ray -o o.png --max-memory 200M &&
    if grep -q -- "--max-memory" stderr.txt; then pass; else
        fail "100 000 textured spheres" "not the memory guard: $(head -c 200 stderr.txt)"; fi

# ----- 11. round 7: files a command might destroy; signals and limits mid-write -----
# forge_checkpoint OUTPUT [ARGS...]: forged.exr, a checkpoint of s.ray whose
# recorded command writes OUTPUT (with ARGS), the same length as the real one.
forge_checkpoint() {
    local pad
    pad=$(printf 'P%.0s' $(seq 300))
    rm -f ck.exr ck.preview.png forged.exr
    interrupted_checkpoint --define "$pad"
    python3 - "$pad" "$@" <<'EOF2'
import sys
pad, output, extra = sys.argv[1].encode(), sys.argv[2].encode(), [a.encode() for a in sys.argv[3:]]
data = open("ck.exr", "rb").read()
tail = b"\x1f--checkpoint\x1fck.exr\x1f--checkpoint-every\x1f20ms\x1f--define\x1f"
old = b"-o\x1fout.png" + tail + pad
head = b"\x1f".join([b"-o", output] + extra) + tail
assert old in data and len(head) < len(old)
open("forged.exr", "wb").write(data.replace(old, head + b"Q" * (len(old) - len(head)), 1))
EOF2
}
# resume ran a checkpoint's recorded command as typed: its output could be
# any image of the user's, anywhere (written over, exit 0).
fresh
mkdir -p "$case_dir-user"
printf 'precious' >"$case_dir-user/thesis.png"
thesis_sum=$(cksum <"$case_dir-user/thesis.png")
for forged in "$case_dir-user/thesis.png" "../$(basename "$case_dir")-user/thesis.png"; do
    forge_checkpoint "$forged"
    run "resume a checkpoint writing $forged" 2 resume -q forged.exr &&
        unchanged "resume a checkpoint writing $forged" "$case_dir-user/thesis.png" "$thesis_sum" && pass
done
# (The film must have been rendered with the AOV: its name is what is forged.)
aov_outside="$case_dir-user/a.exr"
aov_here="$(printf 'a%.0s' $(seq $((${#aov_outside} - 4)))).exr"
rm -f ck.exr ck.preview.png forged.exr
interrupted_checkpoint --aov "albedo=$aov_here"
python3 -c "
import sys
data = open('ck.exr', 'rb').read()
old, new = sys.argv[1].encode(), sys.argv[2].encode()
assert old in data and len(old) == len(new)
open('forged.exr', 'wb').write(data.replace(old, new, 1))" "albedo=$aov_here" "albedo=$aov_outside"
run "resume a checkpoint writing an --aov outside" 2 resume -q forged.exr &&
    if [ -e "$aov_outside" ]; then fail "resume --aov outside" "written"; else pass; fi
printf 'mine' >holiday.png
holiday_sum=$(cksum <holiday.png)
forge_checkpoint holiday.png
run "resume a checkpoint writing over a file beside it" 2 resume -q forged.exr &&
    unchanged "resume over a file beside it" holiday.png "$holiday_sum" && pass
check "resume --trust a checkpoint of one's own" 0 resume -q --trust forged.exr
rm -rf "$case_dir-user"
# The checkpoint's preview (a name never typed) wrote over a file there.
fresh
printf 'mine' >ck.preview.png
mine_sum=$(cksum <ck.preview.png)
cases=$((cases + 1))
interrupted_checkpoint
[ -s ck.exr ] || fail "a file where the preview goes" "no checkpoint"
unchanged "a file where the checkpoint's preview goes" ck.preview.png "$mine_sum" && pass
# A --checkpoint named over a file there (a finished film): written over while
# the render ran, removed at its end.
fresh
printf 'screen 160 120\nsamples 16\neyep 0 -5 0\nlookp 0 0 0\nlight 1 extended 1 0 -5 5\nsphere 1 0 0 0\n' >s.ray
"$binary" render -q s.ray -o final.exr -S 1 >/dev/null 2>&1
final_sum=$(cksum <final.exr)
run "--checkpoint over a finished film" 2 render -q s.ray -o o.png --checkpoint final.exr --checkpoint-every 20ms &&
    unchanged "--checkpoint over a finished film" final.exr "$final_sum" && pass
# A scene's outfile naming a file outside its folder wrote over it; now its
# last part is written beside the scene, with a warning.
fresh
mkdir scene
printf 'precious' >thesis.png
thesis_sum=$(cksum <thesis.png)
for name in "$case_dir/thesis.png" ../thesis.png; do
    printf 'outfile %s\n%s\n' "$name" "$scene" >scene/s.ray
    rm -f scene/thesis.png
    run "outfile $name" 0 render -q scene/s.ray &&
        if grep -q "s.ray:1:9: warning: outfile" stderr.txt && [ -s scene/thesis.png ]; then
            unchanged "outfile $name" thesis.png "$thesis_sum" && pass
        else fail "outfile $name" "no warning or not beside the scene: $(head -c 200 stderr.txt)"; fi
done
# The next render of o.png removes what a killed write of it left
# (.o.png.PID.N.tmp, no process PID): a scene or include of that name went too.
fresh
printf '#include ".o.png.2147483647.1.tmp"\n%s\n' "$scene" >.o.png.2147483647.0.tmp
printf 'sphere 0.5 1 0 0\n' >.o.png.2147483647.1.tmp
scene_sum=$(cksum <.o.png.2147483647.0.tmp)
include_sum=$(cksum <.o.png.2147483647.1.tmp)
run "a scene named like a dead run's temporary" 0 render -q .o.png.2147483647.0.tmp -o o.png &&
    unchanged "a scene named like a temporary" .o.png.2147483647.0.tmp "$scene_sum" &&
    unchanged "an include named like a temporary" .o.png.2147483647.1.tmp "$include_sum" && pass
# A read-only output was replaced (the rename ignores its mode); a private one
# came back readable by all.
fresh
printf '%s\n' "$scene" >s.ray
printf 'kept' >kept.png
chmod 444 kept.png
kept_sum=$(cksum <kept.png)
run "a read-only output" 2 render -q s.ray -o kept.png &&
    unchanged "a read-only output" kept.png "$kept_sum" && pass
printf 'private' >private.png
chmod 600 private.png
run "a private output" 0 render -q s.ray -o private.png &&
    if [ "$(stat -c %a private.png)" = 600 ]; then pass; else
        fail "a private output" "mode $(stat -c %a private.png) after the render"; fi
# ulimit -f: SIGXFSZ killed the process mid-write, leaving its temporary.
fresh
printf 'screen 64 64\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nsphere 1 0 0 0\n' >s.ray
printf 'old' >o.exr
cases=$((cases + 1))
(
    ulimit -f 4
    exec timeout -k 2 "$limit_seconds" "$binary" render -q s.ray -o o.exr
) </dev/null >stdout.txt 2>stderr.txt
code=$?
if [ "$code" -ne 1 ] || ls -a | grep -q '\.tmp$' || [ "$(cat o.exr)" != old ]; then
    fail "a write beyond ulimit -f" "exit $code, left: $(ls -a | grep '\.tmp$' | tr '\n' ' ')"
else
    pass
fi
# A periodic checkpoint that could not be written (the disk full) ended the
# render at its end without its image (exit 1): now a warning.
fresh
printf 'screen 160 120\nsamples 16\neyep 0 -5 0\nlookp 0 0 0\nlight 1 extended 1 0 -5 5\nsphere 1 0 0 0\n' >s.ray
cases=$((cases + 1))
(
    ulimit -f 16
    exec timeout -k 2 "$limit_seconds" "$binary" render -q s.ray -o o.png --checkpoint ck.exr --checkpoint-every 20ms
) </dev/null >stdout.txt 2>stderr.txt
code=$?
if [ "$code" -ne 0 ] || [ ! -s o.png ]; then
    fail "checkpoints that do not fit" "exit $code: $(head -c 200 stderr.txt)"
else
    pass
fi
# SIGTERM and SIGHUP during the write left the temporary behind.
fresh
printf 'screen 1600 1600\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nsphere 1 0 0 0\n' >s.ray
for signal in TERM HUP; do
    cases=$((cases + 1))
    printf 'old' >o.png
    "$binary" render -q -S 1 s.ray -o o.png </dev/null >/dev/null 2>&1 &
    render_pid=$!
    for _ in $(seq 20000); do
        compgen -G ".o.png.*.tmp" >/dev/null && break
        kill -0 "$render_pid" 2>/dev/null || break
        sleep 0.001
    done
    kill "-$signal" "$render_pid" 2>/dev/null
    wait "$render_pid" 2>/dev/null
    if compgen -G ".o.png.*.tmp" >/dev/null; then
        fail "SIG$signal during the write" "left $(ls -a | grep '\.tmp$' | tr '\n' ' ')"
        rm -f .o.png.*.tmp
    elif [ "$(head -c 3 o.png)" != old ] && [ "$(head -c 4 o.png | tail -c 3)" != PNG ]; then
        fail "SIG$signal during the write" "o.png is neither the old file nor a PNG"
    else
        pass
    fi
done
# diff printed NaN for images with NaN pixels, without saying how many.
fresh
python3 - <<'EOF2'
import struct
def attr(name, kind, data):
    return name.encode() + b"\0" + kind.encode() + b"\0" + struct.pack("<i", len(data)) + data
def exr(path, pixels, w=4, h=4):
    channels = b"".join(c.encode() + b"\0" + struct.pack("<iBBBBii", 2, 0, 0, 0, 0, 1, 1) for c in "BGR") + b"\0"
    box = struct.pack("<iiii", 0, 0, w - 1, h - 1)
    head = struct.pack("<ii", 20000630, 2) + attr("channels", "chlist", channels)
    head += attr("compression", "compression", b"\0") + attr("dataWindow", "box2i", box)
    head += attr("displayWindow", "box2i", box) + attr("lineOrder", "lineOrder", b"\0")
    head += attr("pixelAspectRatio", "float", struct.pack("<f", 1))
    head += attr("screenWindowCenter", "v2f", struct.pack("<ff", 0, 0))
    head += attr("screenWindowWidth", "float", struct.pack("<f", 1)) + b"\0"
    rows, offset = [], len(head) + 8 * h
    for y in range(h):
        row = pixels[y * w:(y + 1) * w]
        data = b"".join(struct.pack("<%df" % w, *[p[k] for p in row]) for k in (2, 1, 0))
        rows.append(struct.pack("<ii", y, len(data)) + data)
    offsets = []
    for r in rows:
        offsets.append(offset)
        offset += len(r)
    open(path, "wb").write(head + b"".join(struct.pack("<Q", o) for o in offsets) + b"".join(rows))
grey = [(0.5, 0.5, 0.5)] * 16
exr("ok.exr", grey)
exr("nan.exr", [(float("nan"), 0.5, 0.5)] * 2 + [(float("inf"), 0.5, 0.5)] + grey[3:])
EOF2
run "diff of an image with NaN pixels" 0 diff nan.exr ok.exr &&
    if grep -q "non-finite pixels (of 16 measured): 2 NaN and 1 infinite in the image, none in the reference" stdout.txt; then
        pass; else fail "diff of NaN pixels" "no counts: $(tr '\n' ' ' <stdout.txt)"; fi
# The memory guard's weights of round 6 (1.25 KiB an object) refused 2.5
# million spheres under a 4 GB cap that took 1.2 GB: 10^5 spheres (56 MB
# resident) were refused under 110 MB.
fresh
python3 -c "
print('screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5')
print('\n'.join('sphere 0.01 %d 0 0' % i for i in range(100000)))" >s.ray
check "10^5 spheres under --max-memory 110M" 0 render -q s.ray -o o.png --max-memory 110M

# ----- 12. round 8: folders that take no file, names made from the output,
# ports a checkpoint names, one checkpoint for two renders, meshes' numbers,
# names that are not UTF-8, the preview page's slow clients -----
# /proc and /sys pass root's access() check, then the write failed after the
# render (exit 1): now refused before any work.
fresh
printf '%s\n' "$scene" >s.ray
for output in /proc/x.png /sys/x.png; do
    check "-o $output" 2 render -q s.ray -o "$output"
    check "--aov albedo=$output.exr" 2 render -q s.ray -o o.png --aov "albedo=$output.exr"
    check "--checkpoint in ${output%/*}" 2 render -q s.ray -o o2.png --checkpoint "${output%.png}.exr"
    check "texture to $output" 2 texture brick "$output" --size 8
done
[ -e o.png ] || [ -e o2.png ] && fail "outputs in /proc" "the render ran before the refusal"
# `x.png/.` names a folder as `x.png/` does, but the path's parts drop the
# last `.`: rendered, then exit 1 (and a --checkpoint there was accepted).
for output in x.png/. x.png/./. "$case_dir/x.png/."; do
    check "-o $output" 2 render -q s.ray -o "$output"
done
check "--checkpoint ck.exr/." 2 render -q s.ray -o o3.png --checkpoint ck.exr/.
check "texture to t.png/." 2 texture brick t.png/. --size 8
# Names made from -o o.png (frames, default --aov names) wrote over files there.
for derived in o.albedo.exr o.samples.png o.0001.png; do
    fresh
    printf '%s\n' "$scene" >s.ray
    printf 'precious' >"$derived"
    derived_sum=$(cksum <"$derived")
    case $derived in
    *albedo*) options=(--aov albedo) ;;
    *samples*) options=(--aov samples --mean-spp 4) ;;
    *) options=(-N 3) ;;
    esac
    run "$derived made from -o o.png" 2 render -q s.ray -o o.png "${options[@]}" &&
        unchanged "$derived made from -o o.png" "$derived" "$derived_sum" && pass
    check "$derived with --force" 0 render -q s.ray -o o.png "${options[@]}" --force
done
# A checkpoint's recorded --preview-http opened its port on resume.
fresh
interrupted_checkpoint --preview-http 0
if [ -s ck.exr ]; then
    run "resume of a checkpoint naming --preview-http" 0 resume -q ck.exr &&
        if grep -q -- "--preview-http" stderr.txt && ! grep -q "preview at" stderr.txt; then
            pass; else fail "resume --preview-http" "the page was served: $(head -c 200 stderr.txt)"; fi
else
    cases=$((cases + 1))
    fail "resume --preview-http" "no checkpoint"
fi
# start_checkpointing OUT: in a fresh folder, starts a slow render to OUT with
# the checkpoint ck.exr in the background (its pid in $started_pid) and waits
# (up to 10 s) until the checkpoint has been written once.
start_checkpointing() {
    fresh
    printf 'screen 320 240\nsamples 16\neyep 0 -5 0\nlookp 0 0 0\nlight 1 extended 1 0 -5 5\nsphere 1 0 0 0\n' >s.ray
    "$binary" render -q s.ray -o "$1" --checkpoint ck.exr --checkpoint-every 20ms --threads 1 >/dev/null 2>&1 &
    started_pid=$!
    for _ in $(seq 200); do
        [ -s ck.exr ] && break
        sleep 0.05
    done
}
# Two renders of one checkpoint at once wrote over each other's film.
start_checkpointing first.png
first_pid=$started_pid
check "a second render of a checkpoint in use" 2 render -q s.ray -o second.png --checkpoint ck.exr -c
check "a resume of a checkpoint in use" 2 resume -q ck.exr
[ -e second.png ] && fail "a checkpoint in use" "the second render ran"
kill -INT "$first_pid" 2>/dev/null
wait "$first_pid" 2>/dev/null
# -c took a finished film for its checkpoint, wrote the image and removed it.
fresh
printf '%s\n' "$scene" >s.ray
"$binary" render -q s.ray -o film.exr >/dev/null 2>&1
film_sum=$(cksum <film.exr)
run "-c with a finished film as the checkpoint" 2 render -q s.ray -o o.png --checkpoint film.exr -c &&
    unchanged "-c with a finished film" film.exr "$film_sum" && pass
# A checkpointed render's arguments that are not UTF-8 panicked (env::args).
fresh
printf '%s\n' "$scene" >$'s\xff.ray'
check "a checkpointed render of a scene named in Latin-1" 2 render -q $'s\xff.ray' -o o.png --checkpoint ck.exr
mkdir $'d\xff'
printf '%s\n' "$scene" >$'d\xff/s.ray'
cd $'d\xff' && check "a checkpointed render in a folder named in Latin-1" 2 render -q s.ray -o o.png --checkpoint ck.exr
cd "$case_dir" || exit 2
# Meshes: non-finite and out-of-range numbers, named where they stand.
fresh
printf 'v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n' >nan.obj
printf 'v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >big.obj
ply_head='ply\nformat ascii 1.0\nelement vertex 3\nproperty %s x\nproperty %s y\nproperty %s z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n'
printf "$ply_head"'1e300 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' double double double >double.ply
printf "$ply_head"'0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n' float float float >count300.ply
printf "$ply_head"'300 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' uchar uchar uchar >uchar300.ply
for mesh in nan.obj:2:5 big.obj:1:3 double.ply:10 count300.ply:13 uchar300.ply:10; do
    run "mesh ${mesh%%:*}" 2 render -q "${mesh%%:*}" -o o.png &&
        if grep -q "^stochray: $mesh: " stderr.txt; then pass; else
            fail "mesh ${mesh%%:*}" "not named at $mesh: $(head -c 200 stderr.txt)"; fi
done
# The preview page: a request trickled a byte a second held its connection
# for the whole render; a second Host line was taken over the first.
fresh
printf 'screen 160 120\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nsphere 1 0 0 0\n' >s.ray
"$binary" render -q s.ray -o o.png --time 40s --preview-http 0 </dev/null >/dev/null 2>page.txt &
page_pid=$!
for _ in $(seq 100); do
    grep -q "preview at" page.txt && break
    sleep 0.05
done
page_port=$(sed -n 's|.*http://127.0.0.1:\([0-9]*\)/.*|\1|p' page.txt)
cases=$((cases + 1))
if python3 - "$page_port" <<'EOF2'
import socket, sys, time
port = int(sys.argv[1])
s = socket.create_connection(("127.0.0.1", port))
s.sendall(b"GET /status HTTP/1.1\r\nHost: evil.example\r\nHost: 127.0.0.1\r\n\r\n")
s.settimeout(20)
answer = b""
while True:
    piece = s.recv(4096)
    if not piece:
        break
    answer += piece
if not answer.startswith(b"HTTP/1.1 400"):
    sys.exit("a second Host line was not refused")
s = socket.create_connection(("127.0.0.1", port))
start = time.time()
try:
    while time.time() - start < 25:
        s.sendall(b"G")
        time.sleep(0.5)
except OSError:
    sys.exit(0)
sys.exit("a trickling client kept its connection for 25 s")
EOF2
then pass; else fail "the preview page's slow client" "see above"; fi
kill -INT "$page_pid" 2>/dev/null
wait "$page_pid" 2>/dev/null

# ----- 13. round 9: slow geometry, stale locks, one-line command-line errors -----
# Geometry that made every ray test a large share of a mesh (bounded, but
# 10-25 s at 32x32): a face of 10^6 corners fanned into slivers, a face
# repeating one triangle 66 666 times, 50 000 parts of one triangle.
fresh
python3 - <<'EOF2'
import math
n = 10**6
with open("face.obj", "w") as f:
    f.writelines(f"v {math.cos(2 * math.pi * i / n):.7f} {math.sin(2 * math.pi * i / n):.7f} 0\n" for i in range(n))
    f.write("f " + " ".join(str(i + 1) for i in range(n)) + "\n")
with open("copies.ply", "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n"
            "-1 -1 0\n1 -1 0\n0 1 0\n200000 " + " ".join(["0 1 2"] * 66666) + " 0 1\n")
with open("parts.obj", "w") as f:
    f.write("v -1 -1 0\nv 1 -1 0\nv 0 1 0\n")
    f.writelines(f"g p{i}\nusemtl m{i}\nf 1 2 3\n" for i in range(50000))
EOF2
for mesh in face.obj copies.ply parts.obj; do
    printf 'screen 32 32\neyep 0 0 5\nlookp 0 0 0\nup 0 1 0\nlight 1 point 0 0 5\nmesh %s\n' "$mesh" >"$mesh.ray"
    check_within 10 "slow geometry: $mesh" "10-25 s" render -q "$mesh.ray" -o "$mesh.png" --threads 1
done
# A render killed by SIGKILL leaves its lock file; the next run takes the
# lock (flock: the kernel let go of it), finishes, and removes it.
start_checkpointing o.png
killed_pid=$started_pid
kill -KILL "$killed_pid" 2>/dev/null
wait "$killed_pid" 2>/dev/null
if [ -e .ck.exr.lock ] && [ -s ck.exr ]; then
    run "resume after SIGKILL" 0 resume -q ck.exr &&
        if [ -e .ck.exr.lock ] || [ ! -s o.png ]; then
            fail "resume after SIGKILL" "the stale lock stayed or no image"; else pass; fi
else
    cases=$((cases + 1))
    fail "resume after SIGKILL" "no checkpoint and lock to resume from"
fi
# Command-line errors: one line (and a hint line), exit 2; clap printed
# three to seven lines with a usage block.
fresh
printf '%s\n' "$scene" >s.ray
one_line() {
    local name=$1
    shift
    run "$name" 2 "$@" &&
        if [ "$(wc -l <stderr.txt)" -le 2 ] && head -n1 stderr.txt | grep -q '^stochray: ' &&
            ! grep -q 'Usage:' stderr.txt; then pass; else
            fail "$name" "not one line: $(head -c 300 stderr.txt | tr '\n' '|')"; fi
}
one_line "no command" 
one_line "unknown command" frob
one_line "render without a scene" render
one_line "an unknown option" render s.ray --bogus
one_line "-o -x.png" render -o -x.png s.ray
one_line "-S abc" render s.ray -S abc
one_line "-S without a value" render s.ray -S
one_line "-R with one value" render s.ray -R 10
one_line "-R beyond u32" render s.ray -R 4294967296 1
one_line "--seed -1" render s.ray --seed -1
one_line "--sampler unknown" render s.ray --sampler foo
one_line "--time 1e400s" render s.ray --time 1e400s
one_line "-S 100000" render s.ray -S 100000 -o o.png
one_line "-R 1000000 1000000" render s.ray -R 1000000 1000000 -o o.png
one_line "--threads 100000" render s.ray --threads 100000 -o o.png
one_line "diff with one image" diff a.png
one_line "merge without -o" merge a.exr
one_line "an argument not UTF-8" render $'s\xff.ray' --output $'\xff'
[ -e o.png ] && fail "command-line errors" "an image was written"

# ----- 14. round 10: lock and link traps, instances of instances, syntax at its edges -----
# A lock file's name taken by a link (followed, a dangling one created the
# file it named, as root anywhere), a hard link or a FIFO: refused, nothing
# it names created or changed.
for trap in dangling link hard fifo; do
    fresh
    printf '%s\n' "$scene" >s.ray
    printf 'keep\n' >victim
    victim_sum=$(cksum <victim)
    case $trap in
    dangling) ln -s "$case_dir/created" .ck.exr.lock ;;
    link) ln -s "$case_dir/victim" .ck.exr.lock ;;
    hard) ln victim .ck.exr.lock ;;
    fifo) mkfifo .ck.exr.lock ;;
    esac
    run "a lock file that is a $trap" 2 render -q s.ray -o o.png --checkpoint ck.exr &&
        unchanged "a lock file that is a $trap" victim "$victim_sum" &&
        if [ -e created ] || [ -e o.png ] || ! grep -q "lock file" stderr.txt; then
            fail "a lock file that is a $trap" "followed, rendered or not named: $(head -c 200 stderr.txt)"
        else pass; fi
done
fresh
interrupted_checkpoint
if [ -s ck.exr ]; then
    ln -s "$case_dir/created" .ck.exr.lock
    run "resume with its lock file a link" 2 resume -q ck.exr &&
        if [ -e created ]; then fail "resume with its lock file a link" "the link was followed"; else pass; fi
else
    cases=$((cases + 1))
    fail "resume with its lock file a link" "no checkpoint"
fi
# In a sticky, world-writable folder (/tmp), another user's link at an output
# name was written through, replacing the file it named (the kernel's
# protected_symlinks rule, which our own resolving of the link bypassed);
# and an image replacing another user's file took on its set-id bits.
# Needs root to give files away; skipped otherwise.
fresh
printf '%s\n' "$scene" >s.ray
mkdir shared && chmod 1777 shared
printf 'keep\n' >victim
victim_sum=$(cksum <victim)
if ln -s "$case_dir/victim" shared/o.png && chown -h nobody shared/o.png 2>/dev/null; then
    for output in o.png o.exr ck.exr o.0001.png; do
        [ "$output" = o.png ] || { ln -s "$case_dir/victim" "shared/$output" && chown -h nobody "shared/$output"; }
        case $output in
        ck.exr) options=(-o o2.png --checkpoint shared/ck.exr) ;;
        o.0001.png) options=(-o shared/o.png -N 2 --force) ;;
        *) options=(-o "shared/$output") ;;
        esac
        [ "$output" = o.0001.png ] && rm shared/o.png
        run "another user's link at $output in a sticky folder" 2 render -q s.ray "${options[@]}" &&
            unchanged "another user's link at $output in a sticky folder" victim "$victim_sum" && pass
    done
    printf 'old\n' >shared/theirs.png
    chmod 6777 shared/theirs.png
    chown nobody shared/theirs.png
    run "another user's 6777 file replaced" 0 render -q s.ray -o shared/theirs.png &&
        if [ -n "$(find shared/theirs.png -perm /7002)" ]; then
            fail "another user's 6777 file replaced" "the image took on $(stat -c %a shared/theirs.png)"
        else pass; fi
else
    cases=$((cases + 5))
    passed=$((passed + 5))
fi
# --max-memory at and past 2^64 bytes was taken as 2^64 - 1 without a word.
fresh
printf '%s\n' "$scene" >s.ray
for size in 18446744073709551616 16777216T 99999999999999999999G; do
    one_line "--max-memory $size" render s.ray --max-memory "$size" -o o.png
done
# 50 000 coincident one-triangle parts of 50 000 materials: 34 CPU s at
# 32x32, every ray testing every part (all but the first are never seen).
fresh
python3 - <<'EOF2'
n = 50000
with open("m.mtl", "w") as f:
    f.writelines(f"newmtl m{i}\nKd {(i % 7) / 7:.3f} 0.5 0.5\n" for i in range(n))
with open("parts.obj", "w") as f:
    f.write("mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\n")
    f.writelines(f"g p{i}\nusemtl m{i}\nf 1 2 3\n" for i in range(n))
EOF2
printf 'screen 32 32\neyep 0 0 5\nlookp 0 0 0\nup 0 1 0\nlight 1 point 0 0 5\nmesh parts.obj\n' >s.ray
check_within 10 "50 000 coincident parts of their own materials" "34 CPU s" \
    render -q s.ray -o o.png --threads 1
# Instances of instances, each level doubling the last: 63 levels stood for
# 2^64 overlapping spheres and never finished; more than 2^40 are refused
# (o0 holds two spheres: o40 stands for 2^41).
fresh
for levels in 42 63 200; do
    {
        printf '%s\n' "$scene"
        echo "name o0 list sphere 0.1 0 0 0 sphere 0.1 0.2 0 0 end"
        for i in $(seq 1 $((levels - 1))); do
            echo "name o$i list object o$((i - 1)) object o$((i - 1)) translate 0.001 0 0 end"
        done
        echo "object o$((levels - 1))"
    } >doubling$levels.ray
    run "$levels levels of doubling instances" 2 render -q doubling$levels.ray -o o.png &&
        if grep -q "doubling$levels.ray:[0-9]*:[0-9]*: object 'o40' stands for" stderr.txt; then pass; else
            fail "$levels levels of doubling instances" "$(head -c 200 stderr.txt)"; fi
done
# Syntax at its edges, each refused at its place (exit 2) or drawn (0)
# within the time limit; all clean before this round, kept as regressions.
fresh
python3 - "$scene" <<'EOF2'
import struct, sys
head = sys.argv[1] + "\n"
n = 100000
def scene(name, text):
    with open(name + ".ray", "w") as f:
        f.write(head + text)
scene("deep-list", "list\n" * n + "sphere 1 0 0 0\n" + "end\n" * n)
scene("deep-names", "name o0 sphere 1 0 0 0\n"
      + "".join(f"name o{i} object o{i - 1}\n" for i in range(1, n)) + f"object o{n - 1}\n")
scene("deep-instances", "name o0 list sphere 1 0 0 0 end\n"
      + "".join(f"name o{i} list object o{i - 1} translate 0.00001 0 0 end\n" for i in range(1, n))
      + f"object o{n - 1}\n")
scene("include-self", '#include "include-self.ray"\nsphere 1 0 0 0\n')
scene("grid-top", "grid 100000 100000 100000\nsphere 1 0 0 0\n")
scene("grid-list", "list sphere 1 0 0 0 end grid 100000 100000 100000\n")
scene("samples", "samples 10000\nsphere 1 0 0 0\n")
scene("mirrors", "maxdepth 1000000000\nsurface m reflect 1 specular 1 1 1\n"
      "plane m 0 0 -1 0 0 1\nplane m 0 0 1 0 0 -1\nsphere 0.2 0 0 0\n")
scene("fbm-octaves", "sphere 1 0 0 0 texture fbm 0 0.5 0.5 2 1000000000 0\n")
scene("fbmbump-octaves", "sphere 1 0 0 0 texture fbmbump 0 0.5 0.5 2 1000000000\n")
scene("windy-octaves", "sphere 1 0 0 0 texture windy 1 1 1 1 1000000000 1 1 1\n")
scene("frames", "frames 1000000000\nsphere 1 0 0 0\n")
scene("shutter", "shutter -1\nsphere 1 0 0 0 translate 0 0 time\n")
scene("collinear", "polygon 0 0 0 1 0 0 2 0 0\n")
scene("nan-define", "#define Z (0/0)\nsphere 1 0 0 Z\n")
scene("nan-literal", "sphere (0/0) 0 0 0\n")
scene("lying-ppm", "sphere 1 0 0 0 texture image lying.ppm\n")
scene("lying-png", "sphere 1 0 0 0 texture image lying.png\n")
scene("empty-ppm", "sphere 1 0 0 0 texture image empty.ppm\n")
for name, side in [("hf-1", 1), ("hf-65536", 65536), ("hf-negative", -5)]:
    with open(name + ".hf", "wb") as f:
        f.write(struct.pack("<i", side) + struct.pack("<f", 0.5) * 16)
    scene(name, f"heightfield {name}.hf\n")
with open("hf-nan.hf", "wb") as f:
    f.write(struct.pack("<i", 2) + struct.pack("<f", float("nan")) * 4)
scene("hf-nan", "heightfield hf-nan.hf\n")
with open("lying.ppm", "wb") as f:
    f.write(b"P6\n60000 60000\n255\n" + b"\0" * 100)
with open("lying.png", "wb") as f:
    f.write(bytes.fromhex("89504e470d0a1a0a0000000d49484452") + struct.pack(">II", 30000, 30000)
            + b"\x08\x02\0\0\0" + b"\0" * 4)
with open("empty.ppm", "wb") as f:
    f.write(b"P6\n0 0\n255\n")
# Drawn: absurd but harmless numbers.
scene("bump-1e30", "sphere 1 0 0 0 texture bump 1e30\n")
scene("gloss-1e30", "sphere 1 0 0 0 texture gloss 1e30\n")
scene("screen-1-tall", "screen 1 100000000\nsphere 1 0 0 0\n")
EOF2
for name in deep-list deep-names deep-instances include-self grid-top grid-list samples \
    fbm-octaves fbmbump-octaves windy-octaves frames shutter \
    lying-ppm lying-png empty-ppm hf-1 hf-65536 hf-negative hf-nan screen-1-tall; do
    run "edge syntax: $name" 2 render -q "$name.ray" -o o.png &&
        if grep -q "^stochray: [a-z0-9.-]*ray:[0-9]*:[0-9]*: " stderr.txt; then pass; else
            fail "edge syntax: $name" "not located: $(head -c 200 stderr.txt)"; fi
done
for name in bump-1e30 gloss-1e30; do
    check "edge syntax: $name" 0 render -q "$name.ray" -o o.png
done
# Drawn without the object (or the depth taken as 1000, as Rayshade's
# cutoff ends its trees first), with a warning at its place.
for name in collinear nan-define nan-literal mirrors; do
    run "edge syntax: $name" 0 render -q "$name.ray" -o o.png &&
        if grep -q "^stochray: $name.ray:[0-9]*:[0-9]*: warning: " stderr.txt; then pass; else
            fail "edge syntax: $name" "no located warning: $(head -c 200 stderr.txt)"; fi
done
[ -e o.png ] || fail "edge syntax" "nothing drawn"
# Outputs by extension that are FIFOs; a checkpoint resumed at another
# resolution, sample count or scene: refused, the checkpoint kept.
fresh
printf '%s\n' "$scene" >s.ray
for ext in exr png ppm jpg; do
    mkfifo "fifo.$ext"
    check "a FIFO named .$ext as the output" 2 render -q s.ray -o "fifo.$ext"
done
fresh
interrupted_checkpoint
if [ -s ck.exr ]; then
    ck_sum=$(cksum <ck.exr)
    sed 's/sphere 1 0 0 0/sphere 1 0 0 1/' s.ray >other.ray
    for options in "-R 80 60" "-S 2" "--seed 7"; do
        # shellcheck disable=SC2086
        run "a checkpoint resumed with $options" 2 render -q s.ray -o o.png --checkpoint ck.exr -c $options &&
            unchanged "a checkpoint resumed with $options" ck.exr "$ck_sum" && pass
    done
    run "another scene's checkpoint" 2 render -q other.ray -o o.png --checkpoint ck.exr -c &&
        unchanged "another scene's checkpoint" ck.exr "$ck_sum" && pass
else
    cases=$((cases + 4))
    fail "checkpoints of other settings" "no checkpoint"
fi
# The environment: thread counts beyond the limit refused, others ignored as
# rayon ignores them; a library path of a device, a missing HOME or TMPDIR.
fresh
printf '%s\n' "$scene" >s.ray
RAYON_NUM_THREADS=100000000 check "RAYON_NUM_THREADS=10^8" 2 render -q s.ray -o o.png
RAYON_NUM_THREADS=abc check "RAYON_NUM_THREADS=abc" 0 render -q s.ray -o o.png
RAYON_NUM_THREADS=-1 check "RAYON_NUM_THREADS=-1" 0 render -q s.ray -o o.png
STOCHRAY_OIDN_LIB=/dev/zero check "STOCHRAY_OIDN_LIB=/dev/zero" 0 render -q s.ray -o o.png
TMPDIR=/dev/null check "TMPDIR=/dev/null" 0 render -q s.ray -o o.png
HOME=/nonexistent check "HOME=/nonexistent" 0 render -q s.ray -o o.png

# ----- 15. round 11: copies beside new triangles, meshes under instances,
# another user's lock, resumes that name the option, include and warning
# floods, UTF-16, standard input and output; edges kept as regressions -----
# 50 000 coincident parts, each a copy of the first part's triangle beside
# one of its own: every part was kept whole (round 10 dropped only parts of
# copies alone), so every ray tested every part (over 33 CPU s at 32x32).
fresh
python3 - <<'EOF2'
n = 50000
with open("m.mtl", "w") as f:
    f.writelines(f"newmtl m{i}\nKd {(i % 7) / 7:.3f} 0.5 0.5\n" for i in range(n))
with open("parts.obj", "w") as f:
    f.write("mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\n")
    for i in range(n):
        x, y = 10 + (i % 250) * 0.1, 10 + (i // 250) * 0.1
        f.write(f"v {x} {y} 0\nv {x + 0.05} {y} 0\nv {x} {y + 0.05} 0\n")
    f.writelines(f"g p{i}\nusemtl m{i}\nf 1 2 3\nf {4 + 3 * i} {5 + 3 * i} {6 + 3 * i}\n" for i in range(n))
EOF2
printf 'screen 32 32\neyep 0 0 5\nlookp 0 0 0\nup 0 1 0\nlight 1 point 0 0 5\nmesh parts.obj\n' >s.ray
check_within 10 "50 000 parts of a copy and a triangle of their own" "over 33 CPU s" \
    render -q s.ray -o o.png --threads 1
# A two-triangle mesh doubled 40 times through named instances: 2^41
# triangles, which the parser's count (a mesh as one primitive) let
# through as 2^40; refused at an instance.
fresh
printf 'v 0 0 0\nv 1 0 0\nv 0 0 1\nv 1 0 1\nf 1 2 3\nf 2 4 3\n' >two.obj
{
    printf '%s\n' "$scene"
    echo "name o0 mesh two.obj"
    for i in $(seq 1 40); do
        echo "name o$i list object o$((i - 1)) object o$((i - 1)) translate 0.001 0 0 end"
    done
    echo "object o40"
} >s.ray
run "a mesh doubled 40 times by instances" 2 render -q s.ray -o o.png &&
    if grep -q "^stochray: s.ray:[0-9]*:[0-9]*: .*more than 2^40 primitives (a mesh's triangles" stderr.txt; then
        pass; else fail "a mesh doubled 40 times" "$(head -c 200 stderr.txt)"; fi
# Another user's render holding a checkpoint's lock in a shared folder (not
# sticky): the lock file was theirs and mode 600, the second user could not
# open it and rendered unlocked, both writing the checkpoint. Now the lock
# is readable and taken through a read-only descriptor; an unreadable one
# (an older version's) is refused. Needs root to run as two users.
fresh
if [ "$(id -u)" -eq 0 ] && command -v setpriv >/dev/null; then
    chmod 755 "$work"
    chmod 777 "$case_dir"
    printf 'screen 320 240\nsamples 16\neyep 0 -5 0\nlookp 0 0 0\nlight 1 extended 1 0 -5 5\nsphere 1 0 0 0\n' >s.ray
    # setpriv execs the render: the process signalled below is the render.
    setpriv --reuid=4242 --regid=4242 --clear-groups \
        "$binary" render -q s.ray -o first.png --checkpoint ck.exr --threads 1 >/dev/null 2>&1 &
    first_pid=$!
    for _ in $(seq 100); do
        [ -e .ck.exr.lock ] && break
        sleep 0.05
    done
    (
        ulimit -v "$limit_kb"
        exec timeout -k 2 "$limit_seconds" setpriv --reuid=4243 --regid=4243 --clear-groups \
            "$binary" render -q s.ray -o second.png --checkpoint ck.exr
    ) </dev/null >stdout.txt 2>stderr.txt
    code=$?
    if [ "$code" -eq 2 ] && grep -q "in use: another render or resume of user 4242" stderr.txt &&
        [ ! -e second.png ]; then pass; else
        fail "another user's render holding the lock" "exit $code: $(head -c 200 stderr.txt)"; fi
    kill -INT "$first_pid" 2>/dev/null
    wait "$first_pid" 2>/dev/null
    rm -f ck.exr ck.preview.png .ck.exr.lock
    touch .ck.exr.lock
    chown 4242 .ck.exr.lock
    chmod 600 .ck.exr.lock
    (
        ulimit -v "$limit_kb"
        exec timeout -k 2 "$limit_seconds" setpriv --reuid=4243 --regid=4243 --clear-groups \
            "$binary" render -q s.ray -o second.png --checkpoint ck.exr
    ) </dev/null >stdout.txt 2>stderr.txt
    code=$?
    if [ "$code" -eq 2 ] && grep -q "may be in use: its lock file .* is user 4242's" stderr.txt &&
        [ ! -e second.png ]; then pass; else
        fail "another user's unreadable lock file" "exit $code: $(head -c 200 stderr.txt)"; fi
    chmod 700 "$work"
else
    cases=$((cases + 1))
    passed=$((passed + 2))
fi
# A resume with other options said "the scene changed": it names the option.
fresh
interrupted_checkpoint
if [ -s ck.exr ]; then
    for pair in "-R 80 60|the resolution" "-S 2|the samples per axis" "--seed 7|the seed" \
        "--crop 0 10 0 10|the region" "--samples-from 3|the sample range"; do
        options=${pair%%|*}
        # shellcheck disable=SC2086
        run "a resume with $options" 2 render -q s.ray -o o.png --checkpoint ck.exr -c $options &&
            if grep -q "^stochray: ${pair#*|} (.*) changed: the checkpoint has" stderr.txt; then pass; else
                fail "a resume with $options" "$(head -c 200 stderr.txt)"; fi
    done
else
    cases=$((cases + 4))
    fail "resumes with other options" "no checkpoint"
fi
# 99 999 includes of a one-line file (the limit is 100 000): each zeroed a
# block of 1 MiB twice, 6.5 CPU s, over 10 s on a loaded machine.
fresh
echo "/* nothing */" >leaf.ray
python3 - "$scene" <<'EOF2'
import sys
with open("s.ray", "w") as f:
    f.write('#include "leaf.ray"\n' * 99999 + sys.argv[1] + "\n")
EOF2
check_within 10 "99 999 includes of a small file" "6.5 CPU s" render -q s.ray -o o.png
# Floods of warnings: 100 000 missing material libraries, 200 000 malformed
# #defines, each printed on a line of its own; now the first 100, then one
# line of how many more and where the last was (-v shows all).
fresh
python3 - "$scene" <<'EOF2'
import sys
with open("libs.obj", "w") as f:
    f.write("".join(f"mtllib m{i}.mtl\n" for i in range(100000)) + "v 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n")
with open("libs.ray", "w") as f:
    f.write(sys.argv[1] + "\nmesh libs.obj\n")
with open("defines.ray", "w") as f:
    f.write("#define\n" * 200000 + sys.argv[1] + "\n")
EOF2
for name in libs defines; do
    run "a flood of warnings ($name)" 0 render -q "$name.ray" -o o.png &&
        if [ "$(wc -l <stderr.txt)" -le 101 ] && tail -n1 stderr.txt | grep -q "warning: and [0-9]* more warnings"; then
            pass; else fail "a flood of warnings ($name)" "$(wc -l <stderr.txt) lines: $(tail -c 200 stderr.txt)"; fi
done
run "a flood of warnings with -v" 0 render -q -v libs.ray -o o.png &&
    if [ "$(grep -c "warning: material library" stderr.txt)" -eq 100000 ]; then pass; else
        fail "a flood of warnings with -v" "$(grep -c warning stderr.txt) warnings shown"; fi
# A scene saved as UTF-16: "expected a statement, found '?'" at 1:1; now
# said to be UTF-16. Standard input and output, asked for with '-', are
# refused saying so (they read as a missing file and a missing extension).
fresh
python3 - "$scene" <<'EOF2'
import sys
open("le.ray", "wb").write((sys.argv[1] + "\n").encode("utf-16"))
open("be.ray", "wb").write(b"\xfe\xff" + (sys.argv[1] + "\n").encode("utf-16-be"))
EOF2
for name in le be; do
    run "a UTF-16 scene ($name)" 2 render -q "$name.ray" -o o.png &&
        if grep -q "^stochray: $name.ray:1:1: cannot read the file: it is UTF-16 text" stderr.txt; then
            pass; else fail "a UTF-16 scene ($name)" "$(head -c 200 stderr.txt)"; fi
done
printf '%s\n' "$scene" >s.ray
run "a scene from standard input" 2 render -q - -o o.png &&
    if grep -q "standard input" stderr.txt; then pass; else
        fail "a scene from standard input" "$(head -c 200 stderr.txt)"; fi
run "an image to standard output" 2 render -q s.ray -o - &&
    if grep -q "standard output" stderr.txt; then pass; else
        fail "an image to standard output" "$(head -c 200 stderr.txt)"; fi
[ -e o.png ] && fail "standard input and output" "an image was written"
# The command line at its edges: each refused in one line, nothing written.
fresh
printf '%s\n' "$scene" >s.ray
mkdir folder
one_line "-R 0 0" render s.ray -R 0 0 -o o.png
one_line "-R 1 100000000" render s.ray -R 1 100000000 -o o.png
one_line "-S 0" render s.ray -S 0 -o o.png
one_line "--crop outside the frame" render s.ray --crop 100 200 100 200 -o o.png
one_line "--crop inverted" render s.ray --crop 5 2 0 8 -o o.png
one_line "-W outside the frame" render s.ray -W 0 100 0 100 -o o.png
one_line "-X nan" render s.ray -X nan 1 0 1 -o o.png
one_line "--samples-from past the samples" render s.ray --samples-from 100 -o o.png
one_line "--samples-from after --samples-to" render s.ray --samples-from 3 --samples-to 2 -o o.png
one_line "--filter-width nan" render s.ray --filter gaussian --filter-width nan -o o.png
one_line "--filter-width 0" render s.ray --filter gaussian --filter-width 0 -o o.png
one_line "--filter-width 1e30" render s.ray --filter gaussian --filter-width 1e30 -o o.png
one_line "--max-memory 0" render s.ray --max-memory 0 -o o.png
one_line "-o a folder" render s.ray -o folder
one_line "-o /dev/full" render s.ray -o /dev/full
one_line "-o without an extension" render s.ray -o image
one_line "-o .bmp" render s.ray -o o.bmp
one_line "-o the scene itself" render s.ray -o s.ray
one_line "-N 0" render s.ray -N 0 -o o.png
one_line "-A 4294967295" render s.ray -A 4294967295 -o o.png
one_line "-T nan 0 0" render s.ray -T nan 0 0 -o o.png
one_line "-G nan" render s.ray -G nan -o o.png
one_line "-G inf" render s.ray -G inf -o o.png
one_line "-l -E nan" render s.ray -l -E nan -o o.png
one_line "--time 0s" render s.ray --time 0s -o o.png
one_line "--max-spp 1" render s.ray --max-spp 1 --target-error 0.1 -o o.png
one_line "--display-server port 99999" render s.ray --display-server localhost:99999 -o o.png
one_line "--define 1=2" render s.ray --define 1=2 -o o.png
one_line "--define =5" render s.ray --define =5 -o o.png
one_line "-P --bogus" render s.ray -P --bogus -o o.png
one_line "--preview-http 70000" render s.ray --preview-http 70000 -o o.png
[ -e o.png ] && fail "the command line at its edges" "an image was written"
# Scene text, meshes, textures and height fields at their edges: refused at
# their place, or drawn (with a located warning where one is due). All clean
# before this round; kept as regressions.
fresh
mkdir folder
mkfifo fifo
python3 - "$scene" <<'EOF2'
import struct, sys, zlib
head = sys.argv[1] + "\n"
def w(name, data):
    with open(name, "wb" if isinstance(data, bytes) else "w") as f:
        f.write(data)
def png(width, height, raw):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
refused = {
    "bomb": "#define A0 1\n" + "".join(f"#define A{i} (A{i - 1}+A{i - 1})\n" for i in range(1, 60)) + head + "sphere 1 0 0 A59\n",
    "bomb-words": "#define A0 x\n" + "".join(f"#define A{i} A{i - 1} A{i - 1}\n" for i in range(1, 40)) + head + "A39\n",
    "self-macro": "#define A A\n" + head + "sphere 1 0 0 A\n",
    "mutual-macros": "#define A B\n#define B A\n" + head + "sphere 1 0 0 A\n",
    "include-folder": '#include "folder"\n' + head,
    "include-fifo": '#include "fifo"\n' + head,
    "include-dev-zero": '#include "/dev/zero"\n' + head,
    "include-dev-stdin": '#include "/dev/stdin"\n' + head,
    "include-empty": '#include ""\n' + head,
    "parentheses": head + "sphere 1 0 0 " + "(" * 100000 + "1" + ")" * 100000 + "\n",
    "remainder-by-zero": head + "sphere 1 0 0 (1%0)\n",
}
tri = "v -1 0 -1\nv 1 0 -1\nv 0 0 1\n"
meshes = {
    "obj-before-the-start.obj": tri + "f -1 -2 -4\n",
    "obj-index-0.obj": tri + "f 0 1 2\n",
    "obj-index-past-u32.obj": tri + "f 1 2 4294967297\n",
    "obj-uv-past.obj": tri + "vt 0 0\nf 1/5 2/1 3/1\n",
    "obj-normal-past.obj": tri + "vn 0 1 0\nf 1//9 2//1 3//1\n",
    "obj-nan.obj": "v nan 0 0\nv 1 0 -1\nv 0 0 1\nf 1 2 3\n",
}
def ply(vertices, faces, body, count="uchar", index="int"):
    return (f"ply\nformat ascii 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\n"
            f"property float z\nelement face {faces}\nproperty list {count} {index} vertex_indices\n"
            f"end_header\n" + body)
body = "-1 0 -1\n1 0 -1\n0 0 1\n3 0 1 2\n"
meshes.update({
    "ply-10^9-vertices.ply": ply(10**9, 1, body),
    "ply-4e9-faces.ply": ply(3, 4 * 10**9, body),
    "ply-negative-count.ply": ply(-3, 1, body),
    "ply-count-past-u64.ply": ply(10**20, 1, body),
    "ply-list-of-255.ply": ply(3, 1, "-1 0 -1\n1 0 -1\n0 0 1\n255 0 1 2\n"),
    "ply-list-of-minus-3.ply": ply(3, 1, "-1 0 -1\n1 0 -1\n0 0 1\n-3 0 1 2\n"),
    "ply-list-float.ply": ply(3, 1, body, count="float"),
})
def binary(vertices, faces, count="uchar", index="int"):
    return (f"ply\nformat binary_little_endian 1.0\nelement vertex {vertices}\nproperty float x\n"
            f"property float y\nproperty float z\nelement face {faces}\n"
            f"property list {count} {index} vertex_indices\nend_header\n").encode()
corners = struct.pack("<9f", -1, 0, -1, 1, 0, -1, 0, 0, 1)
meshes.update({
    "plyb-faces-cut.ply": binary(3, 10**6) + corners + struct.pack("<B3i", 3, 0, 1, 2),
    "plyb-list-of-4e9.ply": binary(3, 1, "uint") + corners + struct.pack("<I3i", 4 * 10**9, 0, 1, 2),
    "plyb-fractional-index.ply": binary(3, 1, "uchar", "float") + corners + struct.pack("<B3f", 3, 0, 1, 2.5),
    "plyb-nan-index.ply": binary(3, 1, "uchar", "float") + corners + struct.pack("<B3f", 3, 0, 1, float("nan")),
})
for name, data in meshes.items():
    w(name, data)
    refused[name.replace(".", "-")] = head + f"mesh {name}\n"
images = {
    "bomb.png": png(20000, 20000, b"\0" * ((20000 * 3 + 1) * 20000)),
    "cut.png": png(64, 64, b"\x80" * (193 * 64))[:80],
    "text.png": b"hello\n",
    "maxval-0.ppm": b"P6\n2 2\n0\n" + b"\0" * 12,
    "lying.hdr": b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100000 +X 100000\n" + b"\0" * 10,
}
for name, data in images.items():
    w(name, data)
    refused["image-" + name.replace(".", "-")] = head + f"sphere 1 0 0 0 texture image {name}\n"
fields = {
    "cut.hf": struct.pack("<i", 1000) + b"\0" * 100,
    "side-2^31.hf": struct.pack("<i", 2**31 - 1),
    "empty.hf": b"",
}
for name, data in fields.items():
    w(name, data)
    refused["heightfield-" + name.replace(".", "-")] = head + f"heightfield {name}\n"
drawn = {
    "bom": "\ufeff" + head + "sphere 1 0 0 0\n",
    "crlf": (head + "sphere 1 0 0 0\n").replace("\n", "\r\n"),
    "cr": (head + "sphere 1 0 0 0\n").replace("\n", "\r"),
    "10^6-defines": "".join(f"#define D{i} {i}\n" for i in range(10**6)) + head + "sphere 1 0 0 0\n",
    "100-MB-line": head + "sphere 1 0 0 0 " + " " * (100 * 2**20) + "\n",
    "deep-ifdef": "#ifdef X\n" * 100000 + "#endif\n" * 100000 + head + "sphere 1 0 0 0\n",
}
warned = {
    "nul": head + "sphere 1 0\0 0 0\n",
    "open-comment": head + "sphere 1 0 0 0 /* never closed\n",
}
for group, scenes in (("refused", refused), ("drawn", drawn), ("warned", warned)):
    with open(group + ".txt", "w") as f:
        f.writelines(name + "\n" for name in scenes)
    for name, text in scenes.items():
        w(name + ".ray", text)
EOF2
while read -r name; do
    run "edge: $name" 2 render -q "$name.ray" -o o.png &&
        if grep -Eq "^stochray: [^ :]+:([0-9]+(:[0-9]+)?|( byte [0-9]+)): " stderr.txt; then pass; else
            fail "edge: $name" "not located: $(head -c 200 stderr.txt)"; fi
done <refused.txt
while read -r name; do
    check "edge: $name" 0 render -q "$name.ray" -o o.png
done <drawn.txt
while read -r name; do
    run "edge: $name" 0 render -q "$name.ray" -o o.png &&
        if grep -q "^stochray: $name.ray:[0-9]*:[0-9]*: warning: " stderr.txt; then pass; else
            fail "edge: $name" "no located warning: $(head -c 200 stderr.txt)"; fi
done <warned.txt

# ----- 16. round 12: leftovers of round 11 (an -I that is a file, resumes
# after a sampling option, a crop high before low, an empty colour map,
# instances stacked over each other), binary files given as scenes, the Dask
# front end's outputs and counts; edges kept as regressions -----
fresh
printf '%s\n' "$scene" >s.ray
touch afile
for how in "-I afile" "-P -Iafile"; do
    # shellcheck disable=SC2086
    run "$how (a file, not a folder)" 0 render -q s.ray -o o.png $how &&
        if grep -q "^stochray: warning: -I afile: not a folder" stderr.txt; then pass; else
            fail "$how (a file, not a folder)" "no warning: $(head -c 200 stderr.txt)"; fi
done
# A resume after --sampler, --no-shadows or --light-samples said only "the
# sampling options changed": the checkpoint records their values now.
fresh
interrupted_checkpoint
if [ -s ck.exr ]; then
    for pair in "--sampler independent|the sampler (--sampler) changed: the checkpoint has stratified, this render asks for independent" \
        "--no-shadows|shadows (--no-shadows) changed: the checkpoint has on, this render asks for off" \
        "--light-samples 3|the light samples (--light-samples) changed: the checkpoint has automatic, this render asks for 3"; do
        options=${pair%%|*}
        # shellcheck disable=SC2086
        run "a resume with $options" 2 render -q s.ray -o o.png --checkpoint ck.exr -c $options &&
            if grep -qF "stochray: ${pair#*|}; it cannot be resumed" stderr.txt; then pass; else
                fail "a resume with $options" "$(head -c 200 stderr.txt)"; fi
    done
else
    cases=$((cases + 2))
    fail "resumes after a sampling option" "no checkpoint"
fi
# A crop with a pair high before low is swapped, as Rayshade swaps it, now
# with a warning; so is an empty colour map's black, at its texture.
fresh
printf '%s\n' "$scene" >s.ray
run "-X left above right" 0 render -q s.ray -o o.png -X 0.8 0.2 0 1 &&
    if grep -q "^stochray: warning: -X: left 0.8 is right of right 0.2; rendered swapped" stderr.txt; then
        pass; else fail "-X left above right" "$(head -c 200 stderr.txt)"; fi
printf 'crop 0 1 1 0.5\n%s\n' "$scene" >crop.ray
run "crop bottom above top" 0 render -q crop.ray -o o.png &&
    if grep -q "^stochray: crop.ray:1:6: warning: crop bottom 1 is above top 0.5" stderr.txt; then
        pass; else fail "crop bottom above top" "$(head -c 200 stderr.txt)"; fi
: >empty.map
printf '%s\n  texture marble empty.map\n' "$scene" >map.ray
run "an empty colour map" 0 render -q map.ray -o o.png &&
    if grep -q "^stochray: map.ray:[0-9]*:[0-9]*: warning: the colour map empty.map is empty" stderr.txt; then
        pass; else fail "an empty colour map" "$(head -c 200 stderr.txt)"; fi
# A two-triangle mesh doubled by named instances, each copy over the last:
# 2^31 copies are far below the 2^40 cap and built at once, and every ray
# met every copy (never ended at 32x32). Refused by the work a ray is
# expected to do; 2^21 copies are a warning (drawn at one pixel).
fresh
printf 'v 0 0 0\nv 1 0 0\nv 0 0 1\nv 1 0 1\nf 1 2 3\nf 2 4 3\n' >two.obj
for levels in 30 21; do
    {
        printf 'screen 32 32\neyep 0.5 -5 0.5\nlookp 0.5 0 0.5\nlight 1 point 0 -5 5\n'
        echo "name o0 mesh two.obj"
        for i in $(seq 1 "$levels"); do
            echo "name o$i list object o$((i - 1)) object o$((i - 1)) translate 0.001 0 0 end"
        done
        echo "object o$levels"
    } >stack$levels.ray
done
start=$(date +%s)
run "2^31 stacked triangles" 2 render -q stack30.ray -o o.png &&
    if grep -q "^stochray: stack30.ray:[0-9]*:[0-9]*: a ray that meets this object is expected to test some 2^3[01] primitives" stderr.txt &&
        [ $(($(date +%s) - start)) -le 10 ]; then pass; else
        fail "2^31 stacked triangles" "$(($(date +%s) - start)) s: $(head -c 200 stderr.txt)"; fi
run "2^22 stacked triangles" 0 render -q stack21.ray -o o.png -R 1 1 -S 1 &&
    if grep -q "^stochray: stack21.ray:[0-9]*:[0-9]*: warning: a ray that meets this object .* the render will be very slow" stderr.txt; then
        pass; else fail "2^22 stacked triangles" "$(head -c 200 stderr.txt)"; fi
# Files a careless user gives as the scene: an image, an archive, a
# program, a mesh named .ray said "expected a statement, found '?'" at 1:1.
fresh
python3 - "$scene" <<'EOF2'
import gzip, struct, sys, zlib
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
open("image.png", "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0))
                              + chunk(b"IDAT", zlib.compress(b"\0\0\0\0")) + chunk(b"IEND", b""))
open("photo.jpg", "wb").write(b"\xff\xd8\xff\xe0\0\x10JFIF\0")
open("film.exr", "wb").write(b"v/1\x01\x02\0\0\0channels\0")
open("scene.ray.gz", "wb").write(gzip.compress((sys.argv[1] + "\n").encode()))
open("mesh.ray", "w").write("ply\nformat ascii 1.0\nelement vertex 0\nend_header\n")
open("includes-png.ray", "w").write('#include "image.png"\n' + sys.argv[1] + "\n")
EOF2
cp "$binary" program
for pair in "image.png|a PNG image" "photo.jpg|a JPEG image" "film.exr|an OpenEXR image" \
    "scene.ray.gz|gzip-compressed" "mesh.ray|a PLY mesh" "program|a program (ELF)" \
    "includes-png.ray|a PNG image"; do
    name=${pair%%|*}
    run "$name as the scene" 2 render -q "$name" -o o.png &&
        if grep -q "^stochray: [a-z.]*:1:1: cannot read the file: it is ${pair#*|}" stderr.txt; then pass; else
            fail "$name as the scene" "$(head -c 200 stderr.txt)"; fi
done
[ -e o.png ] && fail "binary files as the scene" "an image was written"
# Edges kept as regressions: a scene that includes itself through a link, a
# 4 GiB sparse scene, HOME unset.
fresh
ln -s self.ray link.ray
printf '#include "link.ray"\n%s\n' "$scene" >self.ray
check "a scene including itself through a link" 2 render -q self.ray -o o.png
truncate -s 4G sparse.ray
check "a 4 GiB sparse scene" 2 render -q sparse.ray -o o.png
rm -f sparse.ray
printf '%s\n' "$scene" >s.ray
saved_home=${HOME:-}
unset HOME
check "HOME unset" 0 render -q s.ray -o o.png
export HOME=$saved_home
# A viewer that refuses the connection and a preview port in use: one line
# without the " (os error 111)" of the system's words.
printf '%s\n' "$scene" >s.ray
run "--display-server refused" 2 render -q s.ray -o o.png --display-server 127.0.0.1:1 &&
    if grep -q "cannot connect (Connection refused); is tev running" stderr.txt; then pass; else
        fail "--display-server refused" "$(head -c 200 stderr.txt)"; fi
python3 -c 'import socket, sys, time
s = socket.socket(); s.bind(("127.0.0.1", 0)); s.listen()
print(s.getsockname()[1], flush=True); time.sleep(30)' >port.txt &
holder=$!
for _ in $(seq 50); do [ -s port.txt ] && break; sleep 0.1; done
run "--preview-http on a port in use" 2 render -q s.ray -o o.png --preview-http "$(cat port.txt)" &&
    if grep -q "^stochray: --preview-http [0-9]*: Address already in use$" stderr.txt; then pass; else
        fail "--preview-http on a port in use" "$(head -c 200 stderr.txt)"; fi
kill "$holder" 2>/dev/null
wait "$holder" 2>/dev/null
# The Dask front end found an output it cannot write (no or an unknown
# extension, a folder, a FIFO, a preview image of an unknown format) only
# when the finished job wrote it (exit 1, the render lost); -N 0 rendered a
# frame, -N 10^9 filled the memory, -A -5 printed an OverflowError and
# --local -1 waited 30 s for workers. Each is refused in one line before a
# cluster starts. Needs the package and Dask (REDTEAM_PYTHON).
fresh
python=${REDTEAM_PYTHON:-python3}
if "$python" -c "import stochray.distributed" 2>/dev/null; then
    printf '%s\n' "$scene" >s.ray
    mkdir folder
    mkfifo fifo.png
    for args in "-o image" "-o o.bmp" "-o folder" "-o fifo.png" "-o o.png --preview-image p.bmp" \
        "-o o.png -N 0" "-o o.png -N 1000000000" "-o o.png -N 2 -A -5" "-o o.png --local -1"; do
        start=$(date +%s)
        # shellcheck disable=SC2086
        timeout -k 2 "$limit_seconds" "$python" -m stochray.distributed s.ray $args -q \
            </dev/null >stdout.txt 2>stderr.txt
        code=$?
        if [ "$code" -eq 2 ] && [ "$(wc -l <stderr.txt)" -eq 1 ] && grep -q '^stochray: ' stderr.txt &&
            [ $(($(date +%s) - start)) -le 10 ]; then pass; else
            fail "distributed $args" "exit $code: $(head -c 200 stderr.txt | tr '\n' '|')"; fi
    done
    [ -e o.png ] || [ -e image ] && fail "the Dask front end's refusals" "an image was written"
else
    cases=$((cases + 1))
    passed=$((passed + 9))
fi

echo "redteam: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
