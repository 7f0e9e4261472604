"""gearplay.results.highpass: the closed-form design and the compiled forward-backward pass are scipy's."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.parametrize("fs,n", [(1000.0, 62), (1000.0, 30001), (10000.0, 20001), (250.0, 500)])
def test_compiled_forward_backward_pass_is_scipys_sosfiltfilt(fs, n):
    """hf_rms runs scipy's sosfiltfilt algorithm compiled (no per-call overhead): the same numbers."""
    from scipy.signal import sosfiltfilt

    from gearplay.results.highpass import _hf_design, _sosfiltfilt_odd

    sos, zi, pad = _hf_design(fs)
    rng = np.random.default_rng(int(fs) + n)
    x = np.cumsum(rng.standard_normal(n)) * 0.01 + 0.05 * rng.standard_normal(n)
    want = sosfiltfilt(sos, x, padtype="odd", padlen=pad)
    got = _sosfiltfilt_odd(sos, zi, x, pad)
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15 * float(np.max(np.abs(x))))


@pytest.mark.parametrize("fs", [200.5, 250.0, 1000.0, 4096.0, 10000.0, 1e5])
def test_closed_form_design_is_scipys_butter(fs):
    """butter_highpass_sos and its steady-state states equal scipy.signal.butter / sosfilt_zi to rounding."""
    from scipy.signal import butter, sosfilt_zi

    from gearplay.results.highpass import _hf_design, butter_highpass_sos

    want = butter(4, 100.0, btype="highpass", fs=fs, output="sos")
    got = butter_highpass_sos(fs)
    np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-14 * float(np.max(np.abs(want))))
    sos, zi, pad = _hf_design(fs)
    np.testing.assert_allclose(zi, sosfilt_zi(want), rtol=1e-10, atol=1e-12 * abs(float(want[0, 0])))
    assert pad >= 15


def test_hf_rms_is_the_rms_of_scipys_forward_backward_pass():
    from scipy.signal import sosfiltfilt

    from gearplay.results.highpass import _hf_design, hf_rms

    sos, _, pad = _hf_design(1000.0)
    x = 3.0 + np.random.default_rng(8).standard_normal(5001)  # an offset: hf_rms filters x - x[0]
    y = sosfiltfilt(sos, x - x[0], padtype="odd", padlen=pad)
    assert hf_rms(x, 1000.0) == pytest.approx(float(np.sqrt(np.mean(y * y))), rel=1e-12)
    assert hf_rms(x.reshape(-1, 1), 1000.0) is None  # one series only
