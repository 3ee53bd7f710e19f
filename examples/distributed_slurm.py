"""Render one heavy frame, or an animation, on a Slurm cluster with stochray.distributed.

Run it on the cluster's login node (it only schedules; the work runs in Slurm jobs):

    pip install "./python[distributed]" dask-jobqueue
    python examples/distributed_slurm.py scene.ray out.png --machines 20 --spp 1024
    python examples/distributed_slurm.py anim.ray out.png --machines 20 --frames 300

Each Slurm job is one Dask worker with one task thread, and each task renders
with every core of its node (stochray.distributed gives a task the node's
cores shared among the worker's threads). The scene's files travel with the
job unless --shared-fs says every node sees them (a cluster file system).
See docs/DISTRIBUTED.md.
"""

import argparse

from dask_jobqueue import SLURMCluster
from distributed import Client

from stochray import distributed


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("output")
    parser.add_argument("--machines", type=int, default=10, help="Slurm jobs (workers)")
    parser.add_argument("--cores", type=int, default=32, help="cores per node")
    parser.add_argument("--memory", default="16GB", help="memory per node")
    parser.add_argument("--partition", default=None, help="the Slurm partition (queue)")
    parser.add_argument("--walltime", default="02:00:00")
    parser.add_argument("--spp", type=int, default=None, help="samples per pixel, N*N")
    parser.add_argument("--tile", type=int, default=128)
    parser.add_argument("--passes", type=int, default=4)
    parser.add_argument("--frames", type=int, default=None, help="render frames 0..N-1")
    parser.add_argument("--shared-fs", action="store_true")
    args = parser.parse_args()

    cluster = SLURMCluster(
        queue=args.partition,
        cores=args.cores,
        processes=1,  # one worker process per node ...
        worker_extra_args=["--nthreads", "1"],  # ... running one task at a time on all cores
        memory=args.memory,
        walltime=args.walltime,
        job_extra_directives=["--requeue"],  # a pre-empted node comes back as a new worker
    )
    cluster.scale(jobs=args.machines)
    try:
        with Client(cluster) as client:
            client.wait_for_workers(1)  # start as soon as one node is up
            options = dict(tile=args.tile, passes=args.passes, shared_fs=args.shared_fs,
                           preview_image=args.output + ".preview.png", preview_every=30)
            if args.spp:
                options["spp"] = args.spp
            if args.frames:
                paths = distributed.render_frames(
                    args.scene, range(args.frames), args.output, client, **options
                )
                print(f"{len(paths)} frames: {paths[0]} .. {paths[-1]}")
            else:
                film = distributed.render_film(args.scene, client, **options)
                film.save(args.output)
                print(f"wrote {args.output}")
    finally:
        cluster.close()


if __name__ == "__main__":
    main()
