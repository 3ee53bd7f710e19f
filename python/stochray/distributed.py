"""stochray.distributed: one frame, or an animation, rendered on a Dask cluster.

    from stochray import distributed
    image = distributed.render("scene.ray", spp=64, tile=64, passes=4)
    distributed.render_frames("anim.ray", frames=range(300), output="out.png",
                              client="tcp://scheduler:8786")

A frame is split into crop tiles x sample passes; each part is one Dask task
that renders a `stochray.Film`, and the films are merged in a fixed order into
exactly the image one `stochray.render` makes (byte for byte, whatever the
order the parts finish in, the number of workers or the retries). Dask does
the scheduling: retries, rescheduling when a worker is lost, any cluster Dask
runs on (a laptop's LocalCluster, Slurm through dask-jobqueue, Kubernetes).

The scene is read on the client first, so a scene error raises at once (with
file:line:col) and nothing is sent or written. Its files (the scene, its
includes and every file its build reads) travel with the job unless
`shared_fs=True`; each worker writes them, with the layout they have on the
client, under `scene_folder(fingerprint)` (one path on every machine, since a
film's fingerprint names the folder its scene was read from), and loads and
builds the scene once for all its tasks (cached by the files' fingerprint).

Needs the optional dependency: `pip install "./python[distributed]"`.
See docs/DISTRIBUTED.md.
"""

from __future__ import annotations

import argparse
import contextlib
import concurrent.futures
import dataclasses
import hashlib
import math
import os
import pathlib
import sys
import tempfile
import threading
import time
import uuid
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

import stochray

try:
    import dask
    import distributed as dask_distributed
    from distributed.comm.core import CommClosedError
except ImportError as error:  # pragma: no cover - the message is the point
    raise ImportError(
        "stochray.distributed needs Dask: pip install 'dask[distributed]' "
        "(or the package's extra: pip install './python[distributed]')"
    ) from error

__all__ = [
    "JobProgress",
    "PartFailed",
    "WorkerError",
    "numbered_output",
    "render",
    "render_film",
    "render_frames",
    "scene_folder",
    "main",
]

# Options whose renders do not split into exact parts: a converging render
# spends its samples where the whole image needs them, and a window is a part
# of the frame (a merge takes parts that cover all of it).
_UNSPLITTABLE = ("time", "target_error", "mean_spp", "max_spp", "window")

DEFAULT_TILE = 64
"""Tile edge in pixels when `tile` is not given."""

# The command line's limits on -N and -A (`stochray render`'s: a day of film
# at 24 frames a second); more frames is a typing slip, and a list of 10^9
# frames filled the memory before anything was sent.
_MAX_FRAMES = 24 * 3600 * 24
# A local cluster of more worker processes than this is a typing slip too
# (--local -1 waited 30 s for workers and printed Dask's traceback).
_MAX_LOCAL_WORKERS = 4096


class PartFailed(RuntimeError):
    """A part of the job failed on every attempt; the message names the frame,
    the tile, the samples and the worker's error."""


class WorkerError(RuntimeError):
    """An error a part raised on a worker: the worker's address, the error's
    type and its message."""


@dataclasses.dataclass(frozen=True)
class Part:
    """One task: a crop of one frame and a range of each pixel's samples."""

    frame: Optional[int]
    tile: int
    crop: Tuple[int, int, int, int]
    sample_range: Tuple[int, int]

    @property
    def samples(self) -> int:
        x0, x1, y0, y1 = self.crop
        return (x1 - x0) * (y1 - y0) * (self.sample_range[1] - self.sample_range[0])

    def describe(self) -> str:
        x0, x1, y0, y1 = self.crop
        frame = "" if self.frame is None else f"frame {self.frame}, "
        s0, s1 = self.sample_range
        return f"{frame}tile {self.tile} (x {x0}..{x1}, y {y0}..{y1}), samples {s0}..{s1}"


@dataclasses.dataclass
class JobProgress:
    """The whole job so far, given to a `progress` callable after every part
    and at least once a second."""

    parts_done: int
    parts_total: int
    samples_done: int
    samples_total: int
    rays: int
    elapsed: float

    @property
    def rays_per_second(self) -> float:
        return self.rays / self.elapsed if self.elapsed > 0 else 0.0

    @property
    def eta(self) -> Optional[float]:
        """Seconds left at the pace so far (None before the first part)."""
        if self.samples_done == 0:
            return None
        return self.elapsed * (self.samples_total - self.samples_done) / self.samples_done

    def line(self) -> str:
        eta = "?" if self.eta is None else f"{self.eta:.0f} s"
        return (
            f"stochray: {self.parts_done}/{self.parts_total} parts, "
            f"{_si(self.samples_done)}/{_si(self.samples_total)} samples, "
            f"{_si(self.rays_per_second)}rays/s, {self.elapsed:.0f} s, ETA {eta}"
        )


def _si(value: float) -> str:
    for unit, scale in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if value >= scale:
            return f"{value / scale:.1f} {unit}"
    return f"{value:.0f} "


# ----- the scene as it travels -----------------------------------------------


@dataclasses.dataclass(frozen=True)
class SceneBundle:
    """What a worker needs to load the scene: its fingerprint (the cache key),
    the scene's path (relative to the bundle's root when files travel), or its
    text, the macros, and the files' bytes (None with a shared file system)."""

    fingerprint: str
    scene: str
    is_text: bool
    defines: Tuple[Tuple[str, str], ...]
    files: Optional[Tuple[Tuple[str, bytes], ...]]


def _bundle(scene: Any, loaded: stochray.Scene, defines, shared_fs: bool) -> SceneBundle:
    """The bundle of `scene` (a path or text), read and checked as `loaded`."""
    define_pairs = tuple(_define_pairs(defines))
    is_text = isinstance(scene, str) and "\n" in scene
    digest = hashlib.sha256(repr((is_text, define_pairs)).encode())
    if is_text:
        digest.update(scene.encode())
    paths = [pathlib.Path(p).resolve() for p in list(loaded.sources) + list(loaded.data_files)]
    paths = list(dict.fromkeys(paths))
    if shared_fs:
        # The same paths on every machine: the files' sizes and times stand
        # for their bytes in the fingerprint.
        for p in paths:
            stat = p.stat()
            digest.update(f"{p}:{stat.st_size}:{stat.st_mtime_ns}:".encode())
        scene_name = scene if is_text else str(pathlib.Path(scene).resolve())
        return SceneBundle(digest.hexdigest()[:32], scene_name, is_text, define_pairs, None)
    # Text names its files relative to the current folder: it travels as a
    # file there, beside its includes.
    here = pathlib.Path.cwd().resolve()
    scene_path = here / "scene.ray" if is_text else pathlib.Path(scene).resolve()
    root = pathlib.Path(os.path.commonpath([p.parent for p in paths + [scene_path]]))
    files = [(str(p.relative_to(root)), p.read_bytes()) for p in paths]
    if is_text:
        files.insert(0, (str(scene_path.relative_to(root)), scene.encode()))
    for name, data in files:
        digest.update(f"{name}:{len(data)}:".encode())
        digest.update(data)
    return SceneBundle(
        digest.hexdigest()[:32],
        str(scene_path.relative_to(root)),
        False,
        define_pairs,
        tuple(files),
    )


def _define_pairs(defines) -> List[Tuple[str, str]]:
    if defines is None:
        return []
    if isinstance(defines, dict):
        return [(str(k), str(v)) for k, v in defines.items()]
    pairs = []
    for definition in defines:
        name, _, value = str(definition).partition("=")
        pairs.append((name, value if "=" in str(definition) else "1"))
    return pairs


# A worker's loaded scenes, by fingerprint. A few are kept: a worker serves
# one job at a time, mostly.
_SCENES: Dict[str, stochray.Scene] = {}
_SCENE_ORDER: List[str] = []
_SCENES_KEPT = 4
_SCENES_LOCK = threading.Lock()
_LOADS: Dict[str, int] = {}
"""How often this process loaded each fingerprint's scene (the tests check
that the cache keeps it to once)."""


def scene_folder(fingerprint: str) -> pathlib.Path:
    """Where workers write the files of the scene with `fingerprint`: the
    same path on every machine, because a film records the paths of the
    files it was rendered from (its fingerprint, which parts must share to
    merge, is taken from their contents). Files
    are left there for the worker's later builds (a new frame reads its
    textures again); $STOCHRAY_SCENE_FOLDER moves them."""
    base = os.environ.get("STOCHRAY_SCENE_FOLDER")
    if not base:
        user = os.getuid() if hasattr(os, "getuid") else "user"
        root = "/tmp" if os.name == "posix" else tempfile.gettempdir()
        base = os.path.join(root, f"stochray-scenes-{user}")
    return pathlib.Path(base, fingerprint)


class BundleError(ValueError):
    """A bundle a worker refuses: a file name that would land outside its
    scene folder, names that collide, a fingerprint that is no folder name."""


def _checked_names(bundle: SceneBundle) -> List[Tuple[pathlib.PurePosixPath, bytes]]:
    """The bundle's files as relative paths that stay under the scene folder.
    A bundle is data from the client: an absolute name, a `..`, an empty or
    NUL-holding name, the same name twice or a file where another's folder
    goes would have a worker write outside the folder, or over one of its
    own files, so each refuses the whole bundle before writing anything."""
    fingerprint = bundle.fingerprint
    if not (isinstance(fingerprint, str) and len(fingerprint) == 32
            and all(c in "0123456789abcdef" for c in fingerprint)):
        raise BundleError(f"bundle fingerprint {fingerprint!r} is not 32 hex digits")
    checked: List[Tuple[pathlib.PurePosixPath, bytes]] = []
    seen: Dict[Tuple[str, ...], str] = {}
    for name, data in bundle.files or ():
        if not isinstance(name, str) or not isinstance(data, bytes):
            raise BundleError(f"bundle file {name!r}: a name and bytes are expected")
        path = pathlib.PurePosixPath(name.replace("\\", "/"))
        parts = path.parts
        if (not name or "\0" in name or path.is_absolute()
                or pathlib.PureWindowsPath(name).drive
                or any(part in ("..", "") for part in parts) or not parts
                or parts == (".",)):
            raise BundleError(f"bundle file {name!r} lies outside the scene folder")
        parts = tuple(part for part in parts if part != ".")
        if parts in seen:
            raise BundleError(f"bundle files {seen[parts]!r} and {name!r} are one file")
        seen[parts] = name
        checked.append((pathlib.PurePosixPath(*parts), data))
    for parts, name in seen.items():
        for cut in range(1, len(parts)):
            if parts[:cut] in seen:
                raise BundleError(
                    f"bundle file {seen[parts[:cut]]!r} is also the folder of {name!r}"
                )
    if bundle.files is not None and not bundle.is_text:
        scene = tuple(part for part in pathlib.PurePosixPath(bundle.scene).parts if part != ".")
        if scene not in seen:
            raise BundleError(f"bundle scene {bundle.scene!r} is none of its files")
    return checked


def _private_folder(base: pathlib.Path) -> None:
    """Makes `base` (the scene folders' root) if need be, and refuses one
    that another user could write into: in a shared /tmp, a folder made
    first by someone else could hold links that send our writes elsewhere."""
    base.mkdir(mode=0o700, parents=True, exist_ok=True)
    info = os.lstat(base)
    if not os.path.isdir(base) or os.path.islink(base):
        raise BundleError(f"the scene folder {base} is not a folder")
    if hasattr(os, "getuid") and (info.st_uid != os.getuid() or info.st_mode & 0o022):
        raise BundleError(
            f"the scene folder {base} belongs to another user or others may write in it; "
            "remove it or set $STOCHRAY_SCENE_FOLDER"
        )


def _write_files(folder: pathlib.Path, files) -> None:
    """Writes the bundle's files under `folder`, each atomically (workers on
    one machine write the same files at the same time); `files` are
    `_checked_names`'s. A path that leads outside `folder` through a link
    is refused."""
    root = folder.resolve()
    for name, data in files:
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.parent.resolve().is_relative_to(root) or path.is_symlink():
            raise BundleError(f"bundle file {str(name)!r} leads outside the scene folder")
        if path.is_file() and path.stat().st_size == len(data) and path.read_bytes() == data:
            continue
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=".part-")
        with os.fdopen(handle, "wb") as out:
            out.write(data)
        os.replace(temporary, path)


def _worker_scene(bundle: SceneBundle) -> stochray.Scene:
    """The bundle's scene, loaded once per worker process."""
    with _SCENES_LOCK:
        scene = _SCENES.get(bundle.fingerprint)
        if scene is not None:
            return scene
        source: Any = bundle.scene
        if bundle.files is not None:
            files = _checked_names(bundle)
            folder = scene_folder(bundle.fingerprint)
            _private_folder(folder.parent)
            _write_files(folder, files)
            if not bundle.is_text:
                source = str(folder / bundle.scene)
        scene = stochray.load(source, defines=[f"{n}={v}" for n, v in bundle.defines])
        _LOADS[bundle.fingerprint] = _LOADS.get(bundle.fingerprint, 0) + 1
        _SCENES[bundle.fingerprint] = scene
        _SCENE_ORDER.append(bundle.fingerprint)
        while len(_SCENE_ORDER) > _SCENES_KEPT:
            _SCENES.pop(_SCENE_ORDER.pop(0), None)
        return scene


def _render_part(bundle: SceneBundle, part: Part, options: Dict[str, Any]):
    """The task: renders one part on a worker; returns (film, rays, seconds)."""
    start = time.perf_counter()
    options = dict(options)
    if options.get("threads") is None:
        # Every core of the machine, shared among the worker's task threads.
        worker = dask_distributed.get_worker()
        options["threads"] = max(1, (os.cpu_count() or 1) // max(1, worker.state.nthreads))
    if part.frame is not None:
        options["frame"] = part.frame
    try:
        film = _worker_scene(bundle).render_film(
            crop=part.crop, sample_range=part.sample_range, **options
        )
    except Exception as error:
        address = dask_distributed.get_worker().address
        raise WorkerError(f"on {address}: {type(error).__name__}: {error}") from error
    return film, film.rays, time.perf_counter() - start


# ----- splitting and merging --------------------------------------------------


def _tiles(region: Tuple[int, int, int, int], tile) -> List[Tuple[int, int, int, int]]:
    x0, x1, y0, y1 = region
    tw, th = (tile, tile) if isinstance(tile, int) else tile
    if tw <= 0 or th <= 0:
        raise ValueError(f"tile {tile} must be positive")
    return [
        (x, min(x + tw, x1), y, min(y + th, y1))
        for y in range(y0, y1, th)
        for x in range(x0, x1, tw)
    ]


def _passes(samples: int, passes: int) -> List[Tuple[int, int]]:
    if passes <= 0:
        raise ValueError(f"passes {passes} must be positive")
    passes = min(passes, samples)
    return [(samples * i // passes, samples * (i + 1) // passes) for i in range(passes)]


def _preview_image(shape, region, finished: Dict[Part, "stochray.Film"]) -> np.ndarray:
    """What has finished: each tile's finished passes merged (one pass alone
    where they do not merge), missing tiles black."""
    image = np.zeros(shape, dtype=np.float32)
    by_tile: Dict[int, List[Tuple[Part, stochray.Film]]] = {}
    for part, film in finished.items():
        by_tile.setdefault(part.tile, []).append((part, film))
    for parts in by_tile.values():
        parts.sort(key=lambda pf: pf[0].sample_range)
        films = [film for _, film in parts]
        try:
            pixels = _merge_passes(films).image()
        except ValueError:
            pixels = films[0].image()
        x0, x1, y0, y1 = parts[0][0].crop
        rx0, _, ry0, _ = region
        image[y0 - ry0 : y1 - ry0, x0 - rx0 : x1 - rx0] = pixels
    return image


def _merge_passes(films: Sequence["stochray.Film"]) -> "stochray.Film":
    return films[0] if len(films) == 1 else stochray.merge(list(films))


# ----- the job ----------------------------------------------------------------


@dataclasses.dataclass
class _Frame:
    frame: Optional[int]
    parts: List[Part]
    shape: Tuple[int, int, int]
    region: Tuple[int, int, int, int]


class _Job:
    """Submits the parts of some frames, follows them and merges each frame."""

    def __init__(self, client, bundle, options, retries, progress, preview, preview_every):
        self.client = client
        self.options = options
        self.retries = retries
        self.progress = progress
        self.preview = preview
        self.preview_every = preview_every
        self.bundle = bundle
        # On every worker: a part whose worker dies must still find the scene
        # on the others (data scattered to one worker is lost with it, and
        # the parts that need it are cancelled).
        self.bundle_future = client.scatter(bundle, hash=False, broadcast=True)
        self.token = uuid.uuid4().hex[:8]
        self.resubmitted: Dict[Part, int] = {}

    def _submit(self, frame: _Frame, part: Part):
        attempt = self.resubmitted.get(part, 0)
        key = f"stochray-{self.token}-f{frame.frame}-t{part.tile}-s{part.sample_range[0]}"
        if attempt:
            key += f"-again{attempt}"
        return self.client.submit(
            _render_part,
            self.bundle_future,
            part,
            self.options,
            key=key,
            retries=self.retries,
            pure=False,
        )

    def _submit_again(self, frame: _Frame, part: Part):
        """A part the scheduler cancelled (its scene data was lost with the
        workers that held it): scatter the scene again if need be and submit
        the part once more, at most `retries` times."""
        attempt = self.resubmitted.get(part, 0) + 1
        if attempt > max(self.retries, 1):
            raise PartFailed(f"{part.describe()} was cancelled by the scheduler {attempt} times")
        self.resubmitted[part] = attempt
        if self.bundle_future.status != "finished":
            self.bundle_future = self.client.scatter(self.bundle, hash=False, broadcast=True)
        return self._submit(frame, part)

    def run(self, frames: List[_Frame], on_frame: Callable[[_Frame, "stochray.Film"], None]):
        futures = {}
        for frame in frames:
            for part in frame.parts:
                futures[self._submit(frame, part)] = part
        finished: Dict[Part, stochray.Film] = {}
        left = {id(frame): len(frame.parts) for frame in frames}
        frame_of = {part: frame for frame in frames for part in frame.parts}
        total = JobProgress(0, len(futures), 0, sum(p.samples for p in futures.values()), 0, 0.0)
        start = last_report = last_preview = time.monotonic()
        completed = dask_distributed.as_completed(list(futures))
        try:
            while futures:
                done = completed.next_batch(block=False)
                if not done:
                    time.sleep(0.1)
                for future in done:
                    part = futures[future]
                    if future.status == "error":
                        raise self._failure(part, future)
                    if future.status == "cancelled":
                        del futures[future]
                        again = self._submit_again(frame_of[part], part)
                        futures[again] = part
                        completed.add(again)
                        continue
                    if future.status != "finished":
                        # Its result was lost with its worker after it was
                        # done; the scheduler computes it again.
                        completed.add(future)
                        continue
                    try:
                        film, rays, _ = future.result()
                    except concurrent.futures.CancelledError:
                        # Cancelled between the status and the result.
                        del futures[future]
                        again = self._submit_again(frame_of[part], part)
                        futures[again] = part
                        completed.add(again)
                        continue
                    # The worker may drop its copy now.
                    del futures[future]
                    future.release()
                    finished[part] = film
                    total.parts_done += 1
                    total.samples_done += part.samples
                    total.rays += rays
                    frame = frame_of[part]
                    left[id(frame)] -= 1
                    if left[id(frame)] == 0:
                        # A fixed order, whatever the order of completion.
                        films = [finished.pop(p) for p in frame.parts]
                        on_frame(frame, _merge_passes(films))
                now = time.monotonic()
                total.elapsed = now - start
                if done or now - last_report >= 1.0:
                    last_report = now
                    if self.progress is not None:
                        self.progress(total)
                if self.preview and futures and now - last_preview >= self.preview_every:
                    last_preview = now
                    self._write_preview(frames, finished, left)
        finally:
            # Whatever is left when the job stops (a failure, Ctrl-C).
            self.client.cancel(list(futures) + [self.bundle_future])

    def _failure(self, part: Part, future) -> PartFailed:
        error = future.exception()
        # A WorkerError names its worker; Dask's KilledWorker names the last.
        what = str(error) if isinstance(error, WorkerError) else f"{type(error).__name__}: {error}"
        return PartFailed(f"{part.describe()} failed after {self.retries} retries: {what}")

    def _write_preview(self, frames: List[_Frame], finished, left) -> None:
        # The first frame not yet written.
        frame = next(f for f in frames if left[id(f)] > 0)
        mine = {p: f for p, f in finished.items() if p.frame == frame.frame and p in frame.parts}
        image = _preview_image(frame.shape, frame.region, mine)
        stochray.write_image(self.preview, image)
        missing = left[id(frame)]
        print(
            f"stochray: preview {self.preview}: {missing} of {len(frame.parts)} parts "
            f"({100 * missing / len(frame.parts):.0f}%) missing, black",
            file=sys.stderr,
        )


def _terminal_progress(quiet: bool):
    """Prints the job's progress on stderr: one line redrawn on a terminal,
    else (a log) a line every 10 seconds and the last."""
    if quiet:
        return None
    tty = sys.stderr.isatty()
    printed = [-math.inf]

    def show(progress: JobProgress) -> None:
        last = progress.parts_done == progress.parts_total
        if tty:
            print("\r" + progress.line(), end="\n" if last else "", file=sys.stderr, flush=True)
        elif last or progress.elapsed - printed[0] >= 10:
            printed[0] = progress.elapsed
            print(progress.line(), file=sys.stderr, flush=True)

    return show


@contextlib.contextmanager
def _client(client, workers: Optional[int], retries: int):
    """The given client, a client of the scheduler at the given address, or a
    new LocalCluster's (shut down at the end)."""
    if isinstance(client, dask_distributed.Client):
        yield client
        return
    if client is not None:
        with dask_distributed.Client(client) as connected:
            yield connected
        return
    # A worker lost while running a part counts against the part's
    # allowed failures (a scheduler setting), an error in it against retries.
    with dask.config.set({"distributed.scheduler.allowed-failures": retries}):
        cluster = dask_distributed.LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            # Any free port: two jobs at once each warned that 8787 was taken.
            dashboard_address=":0",
        )
    try:
        with dask_distributed.Client(cluster) as local:
            yield local
    finally:
        cluster.close()


def _check(scene, defines, options) -> Tuple[stochray.Scene, stochray.Film]:
    """Reads the scene on the client (a scene error raises here, with
    file:line:col, before anything is sent) and renders one sample of one
    pixel with the options (a bad option raises here too); the film tells the
    frame's size and samples with the options."""
    for name in _UNSPLITTABLE:
        if options.get(name) is not None:
            raise ValueError(
                f"stochray.distributed does not split a render with '{name}' "
                "(a converging render places its samples by the whole image; "
                "a window is a part of the frame)"
            )
    for name in ("crop", "sample_range"):
        if name in options:
            raise TypeError(
                f"'{name}' is set by stochray.distributed (tile= and passes=); "
                "a merge takes parts that cover the whole frame"
            )
    if isinstance(scene, stochray.Scene):
        raise TypeError(
            "stochray.distributed takes a scene's path or text (workers read it again), "
            "not a loaded Scene"
        )
    loaded = stochray.load(scene, defines=defines)
    probe = loaded.render_film(crop=(0, 1, 0, 1), sample_range=(0, 1), **options)
    return loaded, probe


def _frame_plan(probe, frame, tile, passes) -> _Frame:
    # The whole frame: a merge takes parts that cover it all.
    region = (0, probe.width, 0, probe.height)
    tile = tile or DEFAULT_TILE
    samples = probe.samples_per_axis**2
    ranges = _passes(samples, passes)
    parts = [
        Part(frame, index, crop, sample_range)
        for index, crop in enumerate(_tiles(region, tile))
        for sample_range in ranges
    ]
    return _Frame(frame, parts, (probe.height, probe.width, 3), region)


def render_film(
    scene,
    client=None,
    *,
    tile=None,
    passes: int = 1,
    retries: int = 2,
    defines=None,
    workers: Optional[int] = None,
    shared_fs: bool = False,
    progress: Any = True,
    preview_image: Optional[os.PathLike] = None,
    preview_every: float = 10.0,
    **render_options,
) -> "stochray.Film":
    """Renders one frame on a Dask cluster; returns its `Film`, exactly the
    film `stochray.render_film(scene, **render_options)` returns.

    scene: a path or `.ray` text (not a loaded Scene: workers read it again).
    client: a `distributed.Client`, a scheduler's address ("tcp://host:8786"),
      or None for a new LocalCluster of `workers` processes (default one per
      core) x 1 thread, shut down at the end.
    tile: the tiles' edge in pixels, an int or (width, height) (default 64);
    passes: how many ranges each pixel's N*N samples are split into; the job
      has tiles x passes tasks.
    retries: how often a failed part is run again (Dask's retries for an error
      in it, the scheduler's allowed-failures for a lost worker on a cluster
      this call starts) before the job fails with `PartFailed`.
    shared_fs: True when every worker sees the scene's files at the same
      path; otherwise the files travel with the job.
    progress: True prints the whole job's progress on stderr, False nothing,
      a callable gets a `JobProgress` after each part and once a second.
    preview_image: a path where an image of what has finished so far (missing
      tiles black) is written every `preview_every` seconds.
    render_options: `stochray.render`'s keywords (spp, size, seed, threads,
      sampler, filter, ...); `threads` defaults to the worker machine's cores
      shared among its Dask threads.
    """
    [film] = _render_frames_films(
        scene, client, [None], tile, passes, retries, defines, workers,
        shared_fs, progress, preview_image, preview_every, render_options, None,
    )
    return film


def render(scene, client=None, **options) -> np.ndarray:
    """Renders one frame on a Dask cluster: the image (float32, (height,
    width, 3), linear) `stochray.render(scene, **options)` gives, byte for
    byte. Takes `render_film`'s arguments."""
    return render_film(scene, client, **options).image()


def numbered_output(output: os.PathLike, frame: int) -> pathlib.Path:
    """The command line's name of frame `frame` of `output`: out.png and 7
    give out.0007.png (a name without extension gets the number at its end)."""
    path = pathlib.Path(output)
    name = f"{path.stem}.{frame:04}{path.suffix}" if path.suffix else f"{path.name}.{frame:04}"
    return path.with_name(name)


def render_frames(
    scene,
    frames: Iterable[int],
    output: os.PathLike,
    client=None,
    *,
    tile=None,
    passes: int = 1,
    retries: int = 2,
    defines=None,
    workers: Optional[int] = None,
    shared_fs: bool = False,
    progress: Any = True,
    preview_image: Optional[os.PathLike] = None,
    preview_every: float = 10.0,
    gamma: float = 1.0,
    **render_options,
) -> List[pathlib.Path]:
    """Renders the animation's `frames` on a Dask cluster, each written as the
    command line names it (`out.png` -> `out.0007.png` for frame 7) as soon
    as all its parts are in; returns the paths. Without `tile`, one task per
    frame and pass; the other arguments are `render_film`'s, and `gamma` the
    8-bit images' (as `stochray.write_image`'s)."""
    frames = list(frames)
    if not frames:
        raise ValueError("no frames to render")
    why = _unwritable_image(numbered_output(output, frames[0]))
    if why is not None:
        raise ValueError(why)
    written: Dict[int, pathlib.Path] = {}

    def write(frame: _Frame, film) -> None:
        path = numbered_output(output, frame.frame)
        stochray.write_image(path, film.image(), gamma=gamma)
        written[frame.frame] = path

    _render_frames_films(
        scene, client, frames, tile, passes, retries, defines, workers,
        shared_fs, progress, preview_image, preview_every, render_options, write,
    )
    return [written[frame] for frame in frames]


def _render_frames_films(
    scene, client, frames, tile, passes, retries, defines, workers,
    shared_fs, progress, preview_image, preview_every, options, on_frame,
):
    if retries < 0:
        raise ValueError(f"retries {retries} must be 0 or more")
    if workers is not None and workers < 1:
        raise ValueError(f"workers {workers} must be 1 or more")
    why = _unwritable_image(preview_image) if preview_image else None
    if why is not None:
        raise ValueError(why)
    first = {**options, "frame": frames[0]} if frames[0] is not None else options
    loaded, probe = _check(scene, defines, first)
    if frames[0] is not None and tile is None:
        tile = (probe.width, probe.height)
    plans = [_frame_plan(probe, frame, tile, passes) for frame in frames]
    bundle = _bundle(scene, loaded, defines, shared_fs)
    if progress is True or progress is False:
        progress = _terminal_progress(quiet=not progress)
    films: List[stochray.Film] = []
    with _client(client, workers, retries) as connected:
        job = _Job(connected, bundle, options, retries, progress, preview_image, preview_every)
        job.run(plans, on_frame or (lambda frame, film: films.append(film)))
    return films


# ----- the command line -------------------------------------------------------


def _arguments() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m stochray.distributed",
        description="Render a scene on a Dask cluster: its tiles x sample passes are tasks, "
        "merged into exactly the image `stochray render` writes.",
    )
    parser.add_argument("scene", help="the scene file (.ray)")
    parser.add_argument("-o", "--output", required=True, help="output image (.png, .exr, ...)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, tcp://host:8786")
    where.add_argument("--local", metavar="N", type=int, help="a local cluster of N workers")
    parser.add_argument("--tile", type=int, default=None, help=f"tile edge in pixels ({DEFAULT_TILE})")
    parser.add_argument("--passes", type=int, default=1, help="sample passes per tile (1)")
    parser.add_argument("--retries", type=int, default=2, help="retries of a failed part (2)")
    parser.add_argument("--shared-fs", action="store_true",
                        help="workers see the scene's files at the same path (nothing is sent)")
    parser.add_argument("--preview-image", metavar="FILE",
                        help="write what has finished to FILE every --preview-every seconds")
    parser.add_argument("--preview-every", type=float, default=10.0, metavar="SECONDS")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress")
    # The command line's render options (`stochray render --help`).
    parser.add_argument("-S", "--samples", type=int, metavar="N", help="N x N samples per pixel")
    parser.add_argument("-R", "--resolution", type=int, nargs=2, metavar=("X", "Y"))
    parser.add_argument("-D", "--maxdepth", type=int, metavar="DEPTH")
    parser.add_argument("-p", "--preview", dest="one_sample", action="store_true",
                        help="preview: one centred sample per pixel")
    parser.add_argument("-n", "--no-shadows", action="store_true")
    parser.add_argument("-G", "--gamma", type=float, default=1.0)
    parser.add_argument("--threads", type=int, help="threads per task (default: the worker's share)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sampler", choices=["stratified", "independent", "sobol"])
    parser.add_argument("--light-samples", type=int, metavar="K")
    parser.add_argument("--filter", choices=["box", "gaussian", "mitchell"])
    parser.add_argument("-g", dest="gaussian", action="store_true", help="the Gaussian filter")
    parser.add_argument("--filter-width", type=float, metavar="W")
    parser.add_argument("--texture-filter", choices=["nearest", "bilinear", "trilinear", "ewa"])
    parser.add_argument("-l", dest="left_eye", action="store_true")
    parser.add_argument("-r", dest="right_eye", action="store_true")
    parser.add_argument("-E", dest="eyesep", type=float, metavar="SEP")
    parser.add_argument("--define", action="append", default=[], metavar="NAME[=VALUE]")
    parser.add_argument("-N", "--frames", type=int, metavar="N", help="render N frames")
    parser.add_argument("-A", "--first-frame", type=int, default=0, metavar="FRAME")
    parser.add_argument("-f", "--force", action="store_true",
                        help="write over frames (out.0001.png) that exist already")
    return parser


def render_options_of(args: argparse.Namespace) -> Dict[str, Any]:
    """`stochray.render`'s keywords for the command line's options."""
    options: Dict[str, Any] = {
        "spp": args.samples**2 if args.samples else None,
        "size": tuple(args.resolution) if args.resolution else None,
        "max_depth": args.maxdepth,
        "preview": args.one_sample or None,
        "shadows": False if args.no_shadows else None,
        "threads": args.threads,
        "seed": args.seed,
        "sampler": args.sampler,
        "light_samples": args.light_samples,
        "filter": "gaussian" if args.gaussian else args.filter,
        "filter_width": args.filter_width,
        "texture_filter": args.texture_filter,
        "eye": "left" if args.left_eye else "right" if args.right_eye else None,
        "eye_separation": args.eyesep,
    }
    return {name: value for name, value in options.items() if value is not None}


def _same_file(a: pathlib.Path, b: pathlib.Path) -> bool:
    if a.resolve() == b.resolve():
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _output_over_an_input(scene, defines, output, frames, preview) -> Optional[str]:
    """What the command line would write over one of the files the scene
    reads (its texture as `-o`, say), as a message; None when nothing. A
    scene that does not load is left for the render to report."""
    try:
        loaded = stochray.load(scene, defines=defines)
    except Exception:  # noqa: BLE001 - reported, with its place, by the render
        return None
    inputs = [pathlib.Path(p) for p in list(loaded.sources) + list(loaded.data_files)]
    written = [("preview image", pathlib.Path(preview))] if preview else []
    output = pathlib.Path(output)
    if frames is None:
        written.append(("output", output))
    else:
        # The frames an input could be, found from its name, not from a
        # list of every frame's.
        for path in inputs:
            name, stem, suffix = path.name, output.stem, output.suffix
            digits = name[len(stem) + 1 : len(name) - len(suffix)] if suffix else name[len(stem) + 1 :]
            if (name.startswith(stem + ".") and name.endswith(suffix) and digits.isdigit()
                    and int(digits) in frames):
                written.append((f"frame {int(digits)}", numbered_output(output, int(digits))))
    for what, out in written:
        for path in inputs:
            if _same_file(out, path):
                return f"the {what} {out} would be written over {path}, which the scene reads"
    return None


def _unwritable_image(output: os.PathLike) -> Optional[str]:
    """Why an image cannot be written at `output`, as a message, or None:
    found before the work by writing a 1x1 image of the same extension
    beside it (the writer's own check of the format and the folder), since
    the job's images are written only when its parts are in (a name without
    an extension, a folder or a FIFO failed after the whole render)."""
    path = pathlib.Path(output)
    if path.is_dir() or (path.exists() and not path.is_file()):
        return f"cannot write {output}: it is not a regular file"
    folder = path.resolve().parent
    if not folder.is_dir():
        return f"cannot write into {folder}: no such folder"
    try:
        handle, probe = tempfile.mkstemp(prefix=".stochray-probe-", suffix=path.suffix, dir=folder)
    except OSError:
        return f"cannot write into {folder}"
    os.close(handle)
    try:
        stochray.write_image(probe, np.zeros((1, 1, 3), dtype=np.float32))
    except (ValueError, OSError) as error:
        # The writer names the probe; the user's name is the output's.
        return str(error).replace(probe, str(output))
    finally:
        with contextlib.suppress(OSError):
            os.unlink(probe)
    return None


def _existing_frame(output: os.PathLike, frames: Iterable[int]) -> Optional[pathlib.Path]:
    """The first of `frames`' numbered names of `output` that is a file there
    already, found in one look at the folder: names the user never typed,
    written over only with --force (as the command line's -N)."""
    output = pathlib.Path(output)
    wanted = range(min(frames), max(frames) + 1) if frames else range(0)
    found = []
    try:
        names = os.listdir(output.parent if str(output.parent) else ".")
    except OSError:
        return None
    for name in names:
        stem, suffix = output.stem if output.suffix else output.name, output.suffix
        digits = name[len(stem) + 1 : len(name) - len(suffix)] if suffix else name[len(stem) + 1 :]
        if (name.startswith(stem + ".") and name.endswith(suffix) and len(digits) >= 4
                and digits.isdigit() and int(digits) in wanted
                and numbered_output(output, int(digits)).name == name):
            found.append(int(digits))
    return numbered_output(output, min(found)) if found else None


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = _arguments().parse_args(argv)
    options = render_options_of(args)
    common = dict(
        client=args.scheduler,
        tile=args.tile,
        passes=args.passes,
        retries=args.retries,
        defines=args.define,
        workers=args.local,
        shared_fs=args.shared_fs,
        progress=not args.quiet,
        preview_image=args.preview_image,
        preview_every=args.preview_every,
    )
    # Checked before the work, not found after it.
    for name, value, low, high in (("-N (frames)", args.frames, 1, _MAX_FRAMES),
                                   ("-A (first frame)", args.first_frame, 0, _MAX_FRAMES),
                                   ("--local (workers)", args.local, 1, _MAX_LOCAL_WORKERS)):
        if value is not None and not low <= value <= high:
            print(f"stochray: {name} {value} is out of range ({low} to {high})", file=sys.stderr)
            return 2
    for image in [args.output] + ([args.preview_image] if args.preview_image else []):
        why = _unwritable_image(image)
        if why is not None:
            print(f"stochray: {why}", file=sys.stderr)
            return 2
    frames = range(args.first_frame, args.first_frame + args.frames) if args.frames else None
    clash = _output_over_an_input(args.scene, args.define, args.output, frames, args.preview_image)
    if clash:
        print(f"stochray: {clash}; choose another output file", file=sys.stderr)
        return 2
    existing = None if frames is None or args.force else _existing_frame(args.output, frames)
    if existing is not None:
        print(f"stochray: {existing} exists, and a frame would be written over it (a name made "
              f"from the output {args.output}); move it away, or give --force to write over it",
              file=sys.stderr)
        return 2
    start = time.monotonic()
    try:
        if args.frames:
            frames = range(args.first_frame, args.first_frame + args.frames)
            paths = render_frames(args.scene, frames, args.output, gamma=args.gamma,
                                  **common, **options)
            written = f"{len(paths)} frames -> {paths[0]} .. {paths[-1]}"
        else:
            film = render_film(args.scene, **common, **options)
            film.save(args.output, gamma=args.gamma)
            written = args.output
    except CommClosedError as error:
        # Dask's words name a connection pool and its ports.
        print(f"stochray: the connection to the scheduler was lost ({error}); the job stopped "
              "(did the scheduler end?)", file=sys.stderr)
        return 1
    except (ValueError, OSError, PartFailed, TypeError) as error:
        print(f"stochray: {error}", file=sys.stderr)
        return 1
    if not args.quiet:
        print(f"stochray: {written} in {time.monotonic() - start:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    # Run through the package's module, so the tasks refer to
    # stochray.distributed (which workers import), not to __main__.
    from stochray.distributed import main as _main

    sys.exit(_main())
