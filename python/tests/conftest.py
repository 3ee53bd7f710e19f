"""Shared fixtures: a small scene with every kind of randomness a render
draws (soft shadows, gloss, depth of field), and the command line to compare
the package with."""

import os
import pathlib
import subprocess

import pytest

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]

# Soft shadows (extended light), glossy reflection and depth of field: every
# sample dimension matters, so an option that reached the renderer wrongly
# changes pixels.
SCENE = """\
/* The Python tests' scene: two balls on a floor under a soft light. */
screen 40 30
samples 2
eyep 0 -8 2.5
lookp 0 0 0.8
fov 45
aperture 0.1
focaldist 8
light 1 extended 1.5 4 -5 8
surface red ambient 0.1 0.02 0.02 diffuse 0.8 0.1 0.1 specular 0.4 0.4 0.4 specpow 30
surface shiny ambient 0 0 0 specular 0.9 0.9 0.9 specpow 200 reflect 0.9
surface floor ambient 0.1 0.1 0.1 diffuse 0.7 0.7 0.7
sphere red 1 -1.2 0 1
sphere shiny 1 1.2 0.5 1
plane floor 0 0 0 0 0 1
"""


@pytest.fixture
def scene_text():
    return SCENE


@pytest.fixture
def scene_path(tmp_path):
    path = tmp_path / "balls.ray"
    path.write_text(SCENE)
    return path


def _cli_path():
    given = os.environ.get("STOCHRAY_CLI")
    if given:
        return pathlib.Path(given)
    for profile in ("release", "debug"):
        candidate = REPOSITORY / "target" / profile / "stochray"
        if candidate.exists():
            return candidate
    return None


@pytest.fixture
def cli():
    """Runs `stochray ARGS...` (the command line built from this checkout)."""
    path = _cli_path()
    if path is None:
        pytest.skip("no stochray binary: build it (cargo build) or set STOCHRAY_CLI")
    assert path.exists(), f"STOCHRAY_CLI={path} does not exist"

    def run(*args):
        done = subprocess.run(
            [str(path), *map(str, args)], capture_output=True, text=True, timeout=300
        )
        assert done.returncode == 0, done.stderr
        return done

    return run
