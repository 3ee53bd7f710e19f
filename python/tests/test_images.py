"""read_image and write_image in every format stochray reads or writes."""

import os
import stat
import struct

import numpy as np
import pytest

import stochray


def gradient(height=5, width=7):
    """An image whose 8-bit values are exact: k / 255 in every channel."""
    k = np.arange(height * width * 3, dtype=np.float64).reshape(height, width, 3) * 2 % 256
    return (k / 255).astype(np.float32)


def test_exr_keeps_every_float_bit(tmp_path):
    image = np.random.default_rng(1).normal(size=(4, 6, 3)).astype(np.float32) * 100
    stochray.write_image(tmp_path / "a.exr", image)
    assert np.array_equal(stochray.read_image(tmp_path / "a.exr"), image)


@pytest.mark.parametrize("extension", ["png", "ppm"])
def test_eight_bit_formats_keep_eight_bit_values(tmp_path, extension):
    image = gradient()
    stochray.write_image(tmp_path / f"a.{extension}", image)
    back = stochray.read_image(tmp_path / f"a.{extension}")
    assert back.shape == image.shape
    assert np.array_equal(back, image)


def test_jpeg_is_close(tmp_path):
    image = np.full((16, 16, 3), 0.5, dtype=np.float32)
    stochray.write_image(tmp_path / "a.jpg", image)
    assert np.abs(stochray.read_image(tmp_path / "a.jpg") - 0.5).max() < 3 / 255


def test_gamma_applies_to_eight_bit_output(tmp_path):
    stochray.write_image(tmp_path / "a.png", np.full((1, 1, 3), 0.25), gamma=2.0)
    # 0.25^(1/2) = 0.5 -> 127 of 255: 8-bit levels truncate, as Rayshade's
    # (unsigned char)(x * 255.) does (without the gamma, 0.25 -> 63).
    assert abs(stochray.read_image(tmp_path / "a.png")[0, 0, 0] - 127 / 255) < 1e-6


def test_radiance_hdr_is_read(tmp_path):
    # One pixel RGBE (128, 64, 32, 129): mantissas / 256 * 2^(129 - 128).
    header = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 1\n"
    (tmp_path / "a.hdr").write_bytes(header + bytes([128, 64, 32, 129]))
    assert np.allclose(stochray.read_image(tmp_path / "a.hdr"), [[[1.0, 0.5, 0.25]]])


def test_utah_rle_is_read(tmp_path):
    # A 2x1 three-channel Utah RLE image, no colour map, one run per channel.
    # Magic, origin (0, 0), size 2x1, flags 0x02 (no background), 3 channels
    # of 8 bits, no colour map; then the background block's one padding byte.
    header = struct.pack("<HhhhhBBBBB", 0xCC52, 0, 0, 2, 1, 0x02, 3, 8, 0, 0) + b"\0"
    body = bytearray()
    for channel, value in enumerate([255, 0, 51]):
        body += bytes([2, channel])  # SetColor channel
        body += bytes([6, 1, value, 0])  # RunData: 1 + 1 pixels of value
    body += bytes([7, 0])  # EOF
    (tmp_path / "a.rle").write_bytes(header + bytes(body))
    image = stochray.read_image(tmp_path / "a.rle")
    assert image.shape == (1, 2, 3)
    assert np.allclose(image, [[[1.0, 0.0, 0.2]] * 2])


def test_a_non_image_array_is_refused(tmp_path):
    with pytest.raises(ValueError, match="height, width, 3"):
        stochray.write_image(tmp_path / "a.png", np.zeros((4, 4)))
    with pytest.raises(ValueError):
        stochray.write_image(tmp_path / "a.tif", np.zeros((4, 4, 3)))


def test_an_image_replaces_no_folder_fifo_or_read_only_file(tmp_path):
    """Round 7 of the red team: the package wrote through the rename that
    replaces an output, so a FIFO or a read-only file was replaced by an
    image and a private file came back readable by all."""
    image = np.full((4, 4, 3), 0.5, dtype=np.float32)
    (tmp_path / "dir.png").mkdir()
    os.mkfifo(tmp_path / "fifo.png")
    kept = tmp_path / "kept.png"
    kept.write_bytes(b"kept")
    kept.chmod(0o444)
    for name, needle in [
        ("dir.png", "folder"),
        ("fifo.png", "FIFO"),
        ("kept.png", "read-only"),
        ("no-such-folder/a.png", "no folder"),
        # Round 8: a name whose last part is `.` names a folder too.
        ("a.png/.", "is a folder"),
    ]:
        with pytest.raises(OSError, match=needle):
            stochray.write_image(os.path.join(tmp_path, name), image)
    if os.path.isdir("/proc"):
        # Root's access() says yes there; creating a file says no.
        with pytest.raises(OSError, match="no file can be created"):
            stochray.write_image("/proc/x.png", image)
    assert stat.S_ISFIFO(os.stat(tmp_path / "fifo.png").st_mode)
    assert kept.read_bytes() == b"kept"
    film = stochray.render_film(
        "screen 4 4\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nsphere 1 0 0 0\n"
    )
    with pytest.raises(OSError, match="FIFO"):
        film.save(tmp_path / "fifo.png")
    private = tmp_path / "private.png"
    private.write_bytes(b"old")
    private.chmod(0o600)
    stochray.write_image(private, image)
    assert stat.S_IMODE(os.stat(private).st_mode) == 0o600
    assert private.read_bytes().startswith(b"\x89PNG")
