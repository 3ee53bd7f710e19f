"""The package renders exactly what the command line renders."""

import threading
import time

import numpy as np
import pytest

import stochray

# (keyword options of stochray.render, the same as command-line arguments)
MATCHING_OPTIONS = [
    ({}, []),
    ({"spp": 9, "seed": 5}, ["-S", "3", "--seed", "5"]),
    ({"filter": "mitchell", "sampler": "sobol", "spp": 4}, ["--filter", "mitchell", "--sampler", "sobol", "-S", "2"]),
    ({"size": (24, 16), "max_depth": 1, "shadows": False}, ["-R", "24", "16", "-D", "1", "-n"]),
    ({"sample_range": (1, 3), "spp": 4}, ["--samples-from", "1", "--samples-to", "3", "-S", "2"]),
    ({"mean_spp": 24}, ["--mean-spp", "24"]),
    ({"target_error": 0.2, "max_spp": 128}, ["--target-error", "0.2", "--max-spp", "128"]),
]


@pytest.mark.parametrize("options,arguments", MATCHING_OPTIONS)
def test_render_is_bit_identical_to_the_command_line(cli, scene_path, tmp_path, options, arguments):
    output = tmp_path / "cli.exr"
    cli("render", scene_path, "-o", output, "-q", "--threads", "2", *arguments)
    expected = stochray.read_image(output)
    image = stochray.render(scene_path, threads=1, **options)
    assert image.dtype == np.float32
    assert image.shape == expected.shape
    assert image.flags["C_CONTIGUOUS"]
    assert np.array_equal(image, expected)
    # Not a constant picture: the comparison has something to compare.
    assert image.std() > 0.01


def test_a_crop_is_the_command_lines_pixels_of_the_crop(cli, scene_path, tmp_path):
    output = tmp_path / "cli.exr"
    cli("render", scene_path, "-o", output, "-q", "--crop", "5", "21", "3", "11")
    part = stochray.read_image(output)  # the part's film covers the crop only
    image = stochray.render(scene_path, crop=(5, 21, 3, 11))
    assert image.shape == part.shape == (8, 16, 3)
    assert np.array_equal(image, part)
    # And they are the whole frame's pixels there.
    assert np.array_equal(image, stochray.render(scene_path)[3:11, 5:21])
    assert image.std() > 0.01


def test_text_path_and_loaded_scene_render_the_same(scene_path, scene_text):
    from_path = stochray.render(scene_path, seed=2)
    assert np.array_equal(stochray.render(str(scene_path), seed=2), from_path)
    assert np.array_equal(stochray.render(scene_text, seed=2), from_path)
    scene = stochray.load(scene_path)
    assert scene.size == (40, 30) and scene.samples_per_axis == 2
    assert np.array_equal(scene.render(seed=2), from_path)
    # Renders again with other options, without reading the file again.
    scene_path.unlink()
    other = scene.render(seed=3)
    assert not np.array_equal(other, from_path)
    assert np.array_equal(scene.render(seed=2), from_path)


def test_defines_reach_the_preprocessor(scene_text):
    text = "#ifdef BIG\nscreen 20 10\n#endif\n" + scene_text.replace("screen 40 30\n", "")
    assert stochray.render(text, spp=1, defines={"BIG": 1}).shape == (10, 20, 3)
    assert stochray.render(text, spp=1, defines=["BIG"]).shape == (10, 20, 3)
    assert stochray.render(text, spp=1).shape[:2] != (10, 20)
    assert stochray.load(text, defines={"BIG": 1}).size == (20, 10)


def test_progress_reaches_every_pixel(scene_path):
    calls = []
    stochray.render(scene_path, progress=lambda done, total: calls.append((done, total)))
    assert calls, "the callback is called at least at the end"
    assert calls[-1] == (40 * 30, 40 * 30)
    assert all(done <= total for done, total in calls)


def test_the_interpreter_runs_other_threads_while_rendering(scene_text):
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    started = time.monotonic()
    stochray.render(scene_text, spp=256, size=(80, 60), threads=1)
    elapsed = time.monotonic() - started
    stop.set()
    counter.join()
    # Held interpreter: no ticks at all during the render.
    assert elapsed > 0.2, "the render is long enough to tell"
    # Released: it ticks about once a millisecond; a tenth of that is plenty.
    assert len(ticks) > elapsed * 100
