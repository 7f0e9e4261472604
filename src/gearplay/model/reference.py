"""References: the load-position reference x3d(t) and the motor reference x1d(t).

Motor reference (sections 5.1 and 5.3)::

    x1d = N x3d + beta * sgn(t)

where sgn(t) is the side of the gap the motor must push on. The paper writes
sign(xdot_1d) for Test 1 (circular: x1d contains the term) and sign(x_d) for
Test 2 (a piecewise-constant reference has zero derivative). We read
(docs/errata.md, E5/E6):

* corrected: sgn = direction of the reference motion, sign(xdot_3d), held
  through its zeros (the direction of the *next* motion); for steps the
  direction of the last step (from the initial load position for the
  first one);
* literal: sign(xdot_3d) for the sine, sign(x3d) for steps.

The Dirac impulses of d/dt[beta sgn] are left out of xdot_1d, xddot_1d, as the
paper does.

Kernels are plain numerical functions on a packed float array ``R``
(see :func:`pack`) so that the compiled engine can call them.
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import njit
from gearplay.model.config import ReferenceConfig
from gearplay.model.trig import sincos

SINE, STEPS, P2P = 0, 1, 2
KIND_CODE = {"sine": SINE, "steps": STEPS, "point-to-point": P2P}

# R's slots (kind, sine parameters, levels, then a memo of one evaluation of the sine): gearplay.layout
from gearplay.layout import (  # noqa: E402,F401
    R_AMP,
    R_CMEMO,
    R_KIND,
    R_NLEVELS,
    R_OFFSET,
    R_PHASE,
    R_SIZE,
    R_SMEMO,
    R_TMEMO,
    R_TRANSITION,
    R_W,
    R_X3D0,
)
COS_ZERO = 1e-14  # |cos(W t + phase)| <= COS_ZERO max(1, |W t + phase|) is a zero of the sine's velocity


def pack(ref: ReferenceConfig, initial_load_angle: float = 0.0):
    """Pack a :class:`ReferenceConfig` into (R, times, values) float arrays."""
    R = np.zeros(R_SIZE)
    R[R_KIND] = KIND_CODE[ref.kind]
    R[R_AMP] = ref.amplitude
    R[R_W] = 2.0 * math.pi / ref.period if ref.period > 0 else 0.0
    R[R_PHASE] = ref.phase
    R[R_OFFSET] = ref.offset
    R[R_TRANSITION] = ref.transition
    times = np.asarray(ref.times if ref.times else (0.0,), dtype=np.float64)
    values = np.asarray(ref.values if ref.values else (0.0,), dtype=np.float64)
    R[R_NLEVELS] = len(values)
    R[R_X3D0] = initial_load_angle
    R[R_TMEMO] = math.nan
    return R, times, values


@njit
def set_sine_memo(R, t, s, c):
    """Give :func:`load_reference` the value (s, c) of sin and cos of (omega t + phase) at t.

    For a sampled loop, which generates the sine on its sample grid by a
    table rotation (``gearplay.sim.driver``: within 2 ulp of the direct value,
    no accumulation) instead of evaluating it in the law at every sample.
    ``load_reference`` at exactly this t uses (s, c); at any other t it
    evaluates the sine itself. ``pack`` leaves the memo empty (t = NaN), and
    the sampled engine empties it when it returns.
    """
    R[R_SMEMO] = s
    R[R_CMEMO] = c
    R[R_TMEMO] = t


@njit
def _level_index(t, times, n):
    # values[i] holds on (times[i], times[i+1]]; values[0] on [0, times[1]]
    i = 0
    for j in range(1, n):
        if t > times[j]:
            i = j
        else:
            break
    return i


@njit
def _sgn(v):
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    return 0.0


@njit
def load_reference(R, times, values, t, literal):
    """x3d, xdot_3d, xddot_3d [rad, rad/s, rad/s^2] and the push side sgn in {-1,0,1}."""
    kind = int(R[R_KIND])
    if kind == SINE:
        A = R[R_AMP]
        W = R[R_W]
        arg = W * t + R[R_PHASE]
        if t == R[R_TMEMO]:
            s = R[R_SMEMO]
            c = R[R_CMEMO]
        else:
            s, c = sincos(arg)
        x = R[R_OFFSET] + A * s
        v = A * W * c
        a = -A * W * W * s
        # at a zero of the velocity the side is already the next motion's: |cos| within
        # COS_ZERO of the argument's magnitude counts as zero, so that the rounding of the
        # argument (or of a rotated sine) cannot decide a reversal that falls on a sample time
        side = _sgn(a) if abs(c) <= COS_ZERO * max(1.0, abs(arg)) else _sgn(v)
        if side == 0.0:
            side = _sgn(v)
        return x, v, a, side
    n = int(R[R_NLEVELS])
    i = _level_index(t, times, n)
    prev = R[R_X3D0] if i == 0 else values[i - 1]
    target = values[i]
    if kind == STEPS:
        if literal:
            side = _sgn(target)
        else:
            side = _sgn(target - prev)
        if side == 0.0:
            side = 1.0
        return target, 0.0, 0.0, side
    # point-to-point: quintic blend prev -> target from times[i] over T
    T = R[R_TRANSITION]
    t0 = times[i] if i > 0 else 0.0
    side = _sgn(target - prev)
    if literal:
        side = _sgn(target)
    if side == 0.0:
        side = 1.0
    tau = (t - t0) / T if T > 0 else 1.0
    if tau >= 1.0:
        return target, 0.0, 0.0, side
    if tau <= 0.0:
        return prev, 0.0, 0.0, side
    d = target - prev
    p = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau)
    dp = 30.0 * tau * tau * (1.0 - 2.0 * tau + tau * tau) / T
    ddp = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau * tau) / (T * T)
    return prev + d * p, d * dp, d * ddp, side


@njit
def motor_reference(R, times, values, t, N, beta, literal):
    """x1d = N x3d + beta sgn and its derivatives (Dirac terms left out)."""
    x, v, a, side = load_reference(R, times, values, t, literal)
    return N * x + beta * side, N * v, N * a, x, v, side


def breakpoints(ref: ReferenceConfig, duration: float) -> np.ndarray:
    """Times in (0, duration) where x1d or its derivatives jump [s].

    The continuous-time engine steps to each of them exactly.
    """
    pts = []
    if ref.kind == "sine":
        if ref.period > 0 and ref.amplitude != 0:
            W = 2 * math.pi / ref.period
            # zeros of cos(W t + phase): W t + phase = pi/2 + k pi
            k0 = math.ceil((ref.phase - math.pi / 2) / math.pi) - 1
            k = k0
            while True:
                t = (math.pi / 2 + k * math.pi - ref.phase) / W
                if t >= duration:
                    break
                if t > 0:
                    pts.append(t)
                k += 1
    else:
        for i, t in enumerate(ref.times):
            if i == 0:
                continue
            if 0 < t < duration:
                pts.append(t)
            if ref.kind == "point-to-point" and 0 < t + ref.transition < duration:
                pts.append(t + ref.transition)
    return np.array(sorted(set(pts)), dtype=np.float64)
