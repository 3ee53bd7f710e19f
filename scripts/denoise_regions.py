#!/usr/bin/env python3
"""Where denoising helps and where it hurts: squared error against the
reference at edges and in flat regions, for the 16-spp render before and
after denoising, from the images scripts/denoise_quality.py left in
target/quality/.

    .venv-test/bin/python scripts/denoise_regions.py [--res 128] [--ref-n 64] SCENE_NAME ...

An edge pixel is one where the reference's summed RGB changes by more than
0.15 to its upper or left neighbour (8.5% of the peer scene's pixels at
128x128: its silhouettes, reflections and shadow borders); every other pixel
is flat.
Needs numpy and the stochray package (scripts/test.sh installs both).
"""

import argparse
from pathlib import Path

import numpy as np

import stochray

CACHE = Path(__file__).resolve().parent.parent / "target" / "quality"
EDGE_STEP = 0.15


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--ref-n", type=int, default=64)
    ap.add_argument("scenes", nargs="+")
    args = ap.parse_args()
    print("| scene | edge pixels | 16 spp: edge MSE | denoised: edge MSE | 16 spp: flat MSE | denoised: flat MSE |")
    print("|---|---:|---:|---:|---:|---:|")
    for name in args.scenes:
        ref = stochray.read_image(CACHE / f"{name}-{args.res}-n{args.ref_n}.exr")
        noisy = stochray.read_image(CACHE / "denoise" / f"{name}-16.exr")
        denoised = stochray.read_image(CACHE / "denoise" / f"{name}-denoised-16.exr")
        level = ref.sum(axis=2)
        step = np.abs(np.diff(level, axis=0, prepend=0)) + np.abs(np.diff(level, axis=1, prepend=0))
        edge = step > EDGE_STEP
        row = [name, str(int(edge.sum()))]
        errors = [((image - ref) ** 2).sum(axis=2) for image in (noisy, denoised)]
        row += [f"{e[edge].mean():.2e}" for e in errors]
        row += [f"{e[~edge].mean():.2e}" for e in errors]
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
