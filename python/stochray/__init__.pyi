# Type stubs of the stochray package (its code is the Rust extension
# stochray._stochray; docstrings are on the functions themselves).
import os
from typing import Callable, Iterable, Literal, Mapping, Optional, Sequence, Tuple, Union

from typing_extensions import TypedDict, Unpack

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike[str]]
SceneLike = Union["Scene", str, os.PathLike[str]]
"""A loaded Scene, a path, or .ray text (a str containing a newline)."""
Defines = Union[Mapping[str, object], Iterable[str]]
Image = npt.NDArray[np.float32]
"""A float32 array (height, width, 3), linear RGB, row 0 at the top."""
Progress = Callable[[int, int], object]
"""Called as progress(pixels_done, pixels_total) every 0.1 s and at the end."""

class RenderOptions(TypedDict, total=False):
    """The keywords of render, render_film, Scene.render and Scene.render_film
    (see stochray.render's docstring); absent or None: the scene's setting."""

    spp: Optional[int]
    size: Optional[Tuple[int, int]]
    max_depth: Optional[int]
    crop: Optional[Tuple[int, int, int, int]]
    window: Optional[Tuple[int, int, int, int]]
    sample_range: Optional[Tuple[int, int]]
    seed: int
    threads: int
    time: Optional[float]
    target_error: Optional[float]
    mean_spp: Optional[int]
    max_spp: Optional[int]
    sampler: Optional[Literal["stratified", "independent", "sobol"]]
    filter: Optional[Literal["box", "gaussian", "mitchell"]]
    filter_width: Optional[float]
    light_samples: Optional[int]
    texture_filter: Optional[Literal["nearest", "bilinear", "trilinear", "ewa"]]
    shadows: bool
    preview: bool
    eye: Optional[Literal["left", "right"]]
    eye_separation: Optional[float]
    frame: Optional[int]

class SceneError(ValueError):
    """A scene error; the message starts with file:line:col."""

    file: str
    line: int
    column: int
    message: str

class Film:
    """Exact sample sums of a render or a part of one; pickles; merges exactly."""

    def __init__(self, data: bytes, rays: int = 0) -> None: ...

    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def samples_per_axis(self) -> int: ...
    @property
    def crop(self) -> Tuple[int, int, int, int]: ...
    @property
    def sample_range(self) -> Tuple[int, int]: ...
    @property
    def seed(self) -> Optional[int]: ...
    @property
    def fingerprint(self) -> int: ...
    @property
    def rays(self) -> int:
        """Rays the render traced (0 for a film from bytes; a merge's sum)."""
    def image(self) -> Image: ...
    def save(self, path: PathLike, gamma: float = 1.0) -> None: ...
    def to_bytes(self) -> bytes: ...

class Scene:
    """A parsed scene that renders many times without being read again."""

    @property
    def size(self) -> Tuple[int, int]: ...
    @property
    def samples_per_axis(self) -> int: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def sources(self) -> list[os.PathLike[str]]: ...
    @property
    def data_files(self) -> list[os.PathLike[str]]:
        """The files the build reads: textures, colour maps, height fields, meshes."""
    def render(
        self,
        *,
        progress: Optional[Progress] = None,
        **options: Unpack[RenderOptions],
    ) -> Image: ...
    def render_film(
        self,
        *,
        progress: Optional[Progress] = None,
        **options: Unpack[RenderOptions],
    ) -> Film: ...

def load(scene: Union[str, os.PathLike[str]], defines: Optional[Defines] = None) -> Scene: ...
def render(
    scene: SceneLike,
    *,
    progress: Optional[Progress] = None,
    defines: Optional[Defines] = None,
    **options: Unpack[RenderOptions],
) -> Image: ...
def render_film(
    scene: SceneLike,
    *,
    progress: Optional[Progress] = None,
    defines: Optional[Defines] = None,
    **options: Unpack[RenderOptions],
) -> Film: ...
def merge(films: Sequence[Film]) -> Film: ...
def read_film(path: PathLike) -> Film: ...
def read_image(path: PathLike) -> Image: ...
def write_image(path: PathLike, image: npt.ArrayLike, gamma: float = 1.0) -> None: ...
def denoise(
    image: npt.ArrayLike,
    albedo: Optional[npt.ArrayLike] = None,
    normal: Optional[npt.ArrayLike] = None,
    oidn_lib: Optional[PathLike] = None,
) -> Image: ...
