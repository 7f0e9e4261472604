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
)


def _quantum(counts: int) -> float:
    return 2.0 * math.pi / counts if counts else 0.0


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
    UH : ndarray (delay + 2,)
        Ring of past commands.
    YR : ndarray (delay + 1, 2)
        Ring of readings.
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
    UH = np.zeros(delay + 2)
    YR = np.zeros((delay + 1, 2))
    OUTS = np.zeros((n_out if sc.has_chain else 0, SENSE_COLS))
    return SN, ES, UH, YR, NS, OUTS
