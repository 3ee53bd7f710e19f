"""Measures the figures of docs/DISTRIBUTED.md's cost model: the bytes of a film
part, the time to merge parts, the scene's transfer and load on a worker,
the per-task overhead of Dask, and the 1 -> 2 local workers speed-up.

    .venv-test/bin/python scripts/distributed_costs.py [SCENE] [--spp N] [--size W H]

Needs the package built (scripts/test.sh --python does) and dask installed.
Default scene: examples/tour.ray at 400x300, 49 spp (about 20 s on one core).
Each figure is the best of a few runs; the machine should be quiet.
"""

import argparse
import pathlib
import pickle
import time

import distributed as dask_distributed

import stochray
from stochray import distributed

REPOSITORY = pathlib.Path(__file__).resolve().parents[1]


def best_of(runs, work):
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        result = work()
        times.append(time.perf_counter() - start)
    return min(times), result


def spin(_=None):
    start = time.perf_counter()
    sum(range(3 * 10**7))
    return time.perf_counter() - start


def cores_free():
    """How many cores the machine gives right now: one CPU-bound process's
    time over the time two take side by side (2.0 on a quiet 2-core machine)."""
    import multiprocessing

    alone = spin()
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        start = time.perf_counter()
        pool.map(spin, range(2))
        together = time.perf_counter() - start
    return 2 * alone / together


def local_client(workers):
    cluster = dask_distributed.LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
    )
    return cluster, dask_distributed.Client(cluster)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("scene", nargs="?", default=str(REPOSITORY / "examples" / "tour.ray"))
    parser.add_argument("--spp", type=int, default=49)
    parser.add_argument("--size", type=int, nargs=2, default=(400, 300))
    parser.add_argument("--tile", type=int, default=64)
    parser.add_argument("--passes", type=int, default=1)
    parser.add_argument("--skip-speedup", action="store_true")
    args = parser.parse_args()
    options = dict(spp=args.spp, size=tuple(args.size), threads=1)
    scene = stochray.load(args.scene)
    width, height = args.size

    # A film part: bytes and pickle size of one tile, and of the whole frame.
    tile = scene.render_film(crop=(0, args.tile, 0, args.tile), sample_range=(0, 1), **options)
    whole_pass = scene.render_film(sample_range=(0, 1), **options)
    print(f"film of a {args.tile}x{args.tile} tile of the {width}x{height} frame: "
          f"{len(tile.to_bytes())} bytes, pickled {len(pickle.dumps(tile))}")
    encode, data = best_of(3, tile.to_bytes)
    decode, _ = best_of(3, lambda: stochray.Film(data))
    print(f"a tile's film to bytes (on the worker): {encode * 1000:.1f} ms, "
          f"from bytes (on the client): {decode * 1000:.1f} ms")
    print(f"film of the whole {width}x{height} frame: {len(whole_pass.to_bytes())} bytes")

    # Merge: the tiles of one pass of the frame.
    crops = [(x, min(x + args.tile, width), y, min(y + args.tile, height))
             for y in range(0, height, args.tile) for x in range(0, width, args.tile)]
    # (at 1 spp: a merge takes every sample of every pixel, and a part's bytes
    # do not grow with its samples)
    parts = [scene.render_film(crop=c, **{**options, "spp": 1}) for c in crops]
    merge_time, _ = best_of(3, lambda: stochray.merge(parts))
    unpickle_time, _ = best_of(3, lambda: [pickle.loads(pickle.dumps(p)) for p in parts])
    print(f"merge of {len(parts)} tiles: {merge_time * 1000:.1f} ms "
          f"({merge_time / len(parts) * 1000:.2f} ms per part); "
          f"pickle+unpickle all: {unpickle_time * 1000:.1f} ms")

    # The scene bundle: its bytes, and a worker's write + load + build.
    bundle = distributed._bundle(args.scene, scene, None, False)
    size = sum(len(data) for _, data in bundle.files)
    bundle_time, _ = best_of(3, lambda: distributed._bundle(args.scene, scene, None, False))
    distributed._SCENES.clear()
    load_time, _ = best_of(1, lambda: distributed._worker_scene(bundle).render_film(
        crop=(0, 1, 0, 1), sample_range=(0, 1), **options))
    print(f"scene bundle: {len(bundle.files)} files, {size} bytes, made in "
          f"{bundle_time * 1000:.1f} ms; written, loaded and built on a worker in "
          f"{load_time * 1000:.1f} ms")

    # The per-task overhead: one worker (so that a loaded machine does not
    # hide it), tasks that render a 4x4 crop of a 64x64 frame at 1 spp; the
    # wall time per task less the rendering's is what a task costs beyond
    # its work (Dask's round trip, the film's bytes both ways, the merge).
    cluster, client = local_client(1)
    try:
        tiny = dict(progress=False, spp=1, size=(64, 64), threads=1)
        distributed.render_film(args.scene, client, tile=32, **tiny)  # the worker loads the scene
        wall, _ = best_of(2, lambda: distributed.render_film(args.scene, client, tile=4, **tiny))
        tasks = (64 // 4) ** 2
        alone, _ = best_of(2, lambda: [scene.render_film(crop=c, spp=1, size=(64, 64), threads=1)
                                       for c in [(0, 4, 0, 4)] * tasks])
        print(f"{tasks} tasks of a 4x4 crop on 1 worker: {wall:.2f} s, their rendering "
              f"{alone:.2f} s: per-task overhead {(wall - alone) / tasks * 1000:.1f} ms")
        nothing, _ = best_of(2, lambda: client.gather(
            [client.submit(int, i, pure=False) for i in range(tasks)]))
        print(f"{tasks} empty Dask tasks on 1 worker: {nothing / tasks * 1000:.1f} ms each")
    finally:
        client.close()
        cluster.close()

    if args.skip_speedup:
        return
    # Speed-up: one render on one core, then 1 and 2 workers of one core each.
    print(f"cores free for the speed-up (2 on a quiet 2-core machine): {cores_free():.2f}")
    single, _ = best_of(1, lambda: scene.render_film(**options))
    print(f"single render (1 thread): {single:.1f} s")
    for workers in (1, 2):
        cluster, client = local_client(workers)
        try:
            seen = []
            wall, film = best_of(1, lambda: distributed.render_film(
                args.scene, client, tile=args.tile, passes=args.passes, progress=seen.append,
                **options))
            print(f"{workers} worker(s): {wall:.1f} s, {seen[-1].rays} rays "
                  f"(speed-up over the single render {single / wall:.2f})")
        finally:
            client.close()
            cluster.close()
    print(f"cores free after: {cores_free():.2f}")


if __name__ == "__main__":
    main()
