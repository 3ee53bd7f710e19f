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

__all__ = [
    "Film",
    "Scene",
    "SceneError",
    "__version__",
    "load",
    "merge",
    "read_film",
    "read_image",
    "render",
    "render_film",
    "write_image",
]
