"""Films: parts of one render, pickled and merged, make the whole render."""

import pickle

import numpy as np
import pytest

import stochray


def test_pickled_parts_merge_exactly_into_the_whole_render(scene_path):
    whole = stochray.render_film(scene_path, spp=4, seed=1)
    parts = [
        stochray.render_film(scene_path, spp=4, seed=1, crop=(0, 40, 0, 13)),
        stochray.render_film(scene_path, spp=4, seed=1, crop=(0, 40, 13, 30), sample_range=(0, 3)),
        stochray.render_film(scene_path, spp=4, seed=1, crop=(0, 40, 13, 30), sample_range=(3, 4)),
    ]
    travelled = [pickle.loads(pickle.dumps(part)) for part in parts]
    assert [p.to_bytes() for p in travelled] == [p.to_bytes() for p in parts]
    # The ray counts travel too (the film file does not hold them).
    assert [p.rays for p in travelled] == [p.rays for p in parts] and parts[0].rays > 0
    merged = stochray.merge(travelled)
    assert merged.rays == sum(p.rays for p in parts)
    assert np.array_equal(merged.image(), whole.image())
    assert np.array_equal(merged.image(), stochray.render(scene_path, spp=4, seed=1))
    assert merged.to_bytes() == whole.to_bytes()
    assert merged.crop == (0, 40, 0, 30) and merged.sample_range == (0, 4)


def test_a_part_of_the_command_line_merges_with_a_part_of_the_package(cli, scene_path, tmp_path):
    part = tmp_path / "part.exr"
    cli("render", scene_path, "-o", part, "-q", "--samples-from", "2", "--samples-to", "4")
    mine = stochray.render_film(scene_path, sample_range=(0, 2))
    merged = stochray.merge([mine, stochray.read_film(part)])
    assert np.array_equal(merged.image(), stochray.render(scene_path))


def test_films_of_another_render_or_with_gaps_are_refused(scene_path):
    half = stochray.render_film(scene_path, crop=(0, 40, 0, 15))
    other_seed = stochray.render_film(scene_path, crop=(0, 40, 15, 30), seed=9)
    with pytest.raises(ValueError, match="seed"):
        stochray.merge([half, other_seed])
    with pytest.raises(ValueError, match="gap"):
        stochray.merge([half])
    with pytest.raises(ValueError, match="overlap"):
        stochray.merge([half, half])


def test_a_saved_film_reads_back_as_film_and_as_image(scene_path, tmp_path):
    film = stochray.render_film(scene_path)
    film.save(tmp_path / "film.exr")
    assert stochray.read_film(tmp_path / "film.exr").to_bytes() == film.to_bytes()
    assert np.array_equal(stochray.read_image(tmp_path / "film.exr"), film.image())
    film.save(tmp_path / "film.png")
    png = stochray.read_image(tmp_path / "film.png")
    expected = np.round(np.clip(film.image(), 0, 1) * 255) / 255
    assert np.abs(png - expected).max() <= 1 / 255 + 1e-6


def test_bytes_that_are_no_film_are_refused():
    with pytest.raises(ValueError, match="not a stochray film"):
        stochray.Film(b"hello")
