#!/usr/bin/env python3
"""Load time, peak memory and rays/s of stochray against triangle count
(BENCHMARKS.md, "Loading .ray triangle lists"):

    python3 scripts/mesh_scaling.py [STOCHRAY] [WORKDIR]

For 10k, 100k and 1M triangles it writes `scripts/mesh.py N` as a `.ray`;
for 10M, a binary PLY (its `.ray` would pass the 1 GB scene-file limit) read
by a 128x128 scene holding `mesh s m10000000.ply`. Each is rendered once by
`/usr/bin/time -f "%e %U %M" STOCHRAY render FILE -R 128 128 -S 1`. The table
goes to standard output as Markdown; with matplotlib, the plot goes to
docs/images/mesh-scaling.png. STOCHRAY defaults to target/release/stochray,
WORKDIR (where the meshes are written, some 1.5 GB) to a temporary folder."""
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
COUNTS = [10_000, 100_000, 1_000_000, 10_000_000]
PLY_FROM = 10_000_000

SCENE = """screen 128 128
eyep 0 -22 16
lookp 0 0 0
up 0 0 1
fov 40
light 1 directional 1 -1 2
surface s diffuse 0.8 0.7 0.5 specular 0.2 0.2 0.2 specpow 20
mesh s {mesh}
"""


def make_input(count, workdir):
    """The file to render for `count` triangles, written if missing."""
    if count >= PLY_FROM:
        mesh = os.path.join(workdir, "m%d.ply" % count)
        scene = os.path.join(workdir, "m%d-ply.ray" % count)
        if not os.path.exists(mesh):
            with open(mesh, "wb") as out:
                subprocess.run([sys.executable, os.path.join(HERE, "mesh.py"), str(count), "ply"],
                               stdout=out, check=True)
        with open(scene, "w") as out:
            out.write(SCENE.format(mesh=os.path.basename(mesh)))
        return scene, mesh
    scene = os.path.join(workdir, "m%d.ray" % count)
    if not os.path.exists(scene):
        with open(scene, "w") as out:
            subprocess.run([sys.executable, os.path.join(HERE, "mesh.py"), str(count)],
                           stdout=out, check=True)
    return scene, scene


def measure(stochray, scene):
    """(wall s, user s, peak MB, rays/s) of one render."""
    image = os.path.join(os.path.dirname(scene), "scaling.png")
    result = subprocess.run(
        ["/usr/bin/time", "-f", "%e %U %M", stochray, "render", scene,
         "-R", "128", "128", "-S", "1", "-o", image],
        capture_output=True, text=True, check=True)
    lines = result.stderr.strip().splitlines()
    wall, user, peak_kb = lines[-1].split()
    rays = re.search(r"\(([0-9.]+)(k|M)?rays/s\)", result.stderr)
    rate = float(rays.group(1)) * {"k": 1e3, "M": 1e6, None: 1.0}[rays.group(2)] if rays else 0.0
    return float(wall), float(user), int(peak_kb) / 1000.0, rate


def main():
    stochray = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target/release/stochray")
    workdir = sys.argv[2] if len(sys.argv) > 2 else tempfile.mkdtemp(prefix="mesh-scaling-")
    rows = []
    for count in COUNTS:
        scene, data = make_input(count, workdir)
        wall, user, peak, rate = measure(stochray, scene)
        rows.append((count, os.path.getsize(data), wall, user, peak, rate))
    print("| triangles | input | user s | wall s | peak RSS | peak per triangle | rays/s |")
    print("|---|---|---|---|---|---|---|")
    for count, size, wall, user, peak, rate in rows:
        kind = "binary PLY" if count >= PLY_FROM else "`.ray`"
        print("| %s | %s %.1f MB | %.2f | %.2f | %.1f MB | %.0f B | %.0fk |" % (
            "{:,}".format(count), kind, size / 1e6, user, wall, peak, peak * 1e6 / count, rate / 1e3))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("(matplotlib is not installed: no plot)", file=sys.stderr)
        return
    counts = [r[0] for r in rows]
    figure, (load, memory) = plt.subplots(1, 2, figsize=(9, 3.6))
    load.loglog(counts, [r[3] for r in rows], "o-", label="user CPU s (load, build, 16k rays)")
    load.set_xlabel("triangles")
    load.set_ylabel("seconds")
    load.legend(fontsize=8)
    memory.loglog(counts, [r[4] for r in rows], "o-", color="C1", label="peak RSS, MB")
    memory.loglog(counts, [c * 64 / 1e6 for c in counts], "--", color="gray",
                  label="64 B per triangle")
    memory.set_xlabel("triangles")
    memory.legend(fontsize=8)
    figure.suptitle("stochray render, 128x128, 1 spp (.ray to 1M, binary PLY at 10M)", fontsize=9)
    figure.tight_layout()
    out = os.path.join(ROOT, "docs", "images", "mesh-scaling.png")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    figure.savefig(out, dpi=100)
    print("plot: %s" % os.path.relpath(out, ROOT), file=sys.stderr)


if __name__ == "__main__":
    main()
