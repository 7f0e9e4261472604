"""What a log shows before any model: readings, speeds, reversals, contact and gap.

Readings of a counter are y = floor(theta / q) q (docs/realism.md), so E[y] = theta - q / 2: every
comparison with a predicted angle uses the centred reading y + q / 2 (:func:`centred`), whose error
is uniform in [-q/2, q/2) (variance q^2 / 12).

Speeds and accelerations are Savitzky-Golay derivatives (``scipy.signal.savgol_filter``, cubic,
a window of :data:`SMOOTH_S` seconds): a least-squares cubic through the window, differentiated at
its centre; the same filter applied to the torque keeps an equation J a = u - ... consistent.

The play (backlash) operator of half width beta (Krasnosel'skii & Pokrovskii) follows the motor
angle x with a "load" y that only moves when the motor pushes it::

    y_k = min(x_k + beta, max(x_k - beta, y_(k-1)))

It is the load of a drive whose load stays where the motor leaves it (a slow reversal); with it a
motor-only log has contact labels (|x - y| = beta) for a candidate gap.
"""

from __future__ import annotations

import numpy as np

from gearplay._jit import njit

__all__ = ["centred", "smooth", "play", "turning_points", "gap_levels", "labels_from_gap", "erode", "SMOOTH_S"]

#: Savitzky-Golay window [s] of the speeds and accelerations of the initial estimates
SMOOTH_S = 0.02


def centred(y, q: float):
    """The centred counter value y + q/2 (q = 0: y itself)."""
    return y + 0.5 * q if q > 0 else y


def _window(n_samples: int, n: int) -> int:
    """An odd Savitzky-Golay window of about ``n_samples``, at least 7, at most the series' length."""
    w = max(7, int(n_samples) | 1)
    top = n if n % 2 == 1 else n - 1
    return min(w, top)


def smooth(y: np.ndarray, h: float, width_s: float = SMOOTH_S, deriv: int = 0) -> np.ndarray:
    """Savitzky-Golay value / derivative of y (cubic, window ``width_s`` [s], at least 7 samples)."""
    from scipy.signal import savgol_filter

    w = _window(round(width_s / h), len(y))
    return savgol_filter(y, w, 3, deriv=deriv, delta=h, mode="interp")


@njit
def play(x, beta, y0):
    """The play operator: y_k = min(x_k + beta, max(x_k - beta, y_(k-1))), y_(-1) = y0."""
    y = np.empty_like(x)
    prev = y0
    for k in range(x.shape[0]):
        lo = x[k] - beta
        hi = x[k] + beta
        prev = hi if prev > hi else (lo if prev < lo else prev)
        y[k] = prev
    return y


@njit
def _turns(x, threshold, out):
    n_out = 0
    ext = 0
    direction = 0
    for k in range(1, x.shape[0]):
        if direction == 0:
            if x[k] - x[0] > threshold:
                direction, ext = 1, k
            elif x[0] - x[k] > threshold:
                direction, ext = -1, k
        elif direction > 0:
            if x[k] > x[ext]:
                ext = k
            elif x[ext] - x[k] > threshold:
                out[n_out] = ext
                n_out += 1
                direction, ext = -1, k
        else:
            if x[k] < x[ext]:
                ext = k
            elif x[k] - x[ext] > threshold:
                out[n_out] = ext
                n_out += 1
                direction, ext = 1, k
    return n_out


def turning_points(x: np.ndarray, threshold: float) -> np.ndarray:
    """Indices of the reversals of x: extrema after which x moves back by more than ``threshold``
    (a zig-zag with hysteresis ``threshold``)."""
    out = np.zeros(x.shape[0], dtype=np.int64)
    n = _turns(np.ascontiguousarray(x, dtype=np.float64), float(threshold), out)
    return out[:n].copy()


def gap_levels(delta: np.ndarray, resolution: float) -> tuple:
    """(lower flank, upper flank) of a measured gap theta_m - N theta_l [rad]: the most frequent value of
    each half of its range (a histogram at ``resolution``); the teeth rest on a flank most of the time."""
    lo, hi = np.percentile(delta, [0.5, 99.5])
    mid = 0.5 * (lo + hi)
    out = []
    for part in (delta[delta <= mid], delta[delta > mid]):
        if part.size == 0:
            out.append(mid)
            continue
        span = float(part.max() - part.min())
        nb = int(min(4000, max(10, span / max(resolution, 1e-15))))
        cnt, edges = np.histogram(part, bins=nb)
        j = int(np.argmax(cnt))
        sel = part[(part >= edges[j]) & (part <= edges[j + 1])]
        out.append(float(np.median(sel)))
    return out[0], out[1]


def labels_from_gap(delta_rel: np.ndarray, beta: float, tol: float) -> np.ndarray:
    """+1 / -1 on the +beta / -beta flank (within ``tol``), 0 in the gap; ``delta_rel`` centred on 0."""
    lab = np.zeros(delta_rel.shape[0], dtype=np.int8)
    lab[delta_rel >= beta - tol] = 1
    lab[delta_rel <= -beta + tol] = -1
    return lab


def erode(mask: np.ndarray, half: int) -> np.ndarray:
    """``mask`` with every run shortened by ``half`` samples at both ends."""
    if half <= 0:
        return mask.copy()
    m = mask.astype(np.int64)
    c = np.concatenate(([0], np.cumsum(1 - m)))
    n = len(mask)
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)
    return (c[hi] - c[lo]) == 0


def speed_floor(q: float, h: float, width_s: float = SMOOTH_S) -> float:
    """A speed [rad/s] a Savitzky-Golay speed can tell from zero: ten quanta per window."""
    return 10.0 * max(q, 1e-9) / max(width_s, 10 * h)


def crossing_count(lab: np.ndarray) -> int:
    """How often the labels go from one flank to the other (through the gap)."""
    nz = lab[lab != 0]
    if nz.size < 2:
        return 0
    return int(np.count_nonzero(np.diff(nz) != 0))
