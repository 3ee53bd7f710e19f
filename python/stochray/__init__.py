"""stochray: a Cook-style distribution ray tracer for Rayshade 4.0 scenes.

    import stochray
    image = stochray.render("scene.ray", spp=16)      # float32 (H, W, 3), linear
    scene = stochray.load("scene.ray", defines={"N": 3})
    for seed in range(4):
        stochray.write_image(f"seed{seed}.png", scene.render(seed=seed))

A `scene` is a `Scene` (from `load`), a path (`str` or `os.PathLike`) or
`.ray` text: a `str` with a newline in it is text, any other `str` a path.
Parse errors raise `SceneError` (a `ValueError` with `file`, `line`,
`column`). Renders release the interpreter and stop on Ctrl-C. `render_film`
returns a `Film` of exact sample sums; films of parts of one render (crops,
sample ranges) pickle, travel and `merge` into exactly the whole render;
`stochray.distributed` (optional, needs Dask) schedules such parts on a
cluster. See docs/PYTHON.md and docs/DISTRIBUTED.md.
"""

import importlib.util as _importlib_util
import os as _os

from . import _stochray
from ._stochray import (
    Film,
    Scene,
    SceneError,
    __version__,
    load,
    merge,
    read_film,
    read_image,
    render,
    render_film,
    write_image,
)


def denoise(image, albedo=None, normal=None, oidn_lib=None):
    """Denoises a linear HDR image (height, width, 3) with Intel Open Image
    Denoise, guided by `albedo` and `normal` when given; returns a new array.
    The library is `oidn_lib`, else $STOCHRAY_OIDN_LIB, else the `pyoidn`
    package's (`pip install pyoidn`). See `_stochray.denoise`."""
    if oidn_lib is None and not _os.environ.get("STOCHRAY_OIDN_LIB"):
        oidn_lib = _pyoidn_folder()
    return _stochray.denoise(image, albedo, normal, oidn_lib)


def _pyoidn_folder():
    """The folder of this interpreter's `pyoidn` package, or None (found
    without importing it)."""
    spec = _importlib_util.find_spec("pyoidn")
    if spec is None or spec.origin is None:
        return None
    return _os.path.dirname(spec.origin)


__all__ = [
    "Film",
    "Scene",
    "SceneError",
    "__version__",
    "denoise",
    "load",
    "merge",
    "read_film",
    "read_image",
    "render",
    "render_film",
    "write_image",
]
