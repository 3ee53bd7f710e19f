#!/usr/bin/env python3
"""Error against a converged reference, per sampler, versus samples per pixel and
versus wall time: the measurements and plots of docs/QUALITY.md.

    scripts/quality.py [--res 256] [--ref-n 128] [--ns 1 2 4 8 16 32]
                       [--samplers independent stratified sobol] [--scenes ...]
                       [--mitsuba] [--out docs/images/quality]

For each scene (default: the four seed scenes and the peer scene
examples/peers/chrome.ray) it renders a reference with N = --ref-n
(N×N samples per pixel, the stratified sampler, a seed no test render uses) at
--res×--res, then every sampler at N×N for each N of --ns, and measures each
against the reference with `stochray diff` (RMSE, relative MSE, FLIP). For
model1-spec30 it also measures the soft-shadow region (a mask of the ground
pixels that some shadow darkens; see soft_shadow_mask). With --mitsuba it
compares stochray and Mitsuba 3 on the peer scene at equal wall time, each
against its own reference. Results: a CSV and a Markdown table on stdout and in
OUT, plots OUT/NAME.png. References are cached in target/quality/.

Needs: a release build (made here), matplotlib; for --mitsuba, `pip install
mitsuba`. Wall times are of this machine, with whatever else runs on it.
"""

import argparse
import csv
import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = ROOT / "target" / "release" / "stochray"
CACHE = ROOT / "target" / "quality"
PEERS = Path(os.environ.get("PEERS", ROOT / "examples" / "peers"))
REFERENCE_SEED = 424242
TEST_SEED = 1


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


def render(scene, out, n, res, sampler="stratified", seed=TEST_SEED, extra=()):
    """Renders and returns the wall time in seconds."""
    cmd = [str(BIN), "render", str(scene), "-o", str(out), "-S", str(n),
           "-R", str(res), str(res), "--sampler", sampler, "--seed", str(seed), "-q", *extra]
    start = time.perf_counter()
    run(cmd)
    return time.perf_counter() - start


def diff(image, reference, extra=()):
    out = run([str(BIN), "diff", str(image), str(reference), "--flip", *extra]).stdout
    values = {}
    for key, label in [("rmse", "RMSE"), ("relmse", "relative MSE"), ("flip", "FLIP")]:
        m = re.search(rf"^{label} ([0-9.eE+-]+|inf)", out, re.M)
        values[key] = float(m.group(1)) if m else float("nan")
    return values


def reference(scene, res, ref_n, extra=(), tag=""):
    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / f"{Path(scene).stem}{tag}-{res}-n{ref_n}.exr"
    if not path.exists():
        print(f"reference {path.name} ...", file=sys.stderr, flush=True)
        seconds = render(scene, path, ref_n, res, seed=REFERENCE_SEED, extra=extra)
        print(f"  {seconds:.0f} s", file=sys.stderr, flush=True)
    return path


def soft_shadow_mask(scene, res, out):
    """The ground pixels in some shadow: rendered with the chrome spheres made
    black (so only the ground shows), with and without shadow rays; a pixel is
    in the mask if shadows darken it by more than 1% of white. The point
    light's umbra is noise-free for every sampler, so it adds no error to any
    of them: what the mask measures is the penumbrae."""
    text = Path(scene).read_text()
    black = re.sub(r"surface chrome\n(\t[^\n]*\n)+",
                   "surface chrome\n\tambient 0 0 0\n\tdiffuse 0 0 0\n", text)
    variant = Path(scene).with_name(".quality-mask.ray")
    try:
        variant.write_text(black)
        lit, shadowed = CACHE / "mask-lit.png", CACHE / "mask-shadowed.png"
        render(variant, lit, 16, res, extra=["-n"])
        render(variant, shadowed, 16, res)
    finally:
        variant.unlink(missing_ok=True)
    import matplotlib.image as mpimg
    import numpy as np
    a = mpimg.imread(lit)[..., :3].mean(axis=2)
    b = mpimg.imread(shadowed)[..., :3].mean(axis=2)
    mask = ((a - b) > 0.01).astype(np.float32)
    mpimg.imsave(out, np.dstack([mask] * 3))
    return out, int(mask.sum())


def slope(xs, ys):
    """Least-squares slope of log y against log x."""
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


def plot(name, rows, out_dir, keys):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for key, style in keys:
        for sampler in sorted({r["sampler"] for r in rows}):
            rs = [r for r in rows if r["sampler"] == sampler and r["what"] == key]
            if not rs:
                continue
            label = sampler if key == "rmse" else f"{sampler} ({key})"
            axes[0].loglog([r["spp"] for r in rs], [r["rmse"] for r in rs], style, label=label, marker="o")
            axes[1].loglog([r["seconds"] for r in rs], [r["rmse"] for r in rs], style, label=label, marker="o")
    rs = [r for r in rows if r["what"] == "rmse" and r["sampler"] == "independent"]
    if rs:
        x0, y0 = rs[0]["spp"], rs[0]["rmse"]
        xs = [r["spp"] for r in rs]
        axes[0].loglog(xs, [y0 * (x / x0) ** -0.5 for x in xs], "k:", label="spp^-0.5")
    axes[0].set_xlabel("samples per pixel")
    axes[1].set_xlabel("wall time, s (this machine)")
    for ax in axes:
        ax.set_ylabel("RMSE vs reference")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(name)
    fig.tight_layout()
    fig.savefig(out_dir / f"{name}.png", dpi=80)
    plt.close(fig)


def mitsuba_scene(sampler, integrator="direct"):
    """The peer scene for Mitsuba (`chrome.xml`, direct lighting) with its
    sampler replaced (the file uses `independent`) and, for "path", its
    integrator made the path tracer to depth $max_depth; written into the cache."""
    scene = (PEERS / "chrome.xml").read_text()
    scene = re.sub(r'<sampler type="[a-z_]+">', f'<sampler type="{sampler}">', scene)
    if integrator == "path":
        scene = re.sub(
            r'<integrator type="direct">.*?</integrator>',
            '<default name="max_depth" value="5"/>\n    <integrator type="path">'
            '<integer name="max_depth" value="$max_depth"/></integrator>',
            scene,
            flags=re.S,
        )
    path = CACHE / f"chrome_{integrator}_{sampler}.xml"
    path.write_text(scene)
    return path


def mitsuba_comparison(spps, ref_spp, samplers, mitsuba_samplers, integrators, budgets):
    """Equal-time error on the peer scene (512×512): each renderer against its
    own reference of ref_spp samples per pixel. `budgets`: wall-clock budgets in
    seconds for stochray's budgeted converging mode (`--time`)."""
    chrome = PEERS / "chrome.ray"
    rows = []
    ref = reference(chrome, 512, int(math.isqrt(ref_spp)), tag="-peer")
    for sampler in samplers:
        for spp in spps:
            n = int(math.isqrt(spp))
            out = CACHE / f"peer-stochray-{sampler}-{spp}.exr"
            seconds = render(chrome, out, n, 512, sampler)
            rows.append(dict(renderer=f"stochray {sampler}", spp=spp, seconds=seconds, **diff(out, ref)))
    for budget in budgets:
        out = CACHE / f"peer-stochray-time-{budget:g}.exr"
        cmd = [str(BIN), "render", str(chrome), "-o", str(out), "--time", f"{budget:g}s",
               "--seed", str(TEST_SEED)]
        start = time.perf_counter()
        line = run(cmd).stderr
        seconds = time.perf_counter() - start
        m = re.search(r"([0-9.]+) spp on average", line)
        spp = float(m.group(1)) if m else float("nan")
        rows.append(dict(renderer="stochray --time", spp=spp, seconds=seconds, **diff(out, ref)))
    for integrator in integrators:
        # The path tracer to depth 5, stochray's maxdepth; the direct
        # integrator does not trace reflections at all.
        mitsuba = ["mitsuba", "-m", "llvm_ad_rgb"] + (["-Dmax_depth=5"] if integrator == "path" else [])
        mref = CACHE / f"peer-mitsuba-{integrator}-ref-{ref_spp}.exr"
        if not mref.exists():
            print(f"mitsuba {integrator} reference ...", file=sys.stderr, flush=True)
            run([*mitsuba, f"-Dspp={ref_spp}", "-Dseed=7", "-o", str(mref),
                 str(mitsuba_scene("independent", integrator))])
        for sampler in mitsuba_samplers:
            scene = mitsuba_scene(sampler, integrator)
            run([*mitsuba, "-Dspp=4", "-o", str(CACHE / "warm.exr"), str(scene)])  # the JIT's kernel cache
            for spp in spps:
                out = CACHE / f"peer-mitsuba-{integrator}-{sampler}-{spp}.exr"
                start = time.perf_counter()
                run([*mitsuba, f"-Dspp={spp}", "-o", str(out), str(scene)])
                seconds = time.perf_counter() - start
                rows.append(dict(renderer=f"Mitsuba 3 {integrator} {sampler}", spp=spp, seconds=seconds,
                                 **diff(out, mref)))
    return rows


def plot_peer(mrows, renderers, out_dir):
    """OUT/peer-equal-time.png: RMSE and relative MSE against wall time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (key, label) in zip(axes, [("rmse", "RMSE"), ("relmse", "relative MSE")]):
        for r in renderers:
            rs = sorted((x for x in mrows if x["renderer"] == r), key=lambda x: x["seconds"])
            ax.loglog([x["seconds"] for x in rs], [x[key] for x in rs], marker="o", label=r)
        ax.xaxis.set_major_locator(FixedLocator([0.25, 0.5, 1, 2, 4, 8]))
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("wall time, s (this machine)")
        ax.set_ylabel(f"{label} vs own reference")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title(f"peer scene: equal-time {label}")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_dir / "peer-equal-time.png", dpi=80)
    plt.close(fig)


def equal_time(rows, renderer, seconds, key="rmse"):
    """`key` error of `renderer` at `seconds`, interpolated in log-log between runs."""
    rs = sorted((r["seconds"], r[key]) for r in rows if r["renderer"] == renderer)
    for (t0, e0), (t1, e1) in zip(rs, rs[1:]):
        if t0 <= seconds <= t1:
            f = math.log(seconds / t0) / math.log(t1 / t0)
            return math.exp(math.log(e0) + f * math.log(e1 / e0))
    return float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--ref-n", type=int, default=128)
    ap.add_argument("--ns", type=int, nargs="+", default=[1, 2, 4, 8, 16, 32])
    ap.add_argument("--samplers", nargs="+", default=["independent", "stratified", "sobol"])
    ap.add_argument("--scenes", nargs="+",
                    default=[str(p) for p in sorted((ROOT / "examples" / "seed").glob("*.ray"))]
                    + [str(PEERS / "chrome.ray")])
    ap.add_argument("--mitsuba", action="store_true")
    ap.add_argument("--mitsuba-spps", type=int, nargs="+", default=[4, 16, 36, 64, 144, 256])
    ap.add_argument("--mitsuba-ref-spp", type=int, default=4096)
    ap.add_argument("--mitsuba-samplers", nargs="+", default=["independent", "multijitter"])
    ap.add_argument("--mitsuba-integrators", nargs="+", default=["direct", "path"])
    ap.add_argument("--budgets", type=float, nargs="+", default=[0.5, 1, 2, 4, 8],
                    help="seconds for stochray --time in the Mitsuba comparison")
    ap.add_argument("--skip-study", action="store_true", help="only the Mitsuba comparison")
    ap.add_argument("--plot-only", action="store_true",
                    help="redraw the peer plot from OUT/mitsuba.csv, render nothing")
    ap.add_argument("--out", default=str(ROOT / "docs" / "images" / "quality"))
    args = ap.parse_args()

    out_dir = Path(args.out)
    if args.plot_only:
        with open(out_dir / "mitsuba.csv", newline="") as f:
            mrows = [dict(r, **{k: float(r[k]) for k in ("spp", "seconds", "rmse", "relmse", "flip")})
                     for r in csv.DictReader(f)]
        plot_peer(mrows, list(dict.fromkeys(r["renderer"] for r in mrows)), out_dir)
        return
    run(["cargo", "build", "--release", "-q"], cwd=ROOT)
    out_dir.mkdir(parents=True, exist_ok=True)
    CACHE.mkdir(parents=True, exist_ok=True)
    rows = []
    for scene in [] if args.skip_study else args.scenes:
        name = Path(scene).stem
        ref = reference(scene, args.res, args.ref_n)
        mask = None
        if name == "model1-spec30":
            mask, count = soft_shadow_mask(scene, args.res, CACHE / "soft-shadow-mask.png")
            print(f"soft-shadow mask: {count} pixels", file=sys.stderr)
        scene_rows = []
        for sampler in args.samplers:
            for n in args.ns:
                out = CACHE / f"{name}-{sampler}-{n}.exr"
                seconds = render(scene, out, n, args.res, sampler)
                d = diff(out, ref)
                scene_rows.append(dict(scene=name, sampler=sampler, spp=n * n, seconds=seconds, what="rmse", **d))
                if mask:
                    d = diff(out, ref, ["--mask", str(mask)])
                    scene_rows.append(dict(scene=name, sampler=sampler, spp=n * n, seconds=seconds,
                                           what="soft-shadow", **d))
                print(f"{name} {sampler} {n*n} spp: {seconds:.2f} s RMSE {d['rmse']:.4g}",
                      file=sys.stderr, flush=True)
        plot(name, scene_rows, out_dir, [("rmse", "-")] + ([("soft-shadow", "--")] if mask else []))
        rows += scene_rows

    if args.skip_study:
        args.ns = []
    with open(out_dir / "quality.csv", "w", newline="") if rows else open(os.devnull, "w") as f:
        w = csv.DictWriter(f, fieldnames=["scene", "what", "sampler", "spp", "seconds", "rmse", "relmse", "flip"])
        w.writeheader()
        w.writerows(rows)

    print(f"# {args.res}×{args.res}, reference {args.ref_n}×{args.ref_n} spp, "
          f"commit {run(['git', 'rev-parse', '--short', 'HEAD'], cwd=ROOT).stdout.strip()}")
    print()
    print("| scene | region | sampler | " + " | ".join(f"{n*n} spp" for n in args.ns) + " | slope |")
    print("|---|---|---|" + "---|" * len(args.ns) + "---|")
    for scene in dict.fromkeys(r["scene"] for r in rows):
        for what in dict.fromkeys(r["what"] for r in rows if r["scene"] == scene):
            for sampler in args.samplers:
                rs = [r for r in rows if (r["scene"], r["what"], r["sampler"]) == (scene, what, sampler)]
                fit = slope([r["spp"] for r in rs[1:]], [r["rmse"] for r in rs[1:]])
                cells = " | ".join(f"{r['rmse']:.3g}" for r in rs)
                print(f"| {scene} | {what} | {sampler} | {cells} | {fit:.2f} |")
    print()
    print("| scene | region | sampler | FLIP at " + " | ".join(f"{n*n}" for n in args.ns) + " |")
    print("|---|---|---|" + "---|" * len(args.ns))
    for r0 in [r for r in rows if r["spp"] == args.ns[0] * args.ns[0]]:
        rs = [r for r in rows if (r["scene"], r["what"], r["sampler"]) == (r0["scene"], r0["what"], r0["sampler"])]
        print(f"| {r0['scene']} | {r0['what']} | {r0['sampler']} | " + " | ".join(f"{r['flip']:.3g}" for r in rs) + " |")

    if args.mitsuba:
        mrows = mitsuba_comparison(args.mitsuba_spps, args.mitsuba_ref_spp, args.samplers,
                                   args.mitsuba_samplers, args.mitsuba_integrators, args.budgets)
        with open(out_dir / "mitsuba.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=["renderer", "spp", "seconds", "rmse", "relmse", "flip"])
            w.writeheader()
            w.writerows(mrows)
        print()
        print(f"Peer scene 512×512, each renderer against its own {args.mitsuba_ref_spp}-spp reference")
        print()
        print("| renderer | spp | wall s | RMSE | relative MSE | FLIP |")
        print("|---|---|---|---|---|---|")
        for r in mrows:
            print(f"| {r['renderer']} | {r['spp']:g} | {r['seconds']:.2f} | {r['rmse']:.4g} | {r['relmse']:.4g} | {r['flip']:.4g} |")
        renderers = list(dict.fromkeys(r["renderer"] for r in mrows))
        print()
        print("| at equal wall time | " + " | ".join(renderers) + " |")
        print("|---|" + "---|" * len(renderers))
        for key, label in [("rmse", "RMSE"), ("relmse", "relative MSE"), ("flip", "FLIP")]:
            for seconds in [1.0, 2.0, 4.0]:
                cells = " | ".join(f"{equal_time(mrows, r, seconds, key):.4g}" for r in renderers)
                print(f"| {label} at {seconds:g} s | {cells} |")
        plot_peer(mrows, renderers, out_dir)


if __name__ == "__main__":
    main()
