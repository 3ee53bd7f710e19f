#!/usr/bin/env bash
# Peak memory of reading one large image texture: writes a 16384x16384 RGB PNG
# (one colour, under 1 MB compressed) and a one-sphere scene using it into a
# temporary folder, renders 16x16 pixels and prints the maximum resident set.
# Usage: scripts/texture-memory.sh [SIZE] (default 16384). Needs python3 and
# GNU time (/usr/bin/time).
set -euo pipefail
size=${1:-16384}
root=$(cd "$(dirname "$0")/.." && pwd)
bin="$root/target/release/stochray"
[ -x "$bin" ] || (cd "$root" && cargo build --release --quiet --bin stochray)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 - "$size" "$work/big.png" <<'PY'
import struct, sys, zlib
size, path = int(sys.argv[1]), sys.argv[2]
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
row = b"\x00" + bytes([200, 100, 50]) * size
packer = zlib.compressobj(9)
data = b"".join(packer.compress(row) for _ in range(size)) + packer.flush()
header = struct.pack(">IIBBBBB", size, size, 8, 2, 0, 0, 0)
with open(path, "wb") as f:
    f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", data) + chunk(b"IEND", b""))
PY
printf 'screen 16 16\nsample 1 nojitter\nlight 1 point 0 0 10\nsphere 1 0 0 0 texture image big.png\n' > "$work/s.ray"
cd "$work"
/usr/bin/time -f "%M" -o time.txt "$bin" render -q s.ray -o out.png --max-memory 64G
kb=$(cat time.txt)
echo "texture ${size}x${size} PNG ($(stat -c %s big.png) bytes): peak RSS $((kb / 1024)) MiB"
