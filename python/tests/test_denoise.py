"""stochray.denoise: Open Image Denoise from Python (skipped without
`pip install pyoidn`), and a clear error when the library is missing."""

import importlib.util

import numpy as np
import pytest

import stochray

HAVE_OIDN = importlib.util.find_spec("pyoidn") is not None


def noisy_gradient(size=48, seed=3):
    """A smooth gradient (the truth) and it with strong fixed noise."""
    x = np.linspace(0.2, 0.8, size, dtype=np.float32)
    truth = np.stack(np.broadcast_arrays(x[None, :], 0.5 * x[None, :], np.full((size, 1), 0.3)), axis=-1)
    truth = np.ascontiguousarray(np.broadcast_to(truth, (size, size, 3)), dtype=np.float32)
    noise = np.random.default_rng(seed).uniform(-0.2, 0.2, size=truth.shape).astype(np.float32)
    return truth, truth + noise


def test_a_missing_library_names_the_install_command(tmp_path):
    _, noisy = noisy_gradient(8)
    with pytest.raises(ValueError, match="pip install pyoidn"):
        stochray.denoise(noisy, oidn_lib=tmp_path / "libOpenImageDenoise.so")


@pytest.mark.skipif(not HAVE_OIDN, reason="needs Open Image Denoise: pip install pyoidn")
def test_denoising_brings_a_noisy_gradient_close_to_the_truth():
    truth, noisy = noisy_gradient()
    albedo = np.full_like(truth, 0.8)
    normal = np.zeros_like(truth)
    normal[..., 2] = 1.0
    before = np.mean((noisy - truth) ** 2)
    for guides in [{}, {"albedo": albedo}, {"albedo": albedo, "normal": normal}]:
        clean = stochray.denoise(noisy, **guides)
        assert clean.shape == truth.shape and clean.dtype == np.float32
        assert np.mean((clean - truth) ** 2) < before / 5


@pytest.mark.skipif(not HAVE_OIDN, reason="needs Open Image Denoise: pip install pyoidn")
def test_a_normal_needs_an_albedo():
    _, noisy = noisy_gradient(16)
    with pytest.raises(ValueError, match="albedo"):
        stochray.denoise(noisy, normal=np.zeros_like(noisy))
