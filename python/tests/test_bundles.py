"""A Dask worker given a bundle it must refuse: the files a bundle names are
written under the worker's scene folder, so a name that is absolute, climbs
out with `..`, is given twice or is both a file and a folder, a fingerprint
that is no folder name, a folder reached through a link, and a scene folder
another user may write into are refused before anything is written.
(Round 7 of the red team: the worker wrote wherever a name pointed.)"""

import os

import pytest

pytest.importorskip(
    "distributed", reason="dask is not installed: pip install './python[distributed]'"
)
from stochray import distributed  # noqa: E402  (needs dask)

SCENE = b"screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nsphere 1 0 0 0\n"


def bundle(files, scene="s.ray", fingerprint=None):
    # A fresh fingerprint each time: the worker caches scenes by it.
    fingerprint = fingerprint or os.urandom(16).hex()
    return distributed.SceneBundle(fingerprint, scene, False, (), tuple(files))


@pytest.fixture
def scene_root(tmp_path, monkeypatch):
    root = tmp_path / "scenes"
    monkeypatch.setenv("STOCHRAY_SCENE_FOLDER", str(root))
    return root


def every_file(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize(
    "name, needle",
    [
        ("ABSOLUTE", "outside the scene folder"),  # an absolute name, made below
        ("../escaped.ray", "outside the scene folder"),
        ("inc/../../escaped.ray", "outside the scene folder"),
        ("", "outside the scene folder"),
        ("a\0b", "outside the scene folder"),
        ("./s.ray", "are one file"),
        ("s.ray/x.inc", "is also the folder of"),
    ],
)
def test_a_bundle_naming_files_outside_its_folder_writes_nothing(scene_root, tmp_path, name, needle):
    absolute = tmp_path / "absolute.ray"
    if name == "ABSOLUTE":
        name = str(absolute)
    refused = bundle([("s.ray", SCENE), (name, b"sphere 1 0 0 0\n")])
    with pytest.raises(distributed.BundleError, match=needle):
        distributed._worker_scene(refused)
    assert not (tmp_path / "escaped.ray").exists()
    assert not absolute.exists()
    assert not scene_root.exists() or every_file(scene_root) == []


def test_a_fingerprint_is_a_folder_name_and_the_scene_one_of_the_files(scene_root, tmp_path):
    with pytest.raises(distributed.BundleError, match="32 hex digits"):
        distributed._worker_scene(bundle([("s.ray", SCENE)], fingerprint="../" * 8 + "x"))
    with pytest.raises(distributed.BundleError, match="none of its files"):
        distributed._worker_scene(bundle([("s.ray", SCENE)], scene="other.ray"))
    assert not scene_root.exists() or every_file(scene_root) == []


def test_a_link_in_the_scene_folder_does_not_lead_the_writes_out(scene_root, tmp_path):
    refused = bundle([("s.ray", SCENE), ("inc/x.inc", b"sphere 1 0 0 0\n")])
    folder = scene_root / refused.fingerprint
    folder.mkdir(parents=True)
    outside = tmp_path / "outside"
    outside.mkdir()
    (folder / "inc").symlink_to(outside)
    with pytest.raises(distributed.BundleError, match="leads outside"):
        distributed._worker_scene(refused)
    assert list(outside.iterdir()) == []


def test_a_scene_folder_others_may_write_into_is_refused(scene_root):
    scene_root.mkdir()
    scene_root.chmod(0o777)
    with pytest.raises(distributed.BundleError, match="others may write"):
        distributed._worker_scene(bundle([("s.ray", SCENE)]))
    assert every_file(scene_root) == []


def test_a_sound_bundle_is_written_and_loaded(scene_root):
    sound = bundle([("s.ray", SCENE), ("inc/x.inc", b"sphere 1 0 0 0\n")])
    scene = distributed._worker_scene(sound)
    assert scene.size == (8, 8)
    assert every_file(scene_root / sound.fingerprint) == ["inc", "inc/x.inc", "s.ray"]


def test_the_command_line_writes_over_no_file_the_scene_reads(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    texture = b"P3 2 1 255 200 20 20 20 20 200\n"
    for name in ("tex.ppm", "f.0002.ppm"):
        (tmp_path / name).write_bytes(texture)
    (tmp_path / "s.ray").write_bytes(
        SCENE + b"sphere 0.5 1 0 0 texture image tex.ppm\nsphere 0.5 -1 0 0 texture image f.0002.ppm\n"
    )
    for extra in (
        ["-o", "tex.ppm"],
        ["-o", str(tmp_path / "sub" / ".." / "tex.ppm")],
        ["-o", "o.png", "--preview-image", "tex.ppm"],
        ["-o", "f.ppm", "-N", "3", "-A", "1"],
    ):
        (tmp_path / "sub").mkdir(exist_ok=True)
        assert distributed.main(["s.ray", *extra, "--local", "1", "-q"]) == 2, extra
        assert "which the scene reads" in capsys.readouterr().err, extra
        assert (tmp_path / "tex.ppm").read_bytes() == texture
        assert (tmp_path / "f.0002.ppm").read_bytes() == texture
    assert not (tmp_path / "o.png").exists()


def test_the_command_line_writes_over_no_frame_it_was_not_told_to(tmp_path, monkeypatch, capsys):
    # Round 8: frames are names made from -o, never typed; a file there may
    # be anyone's. /proc takes no new file though root may write there.
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.ray").write_bytes(SCENE)
    (tmp_path / "f.0001.png").write_bytes(b"precious")
    assert distributed.main(["s.ray", "-o", "f.png", "-N", "3", "--local", "1", "-q"]) == 2
    assert "--force" in capsys.readouterr().err
    assert (tmp_path / "f.0001.png").read_bytes() == b"precious"
    assert not (tmp_path / "f.0000.png").exists()
    if os.path.isdir("/proc"):
        assert distributed.main(["s.ray", "-o", "/proc/x.png", "--local", "1", "-q"]) == 2
        assert "cannot write into" in capsys.readouterr().err


def test_the_command_line_refuses_what_it_cannot_write_or_count_before_any_work(
    tmp_path, monkeypatch, capsys
):
    # Round 12: an output with no or an unknown extension, a folder, a FIFO
    # and a preview image of an unknown format were found only when the
    # finished job wrote them (exit 1, the render lost); -N 0 rendered one
    # frame, -N 10^9 filled the memory, -A -5 raised Dask's OverflowError
    # and --local -1 waited 30 s for workers. Each is refused (exit 2) before
    # a cluster starts.
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.ray").write_bytes(SCENE)
    (tmp_path / "folder").mkdir()
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "fifo.png")

    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started for a command refused")

    monkeypatch.setattr(distributed, "_client", no_cluster)
    cases = [
        (["-o", "image"], "image: the output file needs an extension"),
        (["-o", "o.bmp"], "o.bmp: unknown output format '.bmp'"),
        (["-o", "folder"], "cannot write folder: it is not a regular file"),
        (["-o", "o.png", "--preview-image", "p.bmp"], "p.bmp: unknown output format"),
        (["-o", "o.png", "-N", "0"], "-N (frames) 0 is out of range (1 to 2073600)"),
        (["-o", "o.png", "-N", "1000000000"], "-N (frames) 1000000000 is out of range"),
        (["-o", "o.png", "-N", "2", "-A", "-5"], "-A (first frame) -5 is out of range"),
        (["-o", "o.png", "--local", "-1"], "--local (workers) -1 is out of range"),
    ]
    if hasattr(os, "mkfifo"):
        cases.append((["-o", "fifo.png"], "cannot write fifo.png: it is not a regular file"))
    for extra, needle in cases:
        assert distributed.main(["s.ray", *extra, "-q"]) == 2, extra
        err = capsys.readouterr().err
        assert needle in err, (extra, err)
        assert err.count("\n") == 1, err
    assert sorted(os.listdir(tmp_path)) == sorted(
        ["s.ray", "folder"] + (["fifo.png"] if hasattr(os, "mkfifo") else [])
    ), "nothing written, no probe left"
    # The library's calls refuse them too, before their cluster.
    with pytest.raises(ValueError, match="unknown output format '.bmp'"):
        distributed.render_frames("s.ray", [0, 1], "f.bmp", progress=False)
    with pytest.raises(ValueError, match="workers 0 must be 1 or more"):
        distributed.render_film("s.ray", workers=0, progress=False)
