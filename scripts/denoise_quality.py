#!/usr/bin/env python3
"""What denoising is worth: the measurements of docs/QUALITY.md's section on it.

    scripts/denoise_quality.py [--res 128] [--ref-n 64] [--scenes ...] [--out DIR]

For each scene (default: the four seed scenes and the peer scene
examples/peers/chrome.ray) it renders a reference with N = --ref-n (N×N
samples per pixel, the stratified sampler, scripts/quality.py's reference
seed), then at seed 1: 16 spp denoised (`render --denoise`, with the albedo
and normal AOVs when --aux), 16, 64 and 256 spp undenoised, the 16-spp render
denoised from its colour alone (`stochray denoise`, no guides), and a converging
render (`--time`) given the denoised render's whole wall time. Each is
measured against the reference with `stochray diff` (relative MSE, FLIP).
Prints a Markdown table and writes OUT/denoise.csv.

Needs: a release build (made here) and Open Image Denoise (`pip install
pyoidn`, or STOCHRAY_OIDN_LIB). Times are wall-clock times of the whole
`stochray render` process on this shared 2-core machine.
"""

import argparse
import csv
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import quality  # noqa: E402  (the reference, render and diff helpers)

FIELDS = ["scene", "render", "spp", "seconds", "relmse", "flip"]


def timed(cmd):
    start = time.perf_counter()
    quality.run(cmd)
    return time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--ref-n", type=int, default=64)
    ap.add_argument("--aux", action="store_true", help="denoise with the albedo and normal AOVs")
    ap.add_argument("--scenes", nargs="+",
                    default=[str(p) for p in sorted((quality.ROOT / "examples" / "seed").glob("*.ray"))]
                    + [str(quality.PEERS / "chrome.ray")])
    ap.add_argument("--out", default=str(quality.ROOT / "docs" / "images" / "quality"))
    args = ap.parse_args()

    quality.run(["cargo", "build", "--release", "-q"], cwd=quality.ROOT)
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    cache = quality.CACHE / "denoise"
    cache.mkdir(parents=True, exist_ok=True)
    aux = ["--aov", "albedo,normal"] if args.aux else []
    rows = []
    for scene in args.scenes:
        name = Path(scene).stem
        ref = quality.reference(scene, args.res, args.ref_n)
        size = ["-R", str(args.res), str(args.res), "--seed", str(quality.TEST_SEED), "-q"]
        out = cache / f"{name}-denoised-16.exr"
        seconds = timed([str(quality.BIN), "render", scene, "-o", str(out), "-S", "4",
                         "--denoise", *aux, *size])
        rows.append(dict(scene=name, render="16 spp denoised", spp=16, seconds=seconds,
                         **quality.diff(out, ref)))
        budget = seconds
        for n in [4, 8, 16]:
            out = cache / f"{name}-{n * n}.exr"
            seconds = quality.render(scene, out, n, args.res)
            rows.append(dict(scene=name, render=f"{n * n} spp", spp=n * n, seconds=seconds,
                             **quality.diff(out, ref)))
            if n == 4:
                # The same 16-spp film denoised from its colour alone, no guides.
                alone = cache / f"{name}-denoised-16-colour.exr"
                extra = timed([str(quality.BIN), "denoise", str(out), "-o", str(alone)])
                rows.append(dict(scene=name, render="16 spp denoised, colour only", spp=16,
                                 seconds=seconds + extra, **quality.diff(alone, ref)))
        out = cache / f"{name}-time.exr"
        seconds = timed([str(quality.BIN), "render", scene, "-o", str(out),
                         "--time", f"{budget:.2f}s", *size])
        rows.append(dict(scene=name, render=f"--time {budget:.1f}s", spp=float("nan"),
                         seconds=seconds, **quality.diff(out, ref)))
        for r in rows[-6:]:
            print(f"{name:22} {r['render']:18} {r['seconds']:6.2f} s  relMSE {r['relmse']:.5f}  "
                  f"FLIP {r['flip']:.4f}", file=sys.stderr, flush=True)

    with open(out_dir / "denoise.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    print("| scene | render | seconds | relative MSE | FLIP |")
    print("|---|---|---:|---:|---:|")
    for r in rows:
        print(f"| {r['scene']} | {r['render']} | {r['seconds']:.2f} | {r['relmse']:.5f} | {r['flip']:.4f} |")


if __name__ == "__main__":
    main()
