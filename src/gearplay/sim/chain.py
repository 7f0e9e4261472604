"""Packing of the measurement and actuation chain (``[sensors]``, ``[actuator]``) for the realistic loop.

The chain between the plant and the controller's kernels, per sample k (t_k = k h):

1. readings y_k = floor((theta(t_k) + n_k) / q) q of each encoder, q = 2 pi / counts
   (counts 0: q = 0, the angle itself), n_k ~ N(0, sigma^2) drawn per sample from
   ``numpy.random.default_rng(simulation.seed)`` (motor then load, one (n, 2) array, so the
   same seed gives the same noise bit for bit);
2. the controller's estimator (:mod:`gearplay.control.estimators`) gets y_(k - d),
   d = ``sensors.delay`` (y_0 before the first d samples), and its own past commands;
3. the command u_k = clip(u_law, -T_lim, T_lim), then |u_k - u_(k-1)| <= r h
   (``actuator.rate_limit`` r, u_(-1) = 0);
4. the motor torque T_m' = (u_k - T_m) / tau_a over the sample (``actuator.lag`` tau_a,
   T_m(0) = 0), propagated exactly with the plant (:mod:`gearplay.sim.linprop`).

Without ``[sensors]`` step 2 is skipped: the kernels read the exact state.
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import njit
from gearplay.layout import (
    ES_SIZE,
    SENSE_COLS,
    SN_DELAY,
    SN_H,
    SN_LAG,
    SN_LOADENC,
    SN_NL,
    SN_NM,
    SN_ON,
    SN_QL,
    SN_QM,
    SN_RATE,
    SN_SIZE,
    SO_MODE,
    SO_THL,
    SO_THM,
    SO_TM,
    SO_WL,
    SO_WM,
    SO_YL,
    SO_YM,
    XH_MODE,
    XH_THL,
    XH_THM,
    XH_WL,
    XH_WM,
)


def _quantum(counts: int) -> float:
    return 2.0 * math.pi / counts if counts else 0.0


def ring_size(n: int) -> int:
    """The length of a ring buffer that holds n entries: the smallest power of two >= n, so that the per-sample
    index k mod length is ``k & (length - 1)`` (an integer division per ring and sample cost about 5 % of
    realistic-test1's run); the ring holds the same entries at the same logical places."""
    return 1 << max(n - 1, 0).bit_length()


def pack_chain(sc, spec, n_out: int, n_samples: int) -> tuple:
    """(SN, ES, UH, YR, NS, OUTS) of :func:`gearplay.sim.realistic_loop.run_realistic`.

    Parameters
    ----------
    sc : Scenario
    spec : ControllerSpec
        Its estimator packs ``ES`` (a ``[sensors]`` run).
    n_out, n_samples : int
        Output rows, control samples.

    Returns
    -------
    SN : ndarray (SN_SIZE,)
        The chain (layout ``SN_*``).
    ES : ndarray
        The estimator's parameters and state.
    UH : ndarray (ring_size(delay + 2),)
        Ring of past commands: the command of sample k at ``UH[k % len(UH)]`` (a power-of-two length).
    YR : ndarray (ring_size(delay + 1), 2)
        Ring of readings (the same).
    NS : ndarray (n_samples, 2) or (0, 2)
        The angle noise [rad] per sample (none without noise).
    OUTS : ndarray (n_out, SENSE_COLS) or (0, SENSE_COLS)
        The chain's output columns (none without a chain: nothing written).
    """
    SN = np.zeros(SN_SIZE)
    h = 1.0 / sc.controller.sample_rate if sc.controller.sample_rate > 0 else 0.0
    SN[SN_H] = h
    SN[SN_RATE] = math.inf
    act = sc.actuator
    if act is not None:
        if act.rate_limit is not None:
            SN[SN_RATE] = act.rate_limit * h
        if act.lag is not None:
            SN[SN_LAG] = act.lag
    se = sc.sensors
    ES = np.zeros(ES_SIZE)
    delay = 0
    NS = np.zeros((0, 2))
    if se is not None:
        SN[SN_ON] = 1.0
        SN[SN_QM] = _quantum(se.motor_counts)
        SN[SN_QL] = _quantum(se.load_counts)
        SN[SN_LOADENC] = 1.0 if se.load_encoder else 0.0
        SN[SN_NM] = se.motor_noise
        SN[SN_NL] = se.load_noise
        SN[SN_DELAY] = delay = int(se.delay)
        if se.motor_noise > 0 or se.load_noise > 0:
            rng = np.random.default_rng(sc.simulation.seed)
            NS = rng.standard_normal((n_samples, 2)) * np.array([se.motor_noise, se.load_noise])
        pack_est, _ = spec.estimator_parts()
        pack_est(sc, SN, ES)
    UH = np.zeros(ring_size(delay + 2))
    YR = np.zeros((ring_size(delay + 1), 2))
    OUTS = np.zeros((n_out if sc.has_chain else 0, SENSE_COLS))
    return SN, ES, UH, YR, NS, OUTS


# ----------------------------------------------------------------------------
# the chain's kernels (called by the sampled driver, gearplay.sim.driver)
# ----------------------------------------------------------------------------
@njit
def read(theta, noise, q):
    """An encoder reading: floor((theta + noise) / q) q (q = 0: the angle itself)."""
    v = theta + noise
    if q > 0.0:
        return math.floor(v / q) * q
    return v


@njit
def measure(SN, x, NS, k, noisy, YR, delay):
    """Store the readings of sample k in the ring YR; return those of sample k - delay (k < delay: 0)."""
    n_yr = YR.shape[0]
    slot = k & (n_yr - 1)  # k mod n_yr (a power of two: no integer division per sample)
    YR[slot, 0] = read(x[0], NS[k, 0] if noisy else 0.0, SN[SN_QM])
    YR[slot, 1] = read(x[2], NS[k, 1] if noisy else 0.0, SN[SN_QL]) if SN[SN_LOADENC] > 0.0 else math.nan
    used = (k - delay if k >= delay else 0) & (n_yr - 1)
    return YR[used, 0], YR[used, 1]


@njit
def rate_limited(un, u, rate):
    """The command un moved at most ``rate`` [N m per sample] from the last one, u."""
    if un > u + rate:
        return u + rate
    if un < u - rate:
        return u - rate
    return un


@njit
def write_chain(OUTS, j, ym, yl, XH, sensed, tm):
    """Row j of the chain's columns (layout SO_*): readings, estimate, the actual motor torque."""
    OUTS[j, SO_YM] = ym
    OUTS[j, SO_YL] = yl
    nan = math.nan
    OUTS[j, SO_THM] = XH[XH_THM] if sensed else nan
    OUTS[j, SO_WM] = XH[XH_WM] if sensed else nan
    OUTS[j, SO_THL] = XH[XH_THL] if sensed else nan
    OUTS[j, SO_WL] = XH[XH_WL] if sensed else nan
    OUTS[j, SO_MODE] = XH[XH_MODE] if sensed else nan
    OUTS[j, SO_TM] = tm
