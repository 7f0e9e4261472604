"""The high-frequency content of a sampled signal: ``motor_torque.hf_rms`` of :func:`gearplay.results.measures.metrics`.

:func:`hf_rms` is the RMS of a series after a zero-phase (forward-backward)
4th-order Butterworth high-pass at 100 Hz; docs/metrics.md
(``motor_torque.hf_rms``) states the filter, its effective attenuation, the
padding at the ends and when the value does not exist. The filter is
designed in closed form (:func:`butter_highpass_sos`, what
``scipy.signal.butter`` returns) and run by a compiled copy of
``scipy.signal.sosfiltfilt``'s algorithm (:func:`_sosfiltfilt_odd`): importing
scipy.signal costs about 1.5 s per process and its per-call overhead about
1 ms per run; tests/results/test_highpass.py checks both against scipy.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from gearplay._jit import njit
from gearplay.textio import finite_or_none

__all__ = ["hf_rms", "hf_padlen", "butter_highpass_sos", "HF_CUTOFF", "HF_ORDER", "HF_SETTLE"]

HF_CUTOFF = 100.0  # [Hz] corner frequency of the high-pass of motor_torque.hf_rms
HF_ORDER = 4  # order of that Butterworth high-pass (one pass; forward-backward doubles the attenuation in dB)
HF_SETTLE = 1e-6  # the padding lets the filter's start-up transient decay by this factor before the first sample


@njit
def _sweep(sos, z, buf, start, stop, step):
    """buf[k] <- scipy.signal.sosfilt's cascade of biquads (direct form II transposed) over k = start, start + step, ...

    In place, from the section states ``z`` (n_sections, 2; updated). Per section (a0 = 1): w = b0 v + z0,
    z0 <- b1 v - a1 w + z1, z1 <- b2 v - a2 w, v <- w: the operations of scipy's compiled loop
    (``_sosfilt``) in its order, so the same bits.
    """
    ns = sos.shape[0]
    for k in range(start, stop, step):
        v = buf[k]
        for s in range(ns):
            w = sos[s, 0] * v + z[s, 0]
            z[s, 0] = sos[s, 1] * v - sos[s, 4] * w + z[s, 1]
            z[s, 1] = sos[s, 2] * v - sos[s, 5] * w
            v = w
        buf[k] = v


@njit
def _filtfilt_padded(sos, zi, x, x0, pad):
    """The padded forward-backward pass of scipy.signal.sosfiltfilt(sos, x - x0, padtype="odd", padlen=pad).

    Returns the buffer of n + 2 pad samples; the filtered series is buf[pad:pad + n]. Odd extension
    2 xs_0 - xs[pad:0:-1] and 2 xs_-1 - xs[-2:-pad-2:-1] of xs = x - x0, a forward pass from the states
    zi buf[0], a backward pass from zi buf[-1]: scipy's steps in one buffer (``zi`` = sosfilt_zi(sos)).
    """
    n = x.size
    m = n + 2 * pad
    buf = np.empty(m)
    a, b = x[0] - x0, x[n - 1] - x0
    for k in range(pad):
        buf[k] = 2.0 * a - (x[pad - k] - x0)
        buf[pad + n + k] = 2.0 * b - (x[n - 2 - k] - x0)
    for k in range(n):
        buf[pad + k] = x[k] - x0
    _sweep(sos, zi * buf[0], buf, 0, m, 1)
    _sweep(sos, zi * buf[m - 1], buf, m - 1, -1, -1)
    return buf


@njit
def _sosfiltfilt_odd(sos, zi, x, pad):
    """scipy.signal.sosfiltfilt(sos, x, padtype="odd", padlen=pad) for a 1-D x with x.size > pad, compiled."""
    return _filtfilt_padded(sos, zi, x, 0.0, pad)[pad:pad + x.size].copy()


@njit
def _hf_sum_sq(sos, zi, x, pad):
    """sum_k y_k^2, y = _sosfiltfilt_odd(sos, zi, x - x[0], pad), summed in index order (the same bits on any machine)."""
    buf = _filtfilt_padded(sos, zi, x, x[0], pad)
    acc = 0.0
    for k in range(pad, pad + x.size):
        acc += buf[k] * buf[k]
    return acc


def butter_highpass_sos(fs: float, fc: float = HF_CUTOFF) -> np.ndarray:
    """The 4th-order Butterworth high-pass at ``fc`` [Hz] for sample rate ``fs`` [Hz], as 2 biquads (2, 6).

    Notes
    -----
    The bilinear transform with prewarping, K = tan(pi fc / fs), of the
    analog H(s) = prod_i s^2 / (s^2 + 2 sin(phi_i) w_c s + w_c^2),
    phi = 3 pi/8, pi/8 (the Butterworth poles of order 4). Each section
    (b0, b1, b2, 1, a1, a2) with D_i = 1 + 2 sin(phi_i) K + K^2:

        b = (1, -2, 1) / D_i,  a1 = 2 (K^2 - 1) / D_i,  a2 = (1 - 2 sin(phi_i) K + K^2) / D_i

    with the overall gain 1 / (D_0 D_1) in the first section, and the poles
    nearer the unit circle (phi = pi/8) last: the layout of
    ``scipy.signal.butter(4, fc, btype="highpass", fs=fs, output="sos")``,
    equal to it to rounding (tests/results/test_highpass.py). In closed form
    so that :func:`metrics` does not import scipy.signal (about 1.5 s per
    process on the project machine).
    """
    k = math.tan(math.pi * fc / fs)
    sos = np.zeros((2, 6))
    gain = 1.0
    for i, phi in enumerate((3.0 * math.pi / 8.0, math.pi / 8.0)):
        c = 2.0 * math.sin(phi) * k
        d = 1.0 + c + k * k
        sos[i] = (1.0, -2.0, 1.0, 1.0, 2.0 * (k * k - 1.0) / d, (1.0 - c + k * k) / d)
        gain /= d
    sos[0, :3] *= gain
    return sos


@functools.lru_cache(maxsize=16)
def _hf_design(fs: float):
    """(sos, zi, padlen) of the high-pass of :func:`hf_rms` at the output rate ``fs`` [Hz] (cached per rate).

    zi: the sections' states in steady state under a unit step input (``scipy.signal.sosfilt_zi``). The DC
    gain of each section is 0, so the first section's state is (b1 + b2, b2) = (-b0, b0) and the second's is 0.
    """
    sos = butter_highpass_sos(fs)
    zi = np.zeros((2, 2))
    zi[0] = (sos[0, 1] + sos[0, 2], sos[0, 2])
    # slowest pole of the digital filter: its transient decays like r^k per sample
    r = max(float(np.max(np.abs(np.roots(sec[3:])))) for sec in sos)
    settle = int(math.ceil(math.log(HF_SETTLE) / math.log(r)))
    # scipy's own default padding (3 x the 5 taps) is the floor; at 10 kHz it is a third of the slowest time constant
    return sos, zi, max(settle, 15)


def hf_padlen(fs: float):
    """Samples of padding :func:`hf_rms` uses at output rate ``fs`` [Hz]; None if fs <= 2 x HF_CUTOFF.

    A run needs more samples than this for ``motor_torque.hf_rms`` to exist.
    10 kHz: 575, 1 kHz: 61 (see :func:`hf_rms`, Notes).
    """
    fs = float(fs)
    if not fs > 2.0 * HF_CUTOFF:
        return None
    return _hf_design(fs)[2]


def hf_rms(x, fs: float):
    """RMS of ``x`` after a zero-phase 4th-order Butterworth high-pass at 100 Hz.

    Parameters
    ----------
    x : array_like, shape (n,)
        Uniformly spaced samples (the motor torque T_m [N m] in :func:`metrics`).
    fs : float
        Their rate [Hz] (``simulation.output_rate``).

    Returns
    -------
    float or None
        sqrt(mean(y_k^2)) over all n samples, y the filtered series, in the
        unit of ``x``. None when it cannot be computed: ``fs <= 2 x 100 Hz``
        (the cutoff at or above the Nyquist frequency), ``n <=``
        :func:`hf_padlen` (too few samples for the padding), or a non-finite
        sample or result.

    Notes
    -----
    H(z) = :func:`butter_highpass_sos` (what ``scipy.signal.butter(4, 100,
    btype="highpass", fs=fs, output="sos")`` gives), the bilinear
    (prewarped) 4th-order Butterworth high-pass, |H(f)|^2 = 1 / (1 + (tan(pi f_c/f_s) / tan(pi f/f_s))^8),
    f_c = 100 Hz (-3 dB at f_c). It is applied forward and backward
    (``scipy.signal.sosfiltfilt``'s algorithm, compiled: :func:`_sosfiltfilt_odd`,
    the same operations, checked against scipy): the phase cancels and the
    magnitude is squared, so the effective gain is

        G(f) = |H(f)|^2 = 1 / (1 + (tan(pi f_c/f_s) / tan(pi f/f_s))^8)

    -6 dB at 100 Hz (not -3 dB), 160 dB/decade (8th order) below it, e.g.
    G(5 Hz) = 3.9e-11 (-208 dB), G(50 Hz) = 3.9e-3 (-48 dB), G(200 Hz) =
    0.9961, G(300 Hz) = 0.99985 at f_s = 10 kHz (1 kHz: 0.99999).
    Butterworth is maximally flat: no ripple, G rises monotonically to 1.

    The series is first shifted by its first sample (exact: the filter has
    zero gain at DC, so a constant gives exactly 0) and padded at both ends
    by its odd extension (``padtype="odd"``, 2 x_0 - x_{k}: value and slope
    continue) of :func:`hf_padlen` samples: long enough for the filter's
    start-up transient to decay by 1e-6 (slowest digital pole r,
    ceil(ln 1e-6 / ln r) samples; 575 at 10 kHz, 61 at 1 kHz) before the
    first real sample. scipy's default of 15 samples is a third of the
    slowest time constant at 10 kHz and leaves a start-up error of 3.5e-4 of
    a 5 Hz sine's RMS; with this padding a 5 Hz sine starting and
    ending on a zero crossing gives 1e-10 of its RMS. What remains at the
    ends is the response to the odd extension's curvature flip,
    ~ |x''| / (2 pi f_c)^2 over a few ms: for a sine of frequency f << f_c
    at the worst end phases, at most 6.4e-5 (f / 5 Hz)^2 sqrt(1 s / T) of
    its RMS in a run of length T (measured at 1 and 10 kHz, 1 and 10 s).
    Close to the Nyquist limit the poles approach the unit circle and the
    padding grows (250 Hz: 61 samples, 201 Hz: 2310).

    The samples are the output samples: content of the simulated torque
    above ``fs / 2`` (e.g. chattering at a 10 kHz control rate in 1 kHz
    output) is aliased into [0, fs / 2] and counts only where it lands
    above 100 Hz.
    """
    fs = float(fs)
    x = np.asarray(x, dtype=float)
    pad = hf_padlen(fs)
    if pad is None or x.ndim != 1 or x.size <= pad or not np.isfinite(x).all():
        return None
    sos, zi, _ = _hf_design(fs)
    return finite_or_none(math.sqrt(_hf_sum_sq(sos, zi, x, pad) / x.size))
