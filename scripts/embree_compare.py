#!/usr/bin/env python3
"""Runs Embree (PyPI's `embreex`, Embree 4) on the triangles and rays that
stochray's ray-query harness writes, on one thread, and prints both rays per
CPU-second and their ratio:

    python3 scripts/embree_compare.py            # runs the harness, then Embree
    python3 scripts/embree_compare.py --reuse    # Embree on the files already written

The harness is `cargo bench -p stochray --bench mesh_rays -- --write FOLDER`
(FOLDER: target/embree-compare). The first run makes a virtual environment in
target/embree-venv and installs `embreex` and `numpy` into it with pip.

One thread: the process is pinned to one CPU before Embree starts (its task
scheduler then makes one worker), and Embree's single-ray `rtcIntersect1` /
`rtcOccluded1` are called in a loop by embreex. Times are the process's CPU
seconds, the median of several runs; the hit counts of both are printed so a
disagreement shows.
"""
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / "target" / "embree-venv"
DATA = ROOT / "target" / "embree-compare"
RUNS = 5


def in_venv():
    """Re-runs this script inside the virtual environment, made if missing."""
    python = VENV / "bin" / "python"
    if Path(sys.prefix).resolve() == VENV.resolve():
        return
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "embreex", "numpy"], check=True)
    os.execv(str(python), [str(python), __file__] + sys.argv[1:])


def read_mesh(np, path):
    raw = path.read_bytes()
    n_vertices, n_triangles = np.frombuffer(raw, dtype="<u4", count=2)
    vertices = np.frombuffer(raw, dtype="<f4", count=3 * n_vertices, offset=8).reshape(-1, 3)
    indices = np.frombuffer(raw, dtype="<u4", count=3 * n_triangles, offset=8 + 12 * n_vertices)
    return np.ascontiguousarray(vertices), indices.reshape(-1, 3).astype(np.int32)


def read_rays(np, path):
    raw = path.read_bytes()
    (count,) = np.frombuffer(raw, dtype="<u4", count=1)
    origins = np.frombuffer(raw, dtype="<f4", count=3 * count, offset=4).reshape(-1, 3)
    dirs = np.frombuffer(raw, dtype="<f4", count=3 * count, offset=4 + 12 * count).reshape(-1, 3)
    return np.ascontiguousarray(origins), np.ascontiguousarray(dirs)


def cpu_timed(work):
    start = time.process_time()
    result = work()
    return result, time.process_time() - start


def main():
    in_venv()
    if "--reuse" not in sys.argv:
        subprocess.run(
            ["cargo", "bench", "-p", "stochray", "--bench", "mesh_rays", "--",
             "--write", str(DATA)],
            cwd=ROOT, check=True)
    # One CPU before Embree's task scheduler starts: its build uses one thread.
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    import numpy as np
    from embreex import mesh_construction, rtcore, rtcore_scene

    ours = {}
    for line in (DATA / "stochray.txt").read_text().splitlines():
        fields = line.split()
        if fields[0] == "build":
            ours[("build", fields[1])] = (float(fields[3]), float(fields[4]))
        else:
            ours[(fields[1], fields[2])] = (float(fields[3]), int(fields[4]), float(fields[5]))

    device = rtcore.EmbreeDevice()
    print("one thread; median of %d runs; rays per CPU-second (M); load average %.1f"
          % (RUNS, os.getloadavg()[0]))
    print("%-20s %-8s %10s %10s %7s   %s" % ("rays", "query", "stochray", "Embree", "ratio", "hits (ours / Embree)"))
    for name in ("terrain", "sphere"):
        vertices, indices = read_mesh(np, DATA / ("%s.mesh" % name))
        builds = []
        for _ in range(3):
            def build():
                scene = rtcore_scene.EmbreeScene(device)
                mesh_construction.TriangleMesh(scene, vertices, indices)
                # The build happens on the first query (rtcCommitScene).
                scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))
                return scene
            scene, seconds = cpu_timed(build)
            builds.append(seconds)
        our_build, our_bytes = ours[("build", name)]
        print("%s: %d triangles; build CPU-s: stochray %.3f (BVH %.1f B a triangle), Embree %.3f"
              % (name, len(indices), our_build, our_bytes, statistics.median(builds)))
        for rays_file in sorted(DATA.glob("%s-*.rays" % name)):
            set_name = rays_file.stem
            origins, dirs = read_rays(np, rays_file)
            for query, embree_query in (("closest", "INTERSECT"), ("any", "OCCLUDED")):
                rates, hits = [], None
                for _ in range(RUNS):
                    if embree_query == "INTERSECT":
                        result, seconds = cpu_timed(
                            lambda: scene.run(origins, dirs, query="DISTANCE"))
                        hits = int(np.count_nonzero(result < 1e36))
                    else:
                        result, seconds = cpu_timed(
                            lambda: scene.run(origins, dirs, query="OCCLUDED"))
                        hits = int(np.count_nonzero(result != -1))
                    rates.append(len(origins) / seconds)
                embree_rate = statistics.median(rates)
                our_rate, our_hits, _ = ours[(set_name, query)]
                print("%-20s %-8s %10.3f %10.3f %6.2fx   %d / %d"
                      % (set_name, query, our_rate * 1e-6, embree_rate * 1e-6,
                         our_rate / embree_rate, our_hits, hits))


if __name__ == "__main__":
    main()
