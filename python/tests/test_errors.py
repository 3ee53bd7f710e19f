"""Errors: where a scene is wrong, and options that are."""

import os

import pytest

import stochray

BROKEN = "screen 8 8\nlight 1 point 0 0 5\nsphere 1 0 0 0\n  spere 1 0 0 0\n"


def test_a_parse_error_in_text_names_its_line_and_column():
    with pytest.raises(stochray.SceneError) as caught:
        stochray.render(BROKEN)
    error = caught.value
    assert isinstance(error, ValueError)
    assert (error.file, error.line, error.column) == ("<string>", 4, 3)
    assert str(error).startswith("<string>:4:3: ")
    assert "spere" in str(error) and error.message in str(error)


def test_a_parse_error_in_a_file_names_the_file(tmp_path):
    path = tmp_path / "broken.ray"
    path.write_text(BROKEN)
    with pytest.raises(stochray.SceneError) as caught:
        stochray.load(path)
    assert caught.value.file == str(path)
    assert (caught.value.line, caught.value.column) == (4, 3)
    assert str(caught.value).startswith(f"{path}:4:3: ")


def test_a_missing_scene_file_is_an_os_error(tmp_path):
    with pytest.raises(OSError):
        stochray.render(tmp_path / "missing.ray")
    with pytest.raises(OSError):
        stochray.load(str(tmp_path / "missing.ray"))


@pytest.mark.parametrize(
    "options,error",
    [
        ({"spp": 8}, ValueError),
        ({"sampler": "halton"}, ValueError),
        ({"frobnicate": 1}, TypeError),
        ({"crop": (0, 100, 0, 4)}, ValueError),
        ({"time": -1.0}, ValueError),
        # The command line's limits hold here too: 10^9 threads hung and a
        # ray depth of 10^6 overflows the stack on facing mirrors.
        ({"threads": 10**9}, ValueError),
        ({"max_depth": 10**6}, ValueError),
        ({"spp": 257 * 257}, ValueError),
    ],
)
def test_bad_options_are_refused(scene_text, options, error):
    with pytest.raises(error):
        stochray.render(scene_text, **options)


def test_a_loaded_scene_takes_no_defines(scene_text):
    with pytest.raises(ValueError, match="stochray.load"):
        stochray.load(scene_text).render(defines={"A": 1})


def test_a_scene_is_a_path_text_or_scene():
    with pytest.raises(TypeError):
        stochray.render(42)


def test_rayon_num_threads_beyond_the_thread_limit_is_refused(scene_text):
    # RAYON_NUM_THREADS sizes the pools started without a number of threads;
    # 100000 hung the interpreter starting them. A fresh interpreter, so that
    # no pool is running yet.
    import subprocess
    import sys

    program = (
        "import sys, stochray\n"
        "try:\n"
        "    stochray.render(sys.stdin.read())\n"
        "except ValueError as e:\n"
        "    print(e)\n"
    )
    env = dict(os.environ, RAYON_NUM_THREADS="100000")
    done = subprocess.run(
        [sys.executable, "-c", program],
        input=scene_text,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert "RAYON_NUM_THREADS=100000 is out of range" in done.stdout, done.stderr


def test_a_data_file_removed_after_load_is_named_where_the_scene_names_it(tmp_path):
    # A Scene renders again later; its mesh gone meanwhile was "mesh.obj: No
    # such file or directory (os error 2)", an OSError naming no statement.
    (tmp_path / "mesh.obj").write_text("v -1 0 -1\nv 1 0 -1\nv 0 0 1\nf 1 2 3\n")
    scene = tmp_path / "m.ray"
    scene.write_text("screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nmesh mesh.obj\n")
    loaded = stochray.load(scene)
    (tmp_path / "mesh.obj").unlink()
    with pytest.raises(stochray.SceneError) as caught:
        loaded.render()
    assert caught.value.line == 5, str(caught.value)
    assert "mesh.obj" in str(caught.value) and "os error" not in str(caught.value)


def test_a_time_too_small_to_time_is_refused_in_a_short_line(scene_text):
    # `{}` of 1e-300 wrote out its 300 zeros.
    with pytest.raises(ValueError) as caught:
        stochray.render(scene_text, time=1e-300)
    assert "1e-300" in str(caught.value) and len(str(caught.value)) < 100, str(caught.value)
